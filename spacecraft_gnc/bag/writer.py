"""Writing a bag: :class:`BagWriter` over the ``rosbags`` rosbag2 writer, and the QoS metadata it stores.

ROS-free (no rclpy). rosbag2 version 9, storage ``mcap`` (profile ``ros2``), CDR, as rosbag2 Jazzy writes
it (:mod:`.rosbag2_jazzy`: ``ros_distro: jazzy``, rosbag2's key order, ``topic_type_hash`` in the MCAP
channels). On top of the rosbags writer: message definitions embedded the way rosbag2 embeds them
(:mod:`.definitions`), RIHS01 type hashes, the offered QoS profiles (:mod:`.qos_metadata`, from the rmw enum
values, as ``offered_qos_profiles``), and :meth:`BagWriter.flush`, which closes the pending MCAP chunk,
writes it and fsyncs the file, so that a killed writer (or a crashed machine) loses at most the messages
written since the last flush.

A failed write (disk full, file too large, I/O error) raises :class:`BagWriteError` once and leaves the file
as it was at the last good flush, for ``repair_bag``; :class:`RecordStats` is what a recorder received,
lost and wrote per topic (stored in ``custom_data`` as :data:`STATS_KEY`).
"""
from __future__ import annotations

import json
import os
import shutil
from contextlib import suppress
from dataclasses import asdict, dataclass
from datetime import datetime
from pathlib import Path
from typing import Callable

from .definitions import BagError, make_typestore, message_definition, normalize_type, register_type

ROSBAG_VERSION = 9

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


def _fsync_dir(path: Path) -> None:
    """fsync a directory, so that the files just created in it survive a crash of the machine."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    except OSError as exc:
        raise BagWriteError(path, exc) from exc
    finally:
        os.close(fd)


class BagWriteError(BagError):
    """Writing the bag failed with ``os_error`` (ENOSPC, EFBIG, EIO, ...); the file holds what the last
    successful flush wrote."""

    def __init__(self, file: Path, os_error: OSError):
        self.file, self.os_error = file, os_error
        super().__init__(f"cannot write {file}: {os_error}")


class BagWriter:
    """A rosbag2 (version 9, MCAP) bag being recorded, as rosbag2 Jazzy writes it, through
    ``rosbags.rosbag2.Writer`` (its subclass :class:`.rosbag2_jazzy.JazzyWriter`).

    ``path`` is the bag directory; it must not exist (a bag is never overwritten). After a
    :class:`BagWriteError` (kept as ``error``) every write and flush raises it again without touching the
    disk, and :meth:`close` only releases the file (no summary, no metadata.yaml: ``repair_bag`` restores
    the flushed prefix).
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
        self.bytes: dict[str, int] = {}          # serialized message bytes written, per topic
        self.flushed_count = 0
        self.file_bytes = 0                       # size of the MCAP file at the last flush
        self.error: BagWriteError | None = None
        self._written = 0

    # -- life cycle --
    def open(self) -> "BagWriter":
        from rosbags.rosbag2.errors import WriterError

        from .rosbag2_jazzy import JazzyWriter
        writer = JazzyWriter(self.path, version=ROSBAG_VERSION)
        try:
            writer.open()
        except (WriterError, OSError) as exc:
            raise BagError(f"{str(self.path)!r}: cannot create the bag: {exc}") from exc
        storage = writer.storage
        if not all(hasattr(storage, a) for a in ("close_chunk", "chunk", "bio")):
            writer.abort()
            raise BagError("the installed rosbags MCAP writer has no chunk flushing (close_chunk/chunk/bio); "
                           "use rosbags 0.11.x as pinned in requirements.txt")
        self._writer = writer
        try:       # the header reaches the disk now: a full disk or unwritable folder is refused here
            self.flush()
            _fsync_dir(self.path)
        except BagWriteError as exc:
            self.close()
            shutil.rmtree(self.path, ignore_errors=True)     # the folder rosbags just created
            raise BagError(f"{str(self.path)!r}: cannot write the bag: {exc.os_error}") from None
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
        self.bytes[topic] = 0
        return conn

    def _io(self, operation: Callable, *args):
        """Run a disk operation; the first OSError becomes ``self.error`` (BagWriteError), raised now and
        by every later call."""
        if self.error is not None:
            raise self.error
        try:
            return operation(*args)
        except OSError as exc:
            self.error = BagWriteError(self.mcap_path, exc)
            raise self.error from exc

    def write(self, topic: str, timestamp_ns: int, data: bytes) -> None:
        """Append one message (rosbags writes a chunk to the file by itself at 1 MiB: BagWriteError)."""
        self._io(self._writer.write, self.connections[topic], int(timestamp_ns), data)
        self.counts[topic] += 1
        self.bytes[topic] += len(data)
        self._written += 1

    def _flush_to_disk(self) -> None:
        storage = self._writer.storage
        if any(storage.chunk.msgs.values()):
            storage.close_chunk()
        storage.bio.flush()
        os.fsync(storage.bio.fileno())
        self.file_bytes = storage.bio.tell()

    def flush(self) -> int:
        """Close the pending MCAP chunk (when it holds messages), write it and fsync the file.

        After this neither a SIGKILL of the process nor a crash of the machine loses anything written so
        far. Returns the number of messages on disk. (rosbags closes a chunk by itself only at 1 MiB.)
        BagWriteError when the disk refuses (the file then ends with a torn chunk after the last flush).
        """
        self._io(self._flush_to_disk)
        self.flushed_count = self._written
        return self.flushed_count

    def close(self) -> None:
        """Write the MCAP summary/index and metadata.yaml (rosbags does both on close; metadata.yaml and
        the ``rosbag2`` record in the Jazzy form).

        After an earlier BagWriteError the file is only released (a second error there is ignored: the
        first one stands). A failure while closing raises BagWriteError (the bag is then left for repair).
        """
        if self._writer is None:
            return
        writer, self._writer = self._writer, None
        failed_before = self.error is not None
        if not failed_before:
            try:
                writer.close()
                self.flushed_count = self._written
                return
            except OSError as exc:
                self.error = BagWriteError(self.mcap_path, exc)
        with suppress(Exception):      # rosbags' abort closes the file (flushing its buffer may fail again)
            writer.abort()
        if not failed_before:
            raise self.error

    @property
    def total(self) -> int:
        return self._written

    def __enter__(self) -> "BagWriter":
        return self.open()

    def __exit__(self, *exc) -> None:
        self.close()


