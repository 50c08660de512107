"""Recorded runs: writing rosbag2 bags (MCAP storage), reading them back, checking and repairing them.

ROS-free (no rclpy): the recorder node, ``gnc bag-info``/``gnc bag-repair`` and the tests share this module.

* Writing goes through the maintained ``rosbags`` writer (rosbag2 version 9, storage ``mcap``, profile
  ``ros2``, CDR). :class:`BagWriter` adds what a recorder needs on top: message definitions embedded the
  way rosbag2 embeds them (the original ``.msg`` text of the type and of every dependency, ``ros2msg``
  encoding), RIHS01 type hashes, offered QoS profiles, and :meth:`BagWriter.flush`, which closes the
  pending MCAP chunk and flushes the file so that a killed recorder loses at most the messages received
  since the last flush.
* Reading: :func:`read_run` (rosbags ``AnyReader``: types come from the definitions embedded in the bag
  and are checked against the stored hashes), :func:`bag_summary` (metadata), and an independent second
  reader, :func:`read_run_mcap` / :func:`check_with_mcap` (``mcap`` + ``mcap_ros2.decoder``).
* Repair: :func:`repair_bag` rebuilds a bag whose writer was killed (an MCAP without summary, index or
  footer, and no ``metadata.yaml``) from the records that made it to disk.
"""
from __future__ import annotations

import os
import re
import shutil
import struct
import sys
from pathlib import Path

from ..ros.names import RUN_TOPICS

#: The suite's topics (ARCHITECTURE.md, spacecraft_gnc/topics.py): what the recorder records by default.
DEFAULT_TOPICS = tuple(RUN_TOPICS)

INTERFACE_PACKAGE = "spacecraft_gnc_msgs"
DELIMITER = "=" * 80
ROSBAG_VERSION = 9

_PRIMITIVES = {
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32", "uint32",
    "int64", "uint64", "string", "wstring",
}


class BagError(RuntimeError):
    """A bag that cannot be found, opened, written or repaired; the message says which and why."""


# ---------------------------------------------------------------------------------------------------
# Message definitions and types
# ---------------------------------------------------------------------------------------------------

def _share_dirs() -> list[Path]:
    """``share/`` folders of the ament prefixes (AMENT_PREFIX_PATH, then this interpreter's prefix)."""
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    if sys.prefix not in prefixes:
        prefixes.append(sys.prefix)
    return [Path(p) / "share" for p in prefixes]


def _source_msg_dir() -> Path:
    return Path(__file__).resolve().parents[1] / "msg_defs" / "msg"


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

    if not visit(_normalize_type(msgtype)):
        return None
    root, deps = order[0], order[1:]
    parts = [texts[root].rstrip("\n")]
    for dep in deps:
        pkg, name = _split_type(dep)
        parts.append(f"{DELIMITER}\nMSG: {pkg}/{name}\n{texts[dep].rstrip(chr(10))}")
    return "\n".join(parts) + "\n"


def _normalize_type(msgtype: str) -> str:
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
    msgtype = _normalize_type(msgtype)
    if msgtype in store.fielddefs:
        return
    text = message_definition(msgtype)
    if text is None:
        raise BagError(f"message type {msgtype!r}: no .msg file in the ament index "
                       f"({', '.join(str(s) for s in _share_dirs())}) and not a known ROS 2 Jazzy type")
    store.register(get_types_from_msg(text, msgtype))


