"""Writing a bag: :class:`BagWriter` over the ``rosbags`` rosbag2 writer, and the QoS metadata it stores.

ROS-free (no rclpy). rosbag2 version 9, storage ``mcap`` (profile ``ros2``), CDR. On top of the rosbags
writer: message definitions embedded the way rosbag2 embeds them (:mod:`.definitions`), RIHS01 type hashes,
the offered QoS profiles (:func:`make_qos` from the rmw enum values, as ``offered_qos_profiles``), and
:meth:`BagWriter.flush`, which closes the pending MCAP chunk and flushes the file so that a killed writer
loses at most the messages written since the last flush.
"""
from __future__ import annotations

from datetime import datetime
from pathlib import Path

from .definitions import BagError, make_typestore, message_definition, normalize_type, register_type

ROSBAG_VERSION = 9

# -- QoS metadata ---------------------------------------------------------------------------------------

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


# -- writing --------------------------------------------------------------------------------------------

def new_bag_path(output_dir: str | Path) -> Path:
    """The directory a new bag is written to: ``output_dir``, or rosbag2's ``rosbag2_YYYY_MM_DD-HH_MM_SS``
    when it is empty. BagError when it exists (a bag is never overwritten) or its parent is not a folder."""
    text = str(output_dir or "").strip()
    path = Path(text or datetime.now().strftime("rosbag2_%Y_%m_%d-%H_%M_%S")).expanduser()
    if path.exists():
        raise BagError(f"{str(path)!r} already exists; refusing to overwrite a bag "
                       f"(choose a new output_dir or remove the old one)")
    parent = path.parent
    if parent.exists() and not parent.is_dir():
        raise BagError(f"{str(path)!r}: parent {str(parent)!r} is not a directory")
    return path


class BagWriter:
    """A rosbag2 (version 9, MCAP) bag being recorded, through ``rosbags.rosbag2.Writer``.

    ``path`` is the bag directory; it must not exist (a bag is never overwritten).
    """

    def __init__(self, path: str | Path, typestore=None):
        try:
            self.path = new_bag_path(path)
        except BagError as exc:
            raise BagError(f"output_dir {exc}") from None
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
        msgtype = normalize_type(msgtype)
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
