"""Message definitions of a bag: the ``.msg`` texts rosbag2 embeds, the rosbags type store, RIHS01 hashes.

ROS-free (no rclpy): definitions are found in the ament index (``share/<pkg>/msg/<Name>.msg`` under every
prefix of AMENT_PREFIX_PATH and this interpreter's prefix), our own package's also in the source tree.
"""
from __future__ import annotations

import os
import re
import struct
from pathlib import Path

from ..ros.environment import ament_prefix_path

INTERFACE_PACKAGE = "spacecraft_gnc_msgs"
DELIMITER = "=" * 80

_PRIMITIVES = {
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32", "uint32",
    "int64", "uint64", "string", "wstring",
}


class BagError(RuntimeError):
    """A bag that cannot be found, opened, written or repaired; the message says which and why."""


def _share_dirs() -> list[Path]:
    """``share/`` folders of the ament prefixes (AMENT_PREFIX_PATH, then this interpreter's prefix)."""
    return [Path(p) / "share" for p in ament_prefix_path().split(os.pathsep)]


def _source_msg_dir() -> Path:
    """``msg_defs/msg`` of the source tree (this file is spacecraft_gnc/bag/definitions.py)."""
    return Path(__file__).resolve().parents[2] / "msg_defs" / "msg"


def _split_type(msgtype: str) -> tuple[str, str]:
    """``pkg/msg/Name`` (or ``pkg/Name``) -> (pkg, Name)."""
    parts = msgtype.split("/")
    if len(parts) == 3 and parts[1] == "msg":
        return parts[0], parts[2]
    if len(parts) == 2:
        return parts[0], parts[1]
    raise BagError(f"message type {msgtype!r} is not of the form package/msg/Name")


def find_msg_file(msgtype: str) -> Path | None:
    """The ``.msg`` file of ``msgtype`` in the ament index (or our source tree for our own package)."""
    pkg, name = _split_type(msgtype)
    for share in _share_dirs():
        candidate = share / pkg / "msg" / f"{name}.msg"
        if candidate.is_file():
            return candidate
    if pkg == INTERFACE_PACKAGE:
        candidate = _source_msg_dir() / f"{name}.msg"
        if candidate.is_file():
            return candidate
    return None


def _field_types(text: str, pkg: str) -> list[str]:
    """Full names (``pkg/msg/Name``) of the message types that the fields of a ``.msg`` text use."""
    found = []
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        typ = line.split()[0]  # constants (NAME=value) have primitive types: skipped below
        typ = re.sub(r"\[.*\]$", "", typ)          # arrays: T[], T[N], T[<=N]
        typ = re.sub(r"<=\d+$", "", typ)            # bounded strings
        if typ in _PRIMITIVES:
            continue
        if typ == "Header":
            found.append("std_msgs/msg/Header")
        elif "/" in typ:
            p, n = _split_type(typ)
            found.append(f"{p}/msg/{n}")
        else:
            found.append(f"{pkg}/msg/{typ}")
    return found


def message_definition(msgtype: str) -> str | None:
    """The definition of ``msgtype`` as rosbag2 embeds it in MCAP (schema encoding ``ros2msg``).

    The original ``.msg`` text of the type, then for each dependency (depth first, each once) a line of
    80 ``=``, ``MSG: pkg/Name`` and that type's ``.msg`` text. None when a file is not in the ament index
    (the caller then falls back to the definition rosbags generates from its type store).
    """
    order: list[str] = []
    texts: dict[str, str] = {}

    def visit(typ: str) -> bool:
        if typ in texts:
            return True
        path = find_msg_file(typ)
        if path is None:
            return False
        texts[typ] = path.read_text()
        order.append(typ)
        pkg, _ = _split_type(typ)
        return all(visit(dep) for dep in _field_types(texts[typ], pkg))

    if not visit(normalize_type(msgtype)):
        return None
    root, deps = order[0], order[1:]
    parts = [texts[root].rstrip("\n")]
    for dep in deps:
        pkg, name = _split_type(dep)
        parts.append(f"{DELIMITER}\nMSG: {pkg}/{name}\n{texts[dep].rstrip(chr(10))}")
    return "\n".join(parts) + "\n"


