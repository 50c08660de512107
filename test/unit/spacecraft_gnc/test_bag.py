"""spacecraft_gnc.bag without ROS processes: the writer, both readers, definitions and hashes, repair.

The recorder node itself is tested end to end in test_recorder.py; here the same code paths are driven
directly, including a real writer process killed with SIGKILL.
"""
from __future__ import annotations

import json
import math
import os
import shutil
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from spacecraft_gnc import bag as B
from spacecraft_gnc.ros import names

MSG_TYPES = ["AttitudeTarget", "GyrostatState", "PlannerStatus", "PointingSchedule",
             "ReferenceTrajectory", "RotorTorque", "TrackingError"]
SHARE = Path(sys.prefix) / "share" / "spacecraft_gnc_msgs" / "msg"


@pytest.fixture(scope="module")
def store():
    return B.make_typestore()


def _state(store, step: int, scale: float = 1.0):
    t = store.types
    return t["spacecraft_gnc_msgs/msg/GyrostatState"](
        header=t["std_msgs/msg/Header"](t["builtin_interfaces/msg/Time"](step, 17), "eci"),
        child_frame_id="body",
        orientation=t["geometry_msgs/msg/Quaternion"](0.1 * scale, -0.2, 0.3, 0.9),
        angular_velocity=t["geometry_msgs/msg/Vector3"](1e-3 * step, -2.5, scale),
        rotor_momentum=np.array([1.0, 2.0, 3.0, 4.0]) * step * scale, reference_id=f"ref-{step % 3}",
        run_id="run-1", step=step, time_from_start=0.1 * step)


def _latched_qos():
    return [B.make_qos(1, 1, 1, 1, 1, None, None, None)]


def _write_states(store, path: Path, n: int, scale: float = 1.0) -> list:
    msgs = [_state(store, i, scale) for i in range(n)]
    with B.BagWriter(path, store) as w:
        w.add_topic(names.STATE, "spacecraft_gnc_msgs/msg/GyrostatState", _latched_qos())
        for i, m in enumerate(msgs):
            w.write(names.STATE, 1_000_000 + i, bytes(store.serialize_cdr(m, m.__msgtype__)))
    return msgs


def _assert_state_equal(sent, got):
    assert got.step == sent.step
    assert got.header.stamp.sec == sent.header.stamp.sec and got.header.frame_id == sent.header.frame_id
    for f in "xyzw":
        assert getattr(got.orientation, f) == getattr(sent.orientation, f)
    for f in "xyz":
        assert getattr(got.angular_velocity, f) == getattr(sent.angular_velocity, f)
    assert np.array_equal(np.asarray(got.rotor_momentum), sent.rotor_momentum)
    assert got.time_from_start == sent.time_from_start


# --- definitions and hashes --------------------------------------------------------------------------

@pytest.mark.parametrize("name", MSG_TYPES)
def test_definition_is_the_rosbag2_concatenation_and_hash_is_rosidls(name):
    """The embedded text is the original .msg (comments kept) plus each dependency once, and its RIHS01
    hash equals the one rosidl generated at build time."""
    msgtype = f"spacecraft_gnc_msgs/msg/{name}"
    text = B.message_definition(msgtype)
    original = (SHARE / f"{name}.msg").read_text()
    assert text.startswith(original.rstrip("\n"))
    sections = text.split(B.DELIMITER + "\n")
    deps = [s.split("\n", 1)[0] for s in sections[1:]]
    assert all(d.startswith("MSG: ") for d in deps)
    assert len(deps) == len(set(deps)), "a dependency embedded twice"
    rosidl = json.loads((SHARE / f"{name}.json").read_text())["type_hashes"][0]["hash_string"]
    assert B.hash_from_definition(msgtype, text) == rosidl
    assert B.make_typestore().hash_rihs01(msgtype) == rosidl


def test_dependencies_of_schedule_are_complete():
    text = B.message_definition("spacecraft_gnc_msgs/msg/PointingSchedule")
    deps = {line[5:] for line in text.splitlines() if line.startswith("MSG: ")}
    assert deps == {"std_msgs/Header", "builtin_interfaces/Time", "spacecraft_gnc_msgs/GyrostatState",
                    "geometry_msgs/Quaternion", "geometry_msgs/Vector3", "spacecraft_gnc_msgs/AttitudeTarget"}