def hash_from_definition(msgtype: str, msgdef: str) -> str:
    """RIHS01 hash of ``msgtype`` computed from its embedded (concatenated) definition text."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore
    store = get_typestore(Stores.EMPTY)
    store.register(get_types_from_msg(msgdef, msgtype))
    return store.hash_rihs01(msgtype)


# ---------------------------------------------------------------------------------------------------
# QoS
# ---------------------------------------------------------------------------------------------------

#: rmw's "infinite" duration, as rosbag2 writes it into offered_qos_profiles.
INFINITE_SEC, INFINITE_NSEC = 2147483647, 4294967295


def make_qos(history: int, depth: int, reliability: int, durability: int, liveliness: int,
             deadline_ns: int | None, lifespan_ns: int | None, lease_ns: int | None,
             avoid_ros_namespace_conventions: bool = False):
    """A rosbags ``Qos`` from the rmw enum values (the same numbering in rmw and rosbags) and durations
    in ns (None = infinite)."""
    from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness, QosReliability,
                                    QosTime)

    def duration(ns):
        if ns is None:
            return QosTime(INFINITE_SEC, INFINITE_NSEC)
        sec, nsec = divmod(int(ns), 1_000_000_000)
        return QosTime(sec, nsec)

    def enum(cls, value, unknown):
        try:
            return cls(int(value))
        except ValueError:
            return unknown

    return Qos(enum(QosHistory, history, QosHistory.UNKNOWN), int(depth),
               enum(QosReliability, reliability, QosReliability.UNKNOWN),
               enum(QosDurability, durability, QosDurability.UNKNOWN),
               duration(deadline_ns), duration(lifespan_ns),
               enum(QosLiveliness, liveliness, QosLiveliness.UNKNOWN), duration(lease_ns),
               bool(avoid_ros_namespace_conventions))


def qos_to_dict(qos) -> dict:
    """A rosbags ``Qos`` as plain data (names lower-case, durations as sec/nsec), as metadata.yaml has it."""
    return {
        "history": qos.history.name.lower(), "depth": qos.depth,
        "reliability": qos.reliability.name.lower(), "durability": qos.durability.name.lower(),
        "deadline": {"sec": qos.deadline.sec, "nsec": qos.deadline.nsec},
        "lifespan": {"sec": qos.lifespan.sec, "nsec": qos.lifespan.nsec},
        "liveliness": qos.liveliness.name.lower(),
        "liveliness_lease_duration": {"sec": qos.liveliness_lease_duration.sec,
                                      "nsec": qos.liveliness_lease_duration.nsec},
        "avoid_ros_namespace_conventions": qos.avoid_ros_namespace_conventions,
    }


# ---------------------------------------------------------------------------------------------------
# Writing
# ---------------------------------------------------------------------------------------------------

class BagWriter:
    """A rosbag2 (version 9, MCAP) bag being recorded, through ``rosbags.rosbag2.Writer``.

    ``path`` is the bag directory; it must not exist (a bag is never overwritten).
    """

    def __init__(self, path: str | Path, typestore=None):
        self.path = Path(path)
        if self.path.exists():
            raise BagError(f"output_dir {str(self.path)!r} already exists; refusing to overwrite a bag "
                           f"(choose a new output_dir or remove the old one)")
        parent = self.path.parent
        if parent.exists() and not parent.is_dir():
            raise BagError(f"output_dir {str(self.path)!r}: parent {str(parent)!r} is not a directory")
        self.store = typestore or make_typestore()
        self._writer = None
        self.connections: dict[str, object] = {}
        self.counts: dict[str, int] = {}
        self.flushed_count = 0
        self._written = 0

    # -- life cycle --
    def open(self) -> "BagWriter":
        from rosbags.rosbag2 import StoragePlugin, Writer
        from rosbags.rosbag2.errors import WriterError
        writer = Writer(self.path, version=ROSBAG_VERSION, storage_plugin=StoragePlugin.MCAP)
        try:
            writer.open()
        except (WriterError, OSError) as exc:
            raise BagError(f"output_dir {str(self.path)!r}: cannot create the bag: {exc}") from exc
        storage = writer.storage
        if not all(hasattr(storage, a) for a in ("close_chunk", "chunk", "bio")):
            writer.abort()
            raise BagError("the installed rosbags MCAP writer has no chunk flushing (close_chunk/chunk/bio); "
                           "use rosbags 0.11.x as pinned in requirements.txt")
        self._writer = writer
        return self

    @property
    def mcap_path(self) -> Path:
        return self.path / f"{self.path.name}.mcap"

    def set_custom_data(self, key: str, value: str) -> None:
        self._writer.set_custom_data(key, str(value))

    def add_topic(self, topic: str, msgtype: str, offered_qos_profiles=(), type_hash: str | None = None,
                  msgdef: str | None = None, serialization_format: str = "cdr"):
        """Register a topic (a rosbag2 connection: MCAP schema + channel). Returns the connection."""
        if topic in self.connections:
            raise BagError(f"topic {topic!r} is already in the bag")
        msgtype = _normalize_type(msgtype)
        if msgdef is None:
            msgdef = message_definition(msgtype)
        if msgdef is None or type_hash is None:
            register_type(self.store, msgtype)
        if msgdef is None:
            msgdef, _ = self.store.generate_msgdef(msgtype, ros_version=2)
        if type_hash is None:
            type_hash = self.store.hash_rihs01(msgtype)
        conn = self._writer.add_connection(topic, msgtype, msgdef=msgdef, rihs01=type_hash,
                                           serialization_format=serialization_format,
                                           offered_qos_profiles=list(offered_qos_profiles))
        self.connections[topic] = conn
        self.counts[topic] = 0
        return conn

    def write(self, topic: str, timestamp_ns: int, data: bytes) -> None:
        self._writer.write(self.connections[topic], int(timestamp_ns), data)
        self.counts[topic] += 1
        self._written += 1

    def flush(self) -> int:
        """Close the pending MCAP chunk (when it holds messages) and flush the file to the OS.

        After this a SIGKILL of the process loses nothing written so far. Returns the number of messages
        on disk. (rosbags closes a chunk by itself only at 1 MiB.)
        """
        storage = self._writer.storage
        if any(storage.chunk.msgs.values()):
            storage.close_chunk()
        storage.bio.flush()
        self.flushed_count = self._written
        return self.flushed_count

    def close(self) -> None:
        """Write the MCAP summary/index and metadata.yaml (rosbags does both on close)."""
        if self._writer is not None:
            writer, self._writer = self._writer, None
            writer.close()
            self.flushed_count = self._written

    @property
    def total(self) -> int:
        return self._written

    def __enter__(self) -> "BagWriter":
        return self.open()

    def __exit__(self, *exc) -> None:
        self.close()


# ---------------------------------------------------------------------------------------------------
# Finding and reading
# ---------------------------------------------------------------------------------------------------

def _is_bag_dir(path: Path) -> bool:
    return path.is_dir() and ((path / "metadata.yaml").is_file() or any(path.glob("*.mcap")))


def find_bag(run: str | Path) -> Path:
    """The bag directory of ``run``: ``run`` itself if it is one, else its one bag sub-folder (``bag``
    preferred when there are several)."""
    run = Path(run)
    if not run.exists():
        raise BagError(f"run {str(run)!r} does not exist")
    if run.is_file() and run.suffix == ".mcap":
        return run.parent
    if _is_bag_dir(run):
        return run
    candidates = sorted(p for p in run.iterdir() if _is_bag_dir(p)) if run.is_dir() else []
    if not candidates:
        raise BagError(f"run {str(run)!r} holds no bag (a folder with metadata.yaml or a .mcap file)")
    if len(candidates) > 1:
        named = [p for p in candidates if p.name == "bag"]
        if len(named) == 1:
            return named[0]
        raise BagError(f"run {str(run)!r} holds several bags ({', '.join(p.name for p in candidates)}); "
                       f"name one")
    return candidates[0]


def _require_metadata(bag: Path) -> None:
    if not (bag / "metadata.yaml").is_file():
        raise BagError(f"bag {str(bag)!r} has no metadata.yaml (was the recorder killed? "
                       f"`gnc bag-repair {bag}` restores it)")


def read_run(path: str | Path, topics: list[str] | None = None) -> dict[str, list[tuple[int, object]]]:
    """All messages of a recorded run: ``{topic: [(t_ns, msg), ...]}`` in record-time order.

    ``t_ns`` is the record time (ns; see docs/recording.md); ``msg`` the message deserialized by rosbags
    (a dataclass with the .msg field names; fixed and numeric arrays are numpy arrays, nested messages
    dataclasses). Types come from the definitions embedded in the bag, checked against its type hashes.
    """
    from rosbags.highlevel import AnyReader
    bag = find_bag(path)
    _require_metadata(bag)
    out: dict[str, list[tuple[int, object]]] = {}
    with AnyReader([bag], default_typestore=make_typestore()) as reader:
        conns = [c for c in reader.connections if topics is None or c.topic in topics]
        for conn in conns:
            out.setdefault(conn.topic, [])
        for conn, t_ns, raw in reader.messages(connections=conns):
            out[conn.topic].append((t_ns, reader.deserialize(raw, conn.msgtype)))
    return out


def bag_summary(path: str | Path) -> dict:
    """What metadata.yaml (through the rosbags reader) says: topics, types, counts, QoS, time span."""
    from rosbags.rosbag2 import Reader
    bag = find_bag(path)
    _require_metadata(bag)
    with Reader(bag) as reader:
        topics = {}
        for conn in reader.connections:
            entry = topics.setdefault(conn.topic, {
                "type": conn.msgtype, "count": 0, "type_hash": conn.digest,
                "serialization_format": conn.ext.serialization_format,
                "offered_qos_profiles": [qos_to_dict(q) for q in conn.ext.offered_qos_profiles],
            })
            entry["count"] += conn.msgcount
        meta = _metadata_yaml(bag)
        count = int(meta["message_count"])
        start = int(meta["starting_time"]["nanoseconds_since_epoch"]) if count else 0
        end = start + int(meta["duration"]["nanoseconds"]) if count else 0  # the latest message
        return {
            "path": str(bag),
            "version": meta["version"],
            "storage_identifier": meta["storage_identifier"],
            "files": list(meta["relative_file_paths"]),
            "message_count": count,
            "start_ns": start,
            "end_ns": end,
            "duration_s": (end - start) / 1e9 if count else 0.0,
            "custom_data": dict(meta.get("custom_data") or {}),
            "topics": dict(sorted(topics.items())),
        }


def _metadata_yaml(bag: Path) -> dict:
    import yaml
    try:
        return yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    except (OSError, KeyError, TypeError, yaml.YAMLError) as exc:
        raise BagError(f"bag {str(bag)!r}: metadata.yaml is unreadable: {exc}") from exc


def _mcap_files(bag: Path) -> list[Path]:
    if (bag / "metadata.yaml").is_file():
        return [bag / p for p in _metadata_yaml(bag)["relative_file_paths"]]
    return sorted(bag.glob("*.mcap"))


def _iter_mcap_decoded(bag: Path):
    """(channel, message, decoded or exception) for every message, through mcap + mcap_ros2 only."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    factory = DecoderFactory()
    decoders: dict[int, object] = {}
    for file in _mcap_files(bag):
        with open(file, "rb") as f:
            reader = make_reader(f)
            for schema, channel, message in reader.iter_messages(log_time_order=True):
                if channel.id not in decoders:
                    decoders[channel.id] = factory.decoder_for(channel.message_encoding, schema)
                decoder = decoders[channel.id]
                try:
                    if decoder is None:
                        raise BagError(f"no decoder for {channel.message_encoding}/{schema.encoding}")
                    decoded = decoder(message.data)
                except Exception as exc:  # noqa: BLE001  (counted and reported, never hidden)
                    decoded = exc
                yield schema, channel, message, decoded


