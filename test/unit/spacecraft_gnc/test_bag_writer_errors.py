"""BagWriter when the disk refuses, its fsync, and RecordStats (the recorder's lost counts), without ROS.

* flush fsyncs the bag file's own descriptor;
* a full disk (ENOSPC injected under the writer) or a file-size limit (RLIMIT_FSIZE in a real writer
  process, SIGXFSZ ignored so write() fails with EFBIG): BagWriteError names the file and the OS error,
  is raised again by every later call without touching the disk, close() does not mask it, and
  repair_bag recovers exactly the messages of the last successful flush;
* a failure inside close() is raised once, with the abort's own error swallowed;
* a disk that refuses the header: open() fails with a BagError naming the folder, which is removed;
* RecordStats: sequence gaps, a restarted publisher, several publishers, middleware counts and drops.
"""
from __future__ import annotations

import errno
import io
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from spacecraft_gnc import bag as B
from spacecraft_gnc.ros import names

STATE = "spacecraft_gnc_msgs/msg/GyrostatState"
TOPIC = names.absolute(names.STATE)       # /gnc/state


@pytest.fixture(scope="module")
def store():
    return B.make_typestore()


def _state_bytes(store, i: int) -> bytes:
    t = store.types
    m = t[STATE](header=t["std_msgs/msg/Header"](t["builtin_interfaces/msg/Time"](i, 0), "eci"),
                 child_frame_id="body", orientation=t["geometry_msgs/msg/Quaternion"](0.0, 0.0, 0.0, 1.0),
                 angular_velocity=t["geometry_msgs/msg/Vector3"](i, 0.0, 0.0), rotor_momentum=np.full(4, 1.0 * i),
                 reference_id="ref", run_id="run", step=i, time_from_start=0.1 * i)
    return bytes(store.serialize_cdr(m, STATE))


class _FullDisk(io.FileIO):
    """A file on a disk with ``budget`` bytes left: writes beyond it are short, then ENOSPC."""

    def __init__(self, path: Path, budget: int):
        super().__init__(path, "ab")
        self.budget = budget

    def write(self, data) -> int:
        if self.budget <= 0:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        n = super().write(bytes(data)[:self.budget])
        self.budget -= n
        return n


def _fill_disk(writer: B.BagWriter, budget: int) -> None:
    """From now on the bag's file has ``budget`` bytes of disk left."""
    storage = writer._writer.storage                   # noqa: SLF001  (fault injection under rosbags)
    storage.bio.flush()
    storage.bio.close()
    storage.bio = io.BufferedWriter(_FullDisk(writer.mcap_path, budget))


def test_flush_fsyncs_the_bag_file(tmp_path, store, monkeypatch):
    synced = []
    real = os.fsync
    monkeypatch.setattr(B.writer.os, "fsync", lambda fd: (synced.append(os.fstat(fd).st_ino), real(fd)))
    w = B.BagWriter(tmp_path / "bag", store).open()
    mcap_inode = w.mcap_path.stat().st_ino
    assert synced.count(mcap_inode) == 1 and (tmp_path / "bag").stat().st_ino in synced   # header + folder
    w.add_topic(TOPIC, STATE)
    w.write(TOPIC, 1, _state_bytes(store, 0))
    assert w.flush() == 1
    assert synced.count(mcap_inode) == 2
    assert w.file_bytes == w.mcap_path.stat().st_size          # everything flushed is on disk
    w.close()