# --- writing and reading -----------------------------------------------------------------------------

def test_write_then_both_readers_agree(tmp_path, store):
    msgs = _write_states(store, tmp_path / "run" / "bag", 25)
    check = B.verify_bag(tmp_path / "run")
    assert check["agree"], check["problems"]
    assert check["metadata_counts"] == {names.STATE: 25}
    run = B.read_run(tmp_path / "run")
    second = B.read_run_mcap(tmp_path / "run")
    assert [t for t, _ in run[names.STATE]] == [1_000_000 + i for i in range(25)]
    for sent, (_, a), (_, b) in zip(msgs, run[names.STATE], second[names.STATE]):
        _assert_state_equal(sent, a)
        _assert_state_equal(sent, b)
    s = B.bag_summary(tmp_path / "run" / "bag")
    assert s["version"] == 9 and s["storage_identifier"] == "mcap" and s["message_count"] == 25
    assert s["topics"][names.STATE]["offered_qos_profiles"][0]["durability"] == "transient_local"
    assert math.isclose(s["duration_s"], 24e-9)


def _assert_fields_equal(sent, got, where: str = "msg") -> None:
    """Every field of the rosbags message ``sent`` (not the constants) equals ``got``'s (a rosbags dataclass
    or an mcap_ros2 object), recursively; NaN equals NaN."""
    import dataclasses
    for f in dataclasses.fields(sent):
        if f.name.startswith("_") or f.name.isupper():
            continue
        a, b = getattr(sent, f.name), getattr(got, f.name)
        if dataclasses.is_dataclass(a):
            _assert_fields_equal(a, b, f"{where}.{f.name}")
        elif isinstance(a, str):
            assert a == b, f"{where}.{f.name}"
        else:
            assert np.array_equal(np.asarray(a, dtype=float), np.asarray(b, dtype=float), equal_nan=True), \
                f"{where}.{f.name}: {a!r} != {b!r}"