def read_run_mcap(path: str | Path) -> dict[str, list[tuple[int, object]]]:
    """The second, independent reader (mcap + mcap-ros2-support): ``{topic: [(log_time_ns, msg)]}``.

    Messages are mcap_ros2's dynamic objects (attribute access by field name, arrays as lists)."""
    bag = find_bag(path)
    out: dict[str, list[tuple[int, object]]] = {}
    for _schema, channel, message, decoded in _iter_mcap_decoded(bag):
        if isinstance(decoded, Exception):
            raise BagError(f"{channel.topic}: message at {message.log_time} does not decode: {decoded}")
        out.setdefault(channel.topic, []).append((message.log_time, decoded))
    return out


def check_with_mcap(path: str | Path) -> dict:
    """Decode every message with mcap + mcap_ros2 and describe the file: profile, schemas, channels."""
    from mcap.reader import make_reader
    bag = find_bag(path)
    counts: dict[str, int] = {}
    errors: list[str] = []
    for _schema, channel, message, decoded in _iter_mcap_decoded(bag):
        counts[channel.topic] = counts.get(channel.topic, 0) + 1
        if isinstance(decoded, Exception):
            errors.append(f"{channel.topic} @ {message.log_time}: {decoded}")
    schemas, channels, profile, summary_counts = {}, {}, None, {}
    for file in _mcap_files(bag):
        with open(file, "rb") as f:
            reader = make_reader(f)
            profile = reader.get_header().profile
            summary = reader.get_summary()
        if summary is None:
            errors.append(f"{file.name}: no summary section")
            continue
        for s in summary.schemas.values():
            text = s.data.decode("utf-8", errors="replace")
            schemas[s.name] = {"encoding": s.encoding, "bytes": len(s.data),
                               "dependencies": [line[5:] for line in text.splitlines()
                                                if line.startswith("MSG: ")],
                               "text": text}
        for c in summary.channels.values():
            channels[c.topic] = {"message_encoding": c.message_encoding,
                                 "schema": summary.schemas[c.schema_id].name if c.schema_id else None,
                                 "metadata": dict(c.metadata)}
            if summary.statistics:
                summary_counts[c.topic] = summary_counts.get(c.topic, 0) + \
                    summary.statistics.channel_message_counts.get(c.id, 0)
    return {"profile": profile, "topics": dict(sorted(counts.items())), "message_count": sum(counts.values()),
            "decode_errors": errors, "schemas": schemas, "channels": channels,
            "summary_counts": summary_counts}