def test_full_disk_raises_once_close_keeps_the_first_error_and_repair_gets_the_flushed(tmp_path, store):
    w = B.BagWriter(tmp_path / "bag", store).open()
    w.add_topic(TOPIC, STATE)
    for i in range(30):
        w.write(TOPIC, 10 + i, _state_bytes(store, i))
    assert w.flush() == 30
    _fill_disk(w, budget=500)                              # less than the next chunk
    for i in range(30, 60):
        w.write(TOPIC, 10 + i, _state_bytes(store, i))   # in memory: the chunk is not written yet
    with pytest.raises(B.BagWriteError) as caught:
        w.flush()
    first = caught.value
    assert first.os_error.errno == errno.ENOSPC
    assert str(first) == f"cannot write {w.mcap_path}: [Errno 28] No space left on device"
    assert w.error is first and w.flushed_count == 30
    with pytest.raises(B.BagWriteError) as again:          # the same error, the disk is not touched again
        w.write(TOPIC, 99, _state_bytes(store, 99))
    assert again.value is first
    with pytest.raises(B.BagWriteError) as again:
        w.flush()
    assert again.value is first
    w.close()                                              # the abort fails too (ENOSPC): not raised
    w.close()
    assert w.error is first
    assert not (tmp_path / "bag" / "metadata.yaml").exists()
    report = B.repair_bag(tmp_path / "bag")
    assert report["repaired"] and report["recovered"] == 30
    assert [m.step for _, m in B.read_run(tmp_path / "bag")[TOPIC]] == list(range(30))


def test_a_failure_in_close_is_raised_once(tmp_path, store):
    w = B.BagWriter(tmp_path / "bag", store).open()
    w.add_topic(TOPIC, STATE)
    for i in range(5):
        w.write(TOPIC, 10 + i, _state_bytes(store, i))
    w.flush()
    _fill_disk(w, budget=0)
    with pytest.raises(B.BagWriteError, match=r"No space left on device") as caught:
        w.close()                                          # summary refused, and the abort's flush too
    assert w.error is caught.value and caught.value.os_error.errno == errno.ENOSPC
    w.close()                                              # nothing left to do, nothing raised
    assert B.repair_bag(tmp_path / "bag")["recovered"] == 5


LIMITED_WRITER = textwrap.dedent("""
    import resource, signal, sys
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)      # else the kernel kills at the limit; now EFBIG
    limit = int(sys.argv[2])
    resource.setrlimit(resource.RLIMIT_FSIZE, (limit, resource.getrlimit(resource.RLIMIT_FSIZE)[1]))
    import numpy as np
    from spacecraft_gnc import bag as B
    sys.path.insert(0, sys.argv[3])
    from test_bag_writer_errors import STATE, _state_bytes
    store = B.make_typestore()
    try:
        w = B.BagWriter(sys.argv[1], store).open()
    except B.BagError as exc:
        print("OPEN", exc, flush=True)
        raise SystemExit(2)
    w.add_topic("/gnc/state", STATE)
    try:
        for i in range(100000):
            w.write("/gnc/state", 10 + i, _state_bytes(store, i))
            if i % 10 == 9:
                print("FLUSHED", w.flush(), flush=True)
    except B.BagWriteError as exc:
        print("ERROR", exc.os_error.errno, exc, flush=True)
    w.close()
    print("CLOSED", w.flushed_count, flush=True)
""")


def _run_limited(tmp_path: Path, limit: int) -> list[list[str]]:
    script = tmp_path / "limited_writer.py"
    script.write_text(LIMITED_WRITER)
    out = subprocess.run([sys.executable, str(script), str(tmp_path / "bag"), str(limit),
                          str(Path(__file__).parent)], capture_output=True, text=True, timeout=120)
    assert out.returncode in (0, 2), out.stderr
    return [line.split(maxsplit=2) for line in out.stdout.splitlines()]