@settings(max_examples=25, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(values=st.lists(st.floats(allow_nan=True, allow_infinity=True, width=64), min_size=3, max_size=3),
       text=st.text(max_size=40), state=st.integers(0, 255), iteration=st.integers(0, 2**32 - 1),
       counts=st.lists(st.integers(0, 2**32 - 1), min_size=2, max_size=2), stamp=st.integers(-2**31, 2**31 - 1))
def test_any_field_values_round_trip(tmp_path_factory, store, values, text, state, iteration, counts, stamp):
    """serialize (rosbags CDR) -> bag -> both readers: every field equal, NaN and infinities included."""
    path = tmp_path_factory.mktemp("rt") / "bag"
    t = store.types
    status = t["spacecraft_gnc_msgs/msg/PlannerStatus"](
        t["std_msgs/msg/Header"](t["builtin_interfaces/msg/Time"](stamp, 2), text), text, state, iteration,
        values[0], values[1], values[2], counts[0], counts[1], text)
    with B.BagWriter(path, store) as w:
        w.add_topic(names.PLANNER_STATUS, status.__msgtype__)
        w.write(names.PLANNER_STATUS, 5, bytes(store.serialize_cdr(status, status.__msgtype__)))
    (_, a), = B.read_run(path)[names.PLANNER_STATUS]
    (_, b), = B.read_run_mcap(path)[names.PLANNER_STATUS]
    _assert_fields_equal(status, a, "rosbags")
    _assert_fields_equal(status, b, "mcap")


def test_writer_refuses_an_existing_bag(tmp_path, store):
    (tmp_path / "bag").mkdir()
    with pytest.raises(B.BagError, match="output_dir .* already exists; refusing to overwrite"):
        B.BagWriter(tmp_path / "bag", store)


def test_find_bag(tmp_path, store):
    with pytest.raises(B.BagError, match="does not exist"):
        B.find_bag(tmp_path / "nothing")
    with pytest.raises(B.BagError, match="holds no bag"):
        B.find_bag(tmp_path)
    _write_states(store, tmp_path / "a", 1)
    assert B.find_bag(tmp_path) == tmp_path / "a"
    _write_states(store, tmp_path / "b", 1)
    with pytest.raises(B.BagError, match="several bags"):
        B.find_bag(tmp_path)
    _write_states(store, tmp_path / "bag", 1)
    assert B.find_bag(tmp_path) == tmp_path / "bag"


# --- a killed writer and its repair ------------------------------------------------------------------

KILLED_WRITER = textwrap.dedent("""
    import sys, time
    import numpy as np
    from spacecraft_gnc import bag as B
    from spacecraft_gnc.ros import names
    path, flushed, extra = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    store = B.make_typestore()
    t = store.types
    def state(i):
        return t["spacecraft_gnc_msgs/msg/GyrostatState"](
            header=t["std_msgs/msg/Header"](t["builtin_interfaces/msg/Time"](i, 0), "eci"),
            child_frame_id="body", orientation=t["geometry_msgs/msg/Quaternion"](0.0, 0.0, 0.0, 1.0),
            angular_velocity=t["geometry_msgs/msg/Vector3"](i, 0.0, 0.0), rotor_momentum=np.full(4, float(i)),
            reference_id="ref", run_id="run", step=i, time_from_start=0.1 * i)
    w = B.BagWriter(path, store).open()
    w.add_topic(names.STATE, "spacecraft_gnc_msgs/msg/GyrostatState")
    for i in range(flushed + extra):
        if i == flushed:
            w.flush()
            print("FLUSHED", w.flushed_count, flush=True)
        w.write(names.STATE, 10**9 + i, bytes(store.serialize_cdr(state(i), state(i).__msgtype__)))
    print("WRITTEN", flush=True)
    time.sleep(60)
""")


def test_sigkilled_writer_loses_only_the_unflushed_chunk(tmp_path):
    bag = tmp_path / "run" / "bag"
    script = tmp_path / "writer.py"
    script.write_text(KILLED_WRITER)
    proc = subprocess.Popen([sys.executable, str(script), str(bag), "120", "30"], stdout=subprocess.PIPE,
                            text=True)
    try:
        assert proc.stdout.readline().split() == ["FLUSHED", "120"]
        assert proc.stdout.readline().strip() == "WRITTEN"
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
        proc.stdout.close()
    assert not (bag / "metadata.yaml").exists()
    with pytest.raises(B.BagError, match="bag-repair"):
        B.read_run(bag)
    report = B.repair_bag(tmp_path / "run")
    assert report["repaired"] and not report["footer_found"]
    assert report["recovered"] == 120, report           # every flushed message, none of the 30 others
    check = B.verify_bag(bag)
    assert check["agree"], check["problems"]
    states = B.read_run(bag)[names.STATE]
    assert [m.step for _, m in states] == list(range(120))
    assert [t for t, _ in states] == [10**9 + i for i in range(120)]
    assert B.bag_summary(bag)["custom_data"]["repaired_messages"] == "120"
    assert (bag / "bag.mcap.damaged").exists()
    # the hash, kept by rosbags only in the summary the killed writer never wrote, is recomputed
    rosidl = json.loads((SHARE / "GyrostatState.json").read_text())["type_hashes"][0]["hash_string"]
    assert B.bag_summary(bag)["topics"][names.STATE]["type_hash"] == rosidl
    again = B.repair_bag(bag)
    assert not again["repaired"] and again["recovered"] == 120


def _chunked_bag(root: Path, store) -> tuple[list, bytes, list[tuple[int, int]]]:
    """40 states in 6 chunks (a flush every 7 messages): (messages, the file's bytes, and per chunk (end
    offset of its record, messages up to and including it)) from the file's own chunk index."""
    from mcap.reader import make_reader
    src = root / "src"
    msgs = []
    with B.BagWriter(src, store) as w:
        w.add_topic(names.STATE, "spacecraft_gnc_msgs/msg/GyrostatState")
        for i in range(40):
            msgs.append(_state(store, i, 0.5))
            w.write(names.STATE, 100 + i, bytes(store.serialize_cdr(msgs[-1], msgs[-1].__msgtype__)))
            if i % 7 == 6:
                w.flush()
    data = (src / "src.mcap").read_bytes()
    with open(src / "src.mcap", "rb") as f:
        chunks = make_reader(f).get_summary().chunk_indexes
    ends = [(c.chunk_start_offset + c.chunk_length, c.message_end_time - 100 + 1)   # log times 100 + i
            for c in sorted(chunks, key=lambda c: c.chunk_start_offset)]
    assert len(ends) == 6 and ends[-1][1] == 40
    return msgs, data, ends


def _repair_cut(root: Path, data: bytes, cut_at: int, msgs: list, name: str) -> int:
    """Repair the first ``cut_at`` bytes as a bag of its own; check what came back; return the count."""
    cut = root / name
    cut.mkdir()
    (cut / f"{name}.mcap").write_bytes(data[:cut_at])
    try:
        report = B.repair_bag(cut)
    except B.BagError as exc:
        assert "not an MCAP file" in str(exc)
        return 0
    if report["recovered"]:
        states = B.read_run(cut)[names.STATE]
        assert len(states) == report["recovered"]
        for sent, (_, got) in zip(msgs, states):
            _assert_state_equal(sent, got)
        assert B.verify_bag(cut)["agree"]
    return report["recovered"]


def _complete_before(ends, cut_at: int) -> int:
    """Messages in the chunks whose record lies wholly before byte ``cut_at``."""
    return max([n for end, n in ends if end <= cut_at], default=0)


@settings(max_examples=30, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(fraction=st.floats(0.0, 1.0))
def test_repair_of_a_file_cut_anywhere_keeps_a_correct_prefix(tmp_path_factory, store, fraction):
    """A bag cut at any byte: a clear BagError (nothing to recover) or a readable prefix holding exactly
    the messages of the chunks wholly before the cut (a lower bound: every one of them; an upper bound:
    none of the torn chunk)."""
    root = tmp_path_factory.mktemp("cut")
    msgs, data, ends = _chunked_bag(root, store)
    cut_at = int(len(data) * fraction)
    assert _repair_cut(root, data, cut_at, msgs, "cut") == _complete_before(ends, cut_at)


def test_repair_at_every_chunk_boundary(tmp_path, store):
    """The cuts that matter, deterministically: one byte short of each chunk's end, at it, one past it."""
    msgs, data, ends = _chunked_bag(tmp_path, store)
    for k, (end, _) in enumerate(ends):
        for cut_at in (end - 1, end, end + 1):
            got = _repair_cut(tmp_path, data, cut_at, msgs, f"cut{k}_{cut_at}")
            assert got == _complete_before(ends, cut_at), (k, cut_at)


# --- the CLI -----------------------------------------------------------------------------------------

def test_cli_bag_info_and_repair(tmp_path, store, capsys):
    from spacecraft_gnc.cli import main
    _write_states(store, tmp_path / "run" / "bag", 5)
    assert main(["bag-info", str(tmp_path / "run")]) == 0
    out = capsys.readouterr().out
    assert names.STATE in out and "spacecraft_gnc_msgs/msg/GyrostatState" in out and "agrees" in out
    assert main(["bag-info", str(tmp_path / "run"), "--json"]) == 0
    info = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert info["topics"][names.STATE]["count"] == 5 and info["second_reader"]["agree"]
    # a killed recording: the metadata.yaml is gone and the summary too (keep only the data section)
    damaged = tmp_path / "killed" / "bag"
    shutil.copytree(tmp_path / "run" / "bag", damaged)
    (damaged / "metadata.yaml").unlink()
    raw = (damaged / "bag.mcap").read_bytes()
    (damaged / "bag.mcap").write_bytes(raw[:raw.index(b"serialized_metadata") - 30])
    assert main(["bag-info", str(tmp_path / "killed")]) == 2
    assert "bag-repair" in capsys.readouterr().err
    assert main(["bag-repair", str(tmp_path / "killed")]) == 0
    assert "recovered 5 messages" in capsys.readouterr().out
    assert main(["bag-repair", str(tmp_path / "killed"), "--json"]) == 0
    assert json.loads(capsys.readouterr().out.strip().splitlines()[-1])["repaired"] is False
    assert os.path.exists(damaged / "metadata.yaml")