def verify_bag(path: str | Path) -> dict:
    """Both readers over the whole bag: metadata counts, rosbags-deserialized counts and mcap-decoded
    counts must agree per topic, and every message must deserialize in both."""
    summary = bag_summary(path)
    problems: list[str] = []
    try:
        run = read_run(path)
        rosbags_counts = {t: len(v) for t, v in run.items()}
    except Exception as exc:  # noqa: BLE001
        rosbags_counts = {}
        problems.append(f"rosbags reader failed: {exc}")
    try:
        second = check_with_mcap(path)
    except Exception as exc:  # noqa: BLE001
        second = {"topics": {}, "decode_errors": [], "profile": None, "message_count": 0}
        problems.append(f"mcap reader failed: {exc}")
    problems += second["decode_errors"]
    if second.get("profile") not in (None, "ros2"):
        problems.append(f"MCAP profile is {second['profile']!r}, not 'ros2'")
    meta_counts = {t: e["count"] for t, e in summary["topics"].items()}
    for topic in sorted(set(meta_counts) | set(rosbags_counts) | set(second["topics"])):
        m, r, c = meta_counts.get(topic, 0), rosbags_counts.get(topic, 0), second["topics"].get(topic, 0)
        if not m == r == c:
            problems.append(f"{topic}: metadata.yaml {m}, rosbags {r}, mcap {c}")
    return {"agree": not problems, "problems": problems, "metadata_counts": meta_counts,
            "rosbags_counts": rosbags_counts, "mcap_counts": second["topics"],
            "mcap_message_count": second["message_count"], "profile": second.get("profile")}