def test_file_size_limit_in_a_real_writer_process(tmp_path):
    """RLIMIT_FSIZE 64 KiB: write() fails with EFBIG like a full disk; the recovered prefix is exactly what
    the last successful flush reported."""
    lines = _run_limited(tmp_path, 64 * 1024)
    flushed = [int(line[1]) for line in lines if line[0] == "FLUSHED"]
    error = [line for line in lines if line[0] == "ERROR"]
    assert flushed and error and lines[-1][0] == "CLOSED", lines
    assert error[0][1] == str(errno.EFBIG) and "File too large" in error[0][2]
    assert str(tmp_path / "bag" / "bag.mcap") in error[0][2]
    assert int(lines[-1][1]) == flushed[-1]
    assert (tmp_path / "bag" / "bag.mcap").stat().st_size <= 64 * 1024
    report = B.repair_bag(tmp_path / "bag")
    print(f"\nRLIMIT_FSIZE 64 KiB: {flushed[-1]} messages flushed before EFBIG, {report['recovered']} recovered")
    assert report["recovered"] == flushed[-1]
    assert [m.step for _, m in B.read_run(tmp_path / "bag")[TOPIC]] == list(range(flushed[-1]))


def test_a_disk_that_refuses_the_header_fails_open(tmp_path):
    lines = _run_limited(tmp_path, 0)
    text = " ".join(lines[0])
    assert lines[0][0] == "OPEN" and "cannot write the bag" in text, lines
    assert f"'{tmp_path / 'bag'}'" in text and "File too large" in text
    assert not (tmp_path / "bag").exists()


# --- RecordStats -----------------------------------------------------------------------------------

def test_record_stats_counts_sequence_gaps_restarts_and_drops():
    stats = B.RecordStats()
    one = lambda: True                                        # noqa: E731
    for seq in (3, 4, 5, 9, 10):                              # 1, 2 before the first; 6, 7, 8 in a gap
        stats.received("/a", seq, one)
    a = stats.topic("/a")
    assert (a.before_first, a.lost_sequence) == (2, 3)
    assert stats.lost_count("/a", written=5) == 5             # published 10 = written 5 + lost 5
    stats.received("/a", 2, one)                              # the publisher restarted: its 1 never came
    stats.received("/a", 3, one)
    assert (a.before_first, a.lost_sequence) == (3, 3)
    stats.lost("/a", 4)                                       # the middleware saw (some of) the same loss
    assert stats.lost_count("/a", written=7) == 6
    stats.lost("/a", 3)                                       # ... or more than the numbers show
    assert stats.lost_count("/a", written=7) == 7
    assert stats.lost_count("/a", written=5) == 9             # and two received were never written
    stats.received("/b", 1, one)
    stats.received("/b", 4, one)
    assert stats.topic("/b").lost_sequence == 2
    for seq in (1, 5):                                        # a second publisher: numbers interleave
        stats.received("/b", seq, lambda: False)
    b = stats.topic("/b")
    assert not b.sequence_checked and (b.lost_sequence, b.before_first) == (0, 0)
    stats.received("/b", 9, one)                              # no longer counted from the numbers
    assert stats.lost_count("/b", written=5) == 0
    stats.received("/c", None, one)                           # no sequence numbers from this rmw
    stats.received("/c", 0, one)
    assert stats.lost_count("/c", written=2) == 0
    stats.lag(0.002)
    stats.lag(0.001)
    assert stats.take_lag() == 0.002 and stats.take_lag() == 0.0 and stats.lag_max_s == 0.002
    d = stats.as_dict({"/a": 7, "/b": 5, "/c": 2}, {"/a": 70, "/b": 50, "/c": 20})
    assert d["topics"]["/a"] == {"received": 7, "written": 7, "lost": 7, "lost_middleware": 7,
                                 "lost_sequence": 3, "before_first": 3, "sequence_checked": True, "bytes": 70}
    assert d["lost"] == 7 and d["bytes"] == 140 and d["lag_max_s"] == 0.002


def test_record_stats_takes_the_middlewares_total_when_a_change_was_read_elsewhere():
    stats = B.RecordStats()
    stats.lost("/a", 0, total=3)                              # an event whose change was already read
    assert stats.topic("/a").lost_middleware == 3
    stats.lost("/a", 2, total=5)                              # change and total agree: counted once
    assert stats.topic("/a").lost_middleware == 5
    stats.lost("/a", 1)                                       # a change alone still adds
    assert stats.topic("/a").lost_middleware == 6
