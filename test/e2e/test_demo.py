"""The main job end to end: `gnc demo` (six node processes, the default 600-s scenario, lock-step,
recorded) and its summary, re-checked here from the bag with both readers."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytestmark = [pytest.mark.ros, pytest.mark.slow]


@pytest.fixture(scope="module")
def demo_run(tmp_path_factory, domain_id):
    run_dir = tmp_path_factory.mktemp("demo") / "run"
    gnc = Path(sys.executable).parent / "gnc"
    proc = subprocess.run([str(gnc), "demo", "--run-dir", str(run_dir), "--domain-id", str(domain_id),
                           "--json"], capture_output=True, text=True, timeout=1800)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    summary = json.loads(proc.stdout.strip().splitlines()[-1])
    return run_dir, summary


def test_demo_loop_through_ros_equals_in_process(demo_run):
    run_dir, s = demo_run
    assert s["ok"] and s["reference"]["converged"]
    assert s["lockstep_complete"] and s["states_recorded"] == s["steps"] + 1 == 6001
    assert s["transport_max_state_diff"] <= 1e-6
    for key in ("q_e_max", "q_e_avg", "w_e_max", "w_e_avg"):
        assert abs(s["closed_loop"][key] - s["in_process"]["closed_loop"][key]) <= 1e-6
    assert s["closed_loop"]["max_abs_torque"] <= 0.06 + 1e-12
    assert s["plant"]["missing"] == 0
    assert json.loads((run_dir / "summary.json").read_text())["steps"] == s["steps"]
    assert len(list((run_dir / "plots").glob("*.png"))) >= 5


def test_demo_bag_opens_in_both_readers(demo_run):
    import yaml
    from spacecraft_gnc.ros import names
    from spacecraft_gnc.bag import check_with_mcap, read_run, read_run_mcap
    run_dir, s = demo_run
    bag = run_dir / "bag"
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9 and meta["storage_identifier"] == "mcap"
    counts = {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]}
    a, b = read_run(run_dir), read_run_mcap(run_dir)
    for topic in counts:
        assert len(a[topic]) == len(b[topic]) == counts[topic], topic
    assert counts[names.TORQUE] == s["steps"]
    assert sum(counts.values()) == meta["message_count"]
    # field values agree between the two independent readers
    sa = {m.step: m for _, m in a[names.STATE]}
    sb = {m.step: m for _, m in b[names.STATE]}
    for k in (0, 1000, 6000):
        assert np.allclose(sa[k].rotor_momentum, sb[k].rotor_momentum, rtol=0, atol=0)
        assert sa[k].orientation.w == sb[k].orientation.w
    info = check_with_mcap(run_dir)
    assert info["profile"] == "ros2" and not info["decode_errors"]
    schema = info["schemas"]["spacecraft_gnc_msgs/msg/ReferenceTrajectory"]
    assert schema["encoding"] == "ros2msg" and "std_msgs/Header" in schema["dependencies"]


def test_demo_bag_is_on_one_time_base(demo_run):
    """Every header stamp of every recorded topic is within one control step of a /clock value recorded
    near it: states, commands, errors, schedule, reference, status and diagnostics all on simulated time
    (before, commands and the schedule were stamped with the wall clock, 57 years after the states)."""
    from spacecraft_gnc.bag.timebase import stamp_offsets, time_base_report
    run_dir, s = demo_run
    report = time_base_report(run_dir, 0.1)
    expected = {"/gnc/state", "/gnc/torque_command", "/gnc/tracking_error", "/gnc/reference_trajectory",
                "/gnc/pointing_schedule", "/gnc/planner_status", "/gnc/plant_status", "/diagnostics"}
    assert expected <= set(report["topics"]), sorted(report["topics"])
    assert report["one_base"], {t: v["max_abs_offset_s"] for t, v in report["topics"].items()}
    assert s["time_base"]["one_base"]
    offsets = stamp_offsets(run_dir)
    assert np.all(np.abs(offsets["/gnc/state"]) <= 0.1 + 1e-9)


def test_demo_published_equals_recorded_on_every_topic(demo_run):
    """What each node says it published (its 'published counts' line at shutdown) is what the bag holds,
    topic by topic, /clock and /diagnostics included."""
    _, s = demo_run
    topics = s["messages"]["topics"]
    for name in ("/gnc/state", "/gnc/torque_command", "/gnc/tracking_error", "/clock", "/diagnostics",
                 "/gnc/reference_trajectory", "/gnc/pointing_schedule", "/gnc/planner_status", "/gnc/plant_status"):
        assert name in topics, name
        assert topics[name]["published"] == topics[name]["recorded"] > 0, (name, topics[name])
    assert topics["/gnc/state"]["published"] == s["steps"] + 1
    assert s["messages"]["complete"] and s["messages"]["lost"] == 0