# ---------------------------------------------------------------------------------------------------
# Repair
# ---------------------------------------------------------------------------------------------------

def _scan_records(file: Path):
    """Yield the MCAP records that are complete on disk, in file order (chunks opened into their
    records); stop quietly at a torn tail. Whether the footer was reached shows in the records."""
    from mcap.exceptions import McapError
    from mcap.stream_reader import StreamReader
    with open(file, "rb") as f:
        reader = StreamReader(f, record_size_limit=1 << 32)
        records = reader.records
        while True:
            try:
                record = next(records)
            except StopIteration:
                return
            except (McapError, EOFError, struct.error, ValueError, MemoryError, IndexError):
                return  # the record being written when the writer died: not on disk completely
            yield record


def _check_mcap_header(file: Path) -> None:
    from mcap.records import Header
    first = next(iter(_scan_records(file)), None)
    if not isinstance(first, Header):
        raise BagError(f"{file.name}: not an MCAP file (no magic and header record); nothing to recover")
    if first.profile != "ros2":
        raise BagError(f"{file.name}: MCAP profile {first.profile!r}, not 'ros2': not a rosbag2 file")


def _mcap_is_complete(file: Path) -> bool:
    from mcap.records import Footer
    return any(isinstance(r, Footer) for r in _scan_records(file))


