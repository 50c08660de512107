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
    assert counts[names.absolute(names.TORQUE)] == s["steps"]
    assert sum(counts.values()) == meta["message_count"]
    # field values agree between the two independent readers
    sa = {m.step: m for _, m in a[names.absolute(names.STATE)]}
    sb = {m.step: m for _, m in b[names.absolute(names.STATE)]}
    for k in (0, 1000, 6000):
        assert np.allclose(sa[k].rotor_momentum, sb[k].rotor_momentum, rtol=0, atol=0)
        assert sa[k].orientation.w == sb[k].orientation.w
    info = check_with_mcap(run_dir)
    assert info["profile"] == "ros2" and not info["decode_errors"]
    schema = info["schemas"]["spacecraft_gnc_msgs/msg/ReferenceTrajectory"]
    assert schema["encoding"] == "ros2msg" and "std_msgs/Header" in schema["dependencies"]


def test_demo_bag_is_as_rosbag2_jazzy_writes_it(demo_run):
    """The demo's own bag (not only the golden unit test's): ros_distro jazzy, QoS durations finite or
    rmw's infinite (9223372036 s, 854775807 ns), and every MCAP channel with its topic_type_hash equal to
    metadata.yaml's type_description_hash and to the hash of the schema it embeds."""
    import yaml
    from mcap.reader import make_reader
    run_dir, _ = demo_run
    bag = run_dir / "bag"
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["ros_distro"] == "jazzy"
    hashes = {}
    for t in meta["topics_with_message_count"]:
        tm = t["topic_metadata"]
        hashes[tm["name"]] = tm["type_description_hash"]
        assert tm["type_description_hash"].startswith("RIHS01_") and len(tm["type_description_hash"]) == 71
        for qos in tm["offered_qos_profiles"]:
            for key in ("deadline", "lifespan", "liveliness_lease_duration"):
                d = qos[key]
                assert (d["sec"], d["nsec"]) == (9223372036, 854775807) or d["sec"] < 2**31 - 1, (tm["name"], d)
    (mcap_file,) = bag.glob("*.mcap")
    with open(mcap_file, "rb") as f:
        summary = make_reader(f).get_summary()
    channels = {c.topic: c for c in summary.channels.values()}
    assert set(channels) == set(hashes)
    for topic, channel in channels.items():
        assert channel.metadata["topic_type_hash"] == hashes[topic], topic
        assert "offered_qos_profiles" in channel.metadata


def test_demo_bag_is_on_one_time_base(demo_run):
    """Every header stamp of every recorded topic is within one control step of a recorded /clock value:
    states, commands, errors, schedule, reference, status and diagnostics all on simulated time (before,
    commands and the schedule were stamped with the wall clock, 57 years after the states)."""
    from spacecraft_gnc.bag.timebase import stamp_offsets, time_base_report
    run_dir, s = demo_run
    report = time_base_report(run_dir, 0.1)
    expected = {"/gnc/state", "/gnc/torque_command", "/gnc/tracking_error", "/gnc/reference_trajectory",
                "/gnc/pointing_schedule", "/gnc/planner_status", "/gnc/plant_status", "/diagnostics"}
    assert expected <= set(report["topics"]), sorted(report["topics"])
    assert report["one_base"], {t: v["max_abs_offset_s"] for t, v in report["topics"].items()}
    for topic, v in report["topics"].items():     # every topic to one control step
        assert v["max_abs_offset_s"] <= 0.1 + 1e-9, (topic, v)
    assert s["time_base"]["one_base"]
    offsets = stamp_offsets(run_dir)
    assert np.all(np.abs(offsets["/gnc/state"]) <= 0.1 + 1e-9)


def test_demo_published_equals_recorded_on_every_topic(demo_run):
    """What each node says it published (its 'published counts' line at shutdown) is what the bag holds,
    topic by topic, /clock and /diagnostics included."""
    _, s = demo_run
    topics = s["messages"]["topics"]
    for name in ("/gnc/state", "/gnc/torque_command", "/gnc/tracking_error", "/clock", "/diagnostics",
                 "/gnc/reference_trajectory", "/gnc/pointing_schedule", "/gnc/planner_status", "/gnc/plant_status",
                 "/gnc/pose", "/tf", "/gnc/reference_sample", "/gnc/reference_pose", "/gnc/line_of_sight",
                 "/gnc/tracker_design"):
        assert name in topics, name
        assert topics[name]["published"] == topics[name]["recorded"] > 0, (name, topics[name])
    # every step once, plus the initial state offered again every 5 s while the loop waits for its first
    # command (loop.plant_run.OFFER_PERIOD): the same message again, recorded like the others
    states = topics["/gnc/state"]["published"]
    assert s["steps"] + 1 <= states <= s["steps"] + 1 + 5 and topics["/gnc/pose"]["published"] == states
    assert topics["/gnc/reference_sample"]["published"] == topics["/gnc/reference_pose"]["published"] == s["steps"]
    # the plant's body with each published state (re-offers too), the tracker's reference with each answer
    assert topics["/tf"]["published"] == states + s["steps"]
    assert topics["/gnc/line_of_sight"]["published"] == round(s["sim_time_s"])   # once per simulated second
    # one design, sent with its first command: the analysis flew it (docs/nodes.md, tracker_node)
    assert topics["/gnc/tracker_design"]["published"] == 1 and len(s["designs"]["flown"]) == 1, s["designs"]
    assert s["messages"]["complete"] and s["messages"]["lost"] == 0