# -- what a recording received, lost and wrote ----------------------------------------------------------

#: The ``custom_data`` key of a recorder's :meth:`RecordStats.as_dict` (JSON), written when the bag closes.
STATS_KEY = "recorder_stats"


@dataclass
class TopicStats:
    """One recorded topic: messages received; lost as the middleware reported them (the subscription's
    message-lost event); the publishers' sequence numbers never received: ``lost_sequence`` between the
    first one received and the last (what a full subscription queue overwrote, a publisher's KEEP_LAST
    history dropped or the transport lost) and ``before_first``, those below the first one received (lost
    the same ways before the first delivery, or published before the recorder's subscription matched;
    the recorder subscribes the suite's topics before their publishers exist, so for them these are lost
    too). ``sequence_checked`` turns off when several publishers share the topic (their numbers
    interleave); the middleware's count remains."""
    received: int = 0
    lost_middleware: int = 0
    lost_sequence: int = 0
    before_first: int = 0
    sequence_checked: bool = True
    last_sequence: int | None = None


class RecordStats:
    """Per-topic counts of a recording and the receive -> write lag; see :class:`TopicStats`."""

    def __init__(self):
        self.topics: dict[str, TopicStats] = {}
        self.lag_s = 0.0          # the largest lag since the last take_lag()
        self.lag_max_s = 0.0      # the largest lag of the recording

    def topic(self, name: str) -> TopicStats:
        return self.topics.setdefault(name, TopicStats())

    def received(self, topic: str, sequence: int | None, single_publisher: Callable[[], bool]) -> int:
        """Count a message with its publication sequence number (None or 0: not provided); return how
        many were found missing right before it. ``single_publisher()`` is asked only at a gap."""
        s = self.topic(topic)
        s.received += 1
        if not sequence or not s.sequence_checked:
            return 0
        last, s.last_sequence = s.last_sequence, int(sequence)
        if last is not None and sequence == last + 1:
            return 0
        if last is not None and not single_publisher():
            s.sequence_checked = False            # numbers of several publishers: no count from them
            s.lost_sequence = s.before_first = 0
            return 0
        if last is None or sequence <= last:         # the first message, or a restarted publisher's
            s.before_first += int(sequence) - 1
            return 0
        gap = int(sequence) - last - 1
        s.lost_sequence += gap
        return gap

    def lost(self, topic: str, count: int, total: int = 0) -> None:
        """Messages the middleware reports lost: the message-lost event's ``total_count_change``, or its
        ``total_count`` where that is higher (the change counts since the status was last read, which may
        not be the read this event came from; docs: spacecraft_gnc/ros/peers.py)."""
        s = self.topic(topic)
        s.lost_middleware = max(s.lost_middleware + int(count), int(total))

    def lag(self, seconds: float) -> None:
        self.lag_s = max(self.lag_s, seconds)
        self.lag_max_s = max(self.lag_max_s, seconds)

    def take_lag(self) -> float:
        value, self.lag_s = self.lag_s, 0.0
        return value

    def lost_count(self, topic: str, written: int) -> int:
        """Lost on ``topic``: the larger of the middleware's count and the sequence numbers never received
        (they may see the same loss), plus what was received but not written (the recorder's own drops).
        Then published = written + lost, once a publisher's last message arrived (with a reliable writer
        it always does: a KEEP_LAST queue keeps the newest)."""
        s = self.topic(topic)
        return max(s.lost_middleware, s.lost_sequence + s.before_first) + max(0, s.received - written)

    def as_dict(self, written: dict[str, int], data_bytes: dict[str, int]) -> dict:
        topics = {}
        for name in sorted(set(self.topics) | set(written)):
            s = self.topic(name)
            fields = {k: v for k, v in asdict(s).items() if k != "last_sequence"}
            topics[name] = {**fields, "written": written.get(name, 0), "bytes": data_bytes.get(name, 0),
                            "lost": self.lost_count(name, written.get(name, 0))}
        return {"topics": topics, "lost": sum(t["lost"] for t in topics.values()),
                "bytes": sum(data_bytes.values()), "lag_max_s": round(self.lag_max_s, 6)}

    def to_json(self, written: dict[str, int], data_bytes: dict[str, int]) -> str:
        return json.dumps(self.as_dict(written, data_bytes), sort_keys=True)