def repair_bag(path: str | Path) -> dict:
    """Rebuild a bag whose writer was killed: every message in a complete MCAP chunk is kept.

    The surviving schemas, channels (with their QoS metadata) and messages are written again through the
    rosbags writer, which adds the summary, the index and metadata.yaml (with the right counts). Type
    hashes, which rosbags stores only in the summary, are recomputed from the embedded definitions.
    The original file is kept next to it as ``<name>.mcap.damaged``. A complete bag is left alone.
    """
    from mcap.records import Channel, Footer, Message, Metadata, Schema
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.rosbag2.metadata import parse_qos

    bag = find_bag(path).resolve()
    files = sorted(bag.glob("*.mcap"))
    if len(files) != 1:
        raise BagError(f"bag {str(bag)!r}: expected one .mcap file, found {len(files)}")
    src = files[0]
    _check_mcap_header(src)
    if (bag / "metadata.yaml").is_file() and _mcap_is_complete(src):
        count = bag_summary(bag)["message_count"]
        return {"repaired": False, "path": str(bag), "recovered": count, "reason": "bag is complete"}

    moved = bag.with_name(bag.name + ".repairing")
    if moved.exists():
        raise BagError(f"{str(moved)!r} exists (an interrupted repair?); move it away and retry")
    bag.rename(moved)
    src_moved = moved / src.name
    writer = Writer(bag, version=ROSBAG_VERSION, storage_plugin=StoragePlugin.MCAP)
    counts: dict[str, int] = {}
    stats = {"footer": False, "metadata_records": [], "channels_without_messages": 0}
    try:
        writer.open()
        schemas: dict[int, Schema] = {}
        conns: dict[int, object] = {}
        for record in _scan_records(src_moved):
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel) and record.id not in conns:
                conns[record.id] = _repair_connection(writer, record, schemas, parse_qos)
                counts.setdefault(record.topic, 0)
            elif isinstance(record, Message):
                conn = conns.get(record.channel_id)
                if conn is None:
                    raise BagError(f"{src.name}: message on unknown channel {record.channel_id}")
                writer.write(conn, record.log_time, record.data)
                counts[conn.topic] += 1
            elif isinstance(record, Metadata) and record.name != "rosbag2":
                stats["metadata_records"].append(record.name)
                for key, value in record.metadata.items():
                    writer.set_custom_data(f"mcap_metadata.{record.name}.{key}", value)
            elif isinstance(record, Footer):
                stats["footer"] = True
        total = sum(counts.values())
        writer.set_custom_data("repaired_from", f"{src.name}.damaged")
        writer.set_custom_data("repaired_messages", str(total))
        writer.close()
    except BaseException:
        writer.abort()
        shutil.rmtree(bag, ignore_errors=True)
        moved.rename(bag)
        raise
    src_moved.rename(bag / f"{src.name}.damaged")
    for leftover in moved.iterdir():
        if leftover.name != "metadata.yaml":
            leftover.rename(bag / f"{leftover.name}.damaged")
    shutil.rmtree(moved, ignore_errors=True)
    stats["channels_without_messages"] = sum(1 for c in counts.values() if c == 0)
    return {"repaired": True, "path": str(bag), "recovered": sum(counts.values()), "topics": counts,
            "original": str(bag / f"{src.name}.damaged"), "original_bytes": (bag / f"{src.name}.damaged")
            .stat().st_size, "footer_found": stats["footer"], "metadata_records": stats["metadata_records"]}


def _repair_connection(writer, channel, schemas: dict, parse_qos):
    """Register one surviving MCAP channel with the rosbags writer (definition kept byte for byte)."""
    schema = schemas.get(channel.schema_id)
    if schema is None:
        raise BagError(f"channel {channel.topic!r} refers to schema {channel.schema_id}, not on disk")
    msgdef = schema.data.decode("utf-8")
    type_hash = channel.metadata.get("topic_type_hash") or hash_from_definition(schema.name, msgdef)
    qos = parse_qos(channel.metadata.get("offered_qos_profiles", ""))
    return writer.add_connection(channel.topic, schema.name, msgdef=msgdef, rihs01=type_hash,
                                 serialization_format=channel.message_encoding, offered_qos_profiles=qos)