# -- what a viewer sees, from the bag through the second reader (mcap + mcap_ros2) ---------------------------
def _ns(stamp) -> int:
    return int(stamp.sec) * 10**9 + int(stamp.nanosec)


def _q(m) -> np.ndarray:
    return np.array([m.x, m.y, m.z, m.w])


@pytest.fixture(scope="module")
def demo_mcap(demo_run):
    """The demo bag's viewer topics, the states and the reference, decoded once by the mcap reader."""
    from spacecraft_gnc.bag import read_run_mcap
    bag = read_run_mcap(demo_run[0])
    return {t: [m for _, m in bag.get(t, [])] for t in ("/gnc/state", "/gnc/pose", "/tf", "/gnc/reference_sample",
                                                        "/gnc/reference_pose", "/gnc/reference_trajectory")}


def test_demo_bag_tf_and_pose_are_the_flown_attitude(demo_mcap):
    """Each recorded state's orientation is on /gnc/pose and on /tf (eci -> body) with the state's stamp,
    to 1e-12, for every step."""
    states = {_ns(m.header.stamp): m for m in demo_mcap["/gnc/state"]}
    assert len(states) == 6001
    poses = {_ns(m.header.stamp): m for m in demo_mcap["/gnc/pose"]}
    body = {_ns(t.header.stamp): t for m in demo_mcap["/tf"] for t in m.transforms if t.child_frame_id == "body"}
    assert set(poses) == set(body) == set(states)
    worst = 0.0
    for ns, st in states.items():
        q = _q(st.orientation)
        assert poses[ns].header.frame_id == body[ns].header.frame_id == st.header.frame_id == "eci"
        worst = max(worst, np.max(np.abs(_q(poses[ns].pose.orientation) - q)),
                    np.max(np.abs(_q(body[ns].transform.rotation) - q)))
    assert worst <= 1e-12, worst


def test_demo_reference_is_plottable_by_time(demo_mcap):
    """/gnc/reference_sample has one sample per answered step, stamped as that step's state, whose
    orientation (and rates, momenta, feed-forward) is the reference on the tracker's step grid,
    design_tracker(reference, Table 1, dt=0.1).x_ref[k] (u_ff[k]), to 1e-12; /gnc/reference_pose and /tf
    eci -> body_reference carry the same orientation."""
    from adcs_planner.spacecraft import default_spacecraft
    from adcs_planner.state import MOMENTUM, QUAT, RATE
    from adcs_tracker.lqr import design_tracker
    from spacecraft_gnc.ros.conversions import reference_from_msg
    (ref_msg,) = demo_mcap["/gnc/reference_trajectory"]
    gains = design_tracker(reference_from_msg(ref_msg), default_spacecraft(), dt=0.1)
    states = {m.step: m for m in demo_mcap["/gnc/state"]}
    samples = sorted(demo_mcap["/gnc/reference_sample"], key=lambda m: m.step)
    assert [m.step for m in samples] == list(range(gains.N)) and gains.N == 6000
    stamps = np.array([_ns(m.header.stamp) for m in samples])
    assert np.all(np.diff(stamps) > 0)
    assert stamps.tolist() == [_ns(states[k].header.stamp) for k in range(gains.N)]
    got = np.array([[*_q(m.orientation), m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z,
                     *m.rotor_momentum] for m in samples])
    want = gains.x_ref[:gains.N]
    assert np.max(np.abs(got[:, QUAT] - want[:, QUAT])) <= 1e-12
    assert np.max(np.abs(got[:, RATE] - want[:, RATE])) <= 1e-12
    assert np.max(np.abs(got[:, MOMENTUM] - want[:, MOMENTUM])) <= 1e-12
    assert np.max(np.abs(np.array([m.feedforward for m in samples]) - gains.u_ff)) <= 1e-12
    assert max(abs(m.time_from_start - states[m.step].time_from_start) for m in samples) <= 1e-9
    by_stamp = {_ns(m.header.stamp): m.step for m in samples}
    ref_tf = [t for m in demo_mcap["/tf"] for t in m.transforms if t.child_frame_id == "body_reference"]
    for name, orientations in (("reference_pose", [(m.header.stamp, m.pose.orientation)
                                                   for m in demo_mcap["/gnc/reference_pose"]]),
                               ("/tf body_reference", [(t.header.stamp, t.transform.rotation) for t in ref_tf])):
        assert len(orientations) == gains.N, name
        err = max(np.max(np.abs(_q(q) - gains.x_ref[by_stamp[_ns(st)], QUAT])) for st, q in orientations)
        assert err <= 1e-12, (name, err)