def normalize_type(msgtype: str) -> str:
    pkg, name = _split_type(msgtype)
    return f"{pkg}/msg/{name}"


def _interface_msg_files() -> list[Path]:
    """Our ``.msg`` files: the installed ones (what the nodes were built with), else the source tree's."""
    for share in _share_dirs():
        folder = share / INTERFACE_PACKAGE / "msg"
        files = sorted(folder.glob("*.msg"))
        if files:
            return files
    return sorted(_source_msg_dir().glob("*.msg"))


def make_typestore(extra_types: tuple[str, ...] = ()):
    """A rosbags type store: the ROS 2 Jazzy types, our ``spacecraft_gnc_msgs`` types (from the ``.msg``
    files, ``get_types_from_msg``) and any ``extra_types`` (``pkg/msg/Name``) found in the ament index."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore
    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for path in _interface_msg_files():
        types.update(get_types_from_msg(path.read_text(), f"{INTERFACE_PACKAGE}/msg/{path.stem}"))
    store.register(types)
    for typ in extra_types:
        register_type(store, typ)
    return store


def register_type(store, msgtype: str) -> None:
    """Make ``msgtype`` (and its dependencies) known to ``store`` from the ament index, if it is not."""
    from rosbags.typesys import get_types_from_msg
    msgtype = normalize_type(msgtype)
    if msgtype in store.fielddefs:
        return
    text = message_definition(msgtype)
    if text is None:
        raise BagError(f"message type {msgtype!r}: no .msg file in the ament index "
                       f"({', '.join(str(s) for s in _share_dirs())}) and not a known ROS 2 Jazzy type")
    store.register(get_types_from_msg(text, msgtype))


def deserialize_cdr(store, rawdata, msgtype: str):
    """One CDR message of ``msgtype`` (a rosbags dataclass), read by ``store``'s deserializer the way rclpy
    and Fast CDR read it: the fields, then nothing more, whatever bytes follow them.

    rosbags' own ``deserialize_cdr`` refuses more than 3 bytes after the last field ("CDR message size
    mismatch"). Such bytes are legal in a rosbag2 bag: rclpy's ``serialize_message`` (what a Python
    program writing a bag through rosbag2_py hands it) returns the rmw's *estimated* size, which counts
    alignment Fast CDR does not write (an empty ``float64[]`` aligned to 8: ``std_msgs/Float64MultiArray()``
    is 20 bytes of which 16 are fields, ``TrackerDesign()`` 100 of which 92), and rclpy's reader ignores
    the rest. DDS delivers the exact length, so the recorder's own bags never carry them.
    """
    from rosbags.serde import SerdeError
    raw = memoryview(rawdata)
    if len(raw) < 4 or bytes(raw[:2]) not in {b"\x00\x00", b"\x00\x01"}:
        raise BagError(f"{msgtype}: not a CDR message (invalid or unsupported encapsulation header)")
    msgdef = store.get_msgdef(msgtype)
    read = msgdef.deserialize_cdr_le if raw[1] else msgdef.deserialize_cdr_be
    try:
        message, _ = read(raw[4:], 0, msgdef.cls, store)
    except (SerdeError, struct.error, UnicodeDecodeError, ValueError, IndexError) as exc:
        raise BagError(f"{msgtype}: the CDR bytes do not deserialize: {exc}") from exc
    return message


def hash_from_definition(msgtype: str, msgdef: str) -> str:
    """RIHS01 hash of ``msgtype`` computed from its embedded (concatenated) definition text."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore
    store = get_typestore(Stores.EMPTY)
    store.register(get_types_from_msg(msgdef, msgtype))
    return store.hash_rihs01(msgtype)

