"""What a viewer sees, through ROS: plant_node and tracker_node as processes in a short lock-step loop.

A dynamically consistent synthetic reference (20 s, observation flags every 5th node) is published from
the test, as in test_nodes_loop.py. The plant's ``pose`` and its ``/tf`` transform eci -> body must carry
each state's orientation (to 1e-12) and stamp; the tracker's ``reference_sample`` (one per answered
state), ``reference_pose`` and ``/tf`` eci -> body_reference the reference on the gains' step grid
(``design_tracker(...).x_ref[k]``, to 1e-12) with the state's stamp; ``line_of_sight`` at most once per
simulated second, its arrows along the rotated boresight and its points at the target directions. The
/tf publishers offer the real tf2_msgs/msg/TFMessage hash, RELIABLE + VOLATILE, and the plant reports
its wheel names on /diagnostics.
"""
from __future__ import annotations

import time

import numpy as np
import pytest

from support.ros_helpers import spin_until

pytestmark = pytest.mark.ros

DT = 0.1
JAZZY_TFMESSAGE_HASH = "RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087"   # test_tf2_msgs


def _ns(stamp) -> int:
    return int(stamp.sec) * 10**9 + int(stamp.nanosec)


def _q(msg) -> np.ndarray:
    return np.array([msg.x, msg.y, msg.z, msg.w])


@pytest.fixture(scope="module")
def loop(tmp_path_factory, domain_id):
    """Run the loop once for the module; everything received, by topic, and the graph's /tf endpoints."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PoseStamped
    from spacecraft_gnc_msgs.msg import GyrostatState, PlantStatus, ReferenceSample, ReferenceTrajectory
    from tf2_msgs.msg import TFMessage
    from visualization_msgs.msg import MarkerArray
    from adcs_tracker.synthetic import synthetic_reference
    from spacecraft_gnc.ros import names
    from spacecraft_gnc.ros.conversions import reference_msg
    from spacecraft_gnc.ros.processes import ProcessGroup
    from spacecraft_gnc.ros.qos import DIAGNOSTICS, LATCHED, STREAM, TF

    reference = synthetic_reference("smooth", T=20.0, h=1.0, seed=3)
    reference.report.converged = True
    group = ProcessGroup(domain_id, log_dir=tmp_path_factory.mktemp("viz_logs"))
    context = rclpy.Context()
    rclpy.init(context=context)
    got = {k: [] for k in ("state", "pose", "tf", "sample", "reference_pose", "los", "status", "diag")}
    try:
        node = rclpy.create_node("viz_test", namespace=names.NAMESPACE, context=context)
        subs = {}
        for cls, topic, key, qos in ((GyrostatState, names.STATE, "state", STREAM),
                                     (PoseStamped, names.POSE, "pose", STREAM),
                                     (TFMessage, names.TF, "tf", TF),
                                     (ReferenceSample, names.REFERENCE_SAMPLE, "sample", STREAM),
                                     (PoseStamped, names.REFERENCE_POSE, "reference_pose", STREAM),
                                     (MarkerArray, names.LINE_OF_SIGHT, "los", STREAM),
                                     (DiagnosticArray, names.DIAGNOSTICS, "diag", DIAGNOSTICS)):
            subs[key] = node.create_subscription(cls, topic, got[key].append, qos)
        node.create_subscription(PlantStatus, names.PLANT_STATUS,
                                 lambda m: got["status"].append(m) if m.done else None, LATCHED)
        pub = node.create_publisher(ReferenceTrajectory, names.REFERENCE, LATCHED)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        group.start("plant_node", ros_args=["-p", "command_timeout:=30.0",
                                            "-p", "wheel_names:=['px', 'py', 'pz', 'skew']"])
        group.start("tracker_node", ros_args=["-p", f"dt:={DT}"])
        # matched (the nodes send a viewer message only when someone subscribes): every stream from step 0
        publishers = {"state": 1, "pose": 1, "tf": 2, "sample": 1, "reference_pose": 1, "los": 1}
        spin_until(executor, lambda: all(subs[k].get_publisher_count() >= n for k, n in publishers.items()), 60,
                   "the plant's and tracker's viewer publishers to match")
        end = time.monotonic() + 0.5          # the publishers' side of the match
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        pub.publish(reference_msg(reference, time.time()))
        spin_until(executor, lambda: got["status"], timeout=120, what="the plant to finish the run")
        end = time.monotonic() + 1.0
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        tf_endpoints = node.get_publishers_info_by_topic(names.TF)     # by now the graph knows their nodes
        executor.shutdown()
        node.destroy_node()
    finally:
        group.stop_all()
        context.try_shutdown()
    return {"reference": reference, "got": got, "tf_endpoints": tf_endpoints}


@pytest.fixture(scope="module")
def gains(loop):
    from adcs_planner.spacecraft import default_spacecraft
    from adcs_tracker.lqr import design_tracker
    return design_tracker(loop["reference"], default_spacecraft(), dt=DT)


def _states_by_stamp(got) -> dict:
    states = {}
    for m in got["state"]:
        states.setdefault(_ns(m.header.stamp), m)
    return states


def test_pose_and_tf_carry_each_states_orientation_and_stamp(loop, gains):
    got = loop["got"]
    states = _states_by_stamp(got)
    assert sorted(m.step for m in states.values()) == list(range(gains.N + 1)), "a state was lost"
    poses = {_ns(m.header.stamp): m for m in got["pose"]}
    body = {_ns(t.header.stamp): t for m in got["tf"] for t in m.transforms if t.child_frame_id == "body"}
    assert set(poses) == set(body) == set(states)
    for ns, s in states.items():
        q = _q(s.orientation)
        p, t = poses[ns], body[ns]
        assert p.header.frame_id == t.header.frame_id == "eci"
        assert np.max(np.abs(_q(p.pose.orientation) - q)) <= 1e-12
        assert np.max(np.abs(_q(t.transform.rotation) - q)) <= 1e-12
        assert [p.pose.position.x, p.pose.position.y, p.pose.position.z] == [0.0, 0.0, 0.0]
        assert [t.transform.translation.x, t.transform.translation.y, t.transform.translation.z] == [0.0] * 3
    assert all(len(m.transforms) == 1 for m in got["tf"])


def test_reference_sample_pose_and_tf_are_the_gains_reference(loop, gains):
    """One sample per answered state (steps 0..N-1), stamped as that state, equal to x_ref[k] and u_ff[k]."""
    from adcs_planner.state import MOMENTUM, QUAT, RATE
    got = loop["got"]
    states = _states_by_stamp(got)
    samples = {m.step: m for m in got["sample"]}
    assert sorted(samples) == list(range(gains.N)) and len(got["sample"]) == gains.N
    by_step = {s.step: s for s in states.values()}
    ref_poses = {_ns(m.header.stamp): m for m in got["reference_pose"]}
    ref_tf = {_ns(t.header.stamp): t for m in got["tf"] for t in m.transforms
              if t.child_frame_id == "body_reference"}
    for k, m in samples.items():
        s = by_step[k]
        assert _ns(m.header.stamp) == _ns(s.header.stamp) and m.header.frame_id == "eci"
        assert (m.reference_id, m.run_id) == (s.reference_id, s.run_id)
        assert abs(m.time_from_start - s.time_from_start) <= 1e-9
        x_ref = gains.x_ref[k]
        assert np.max(np.abs(_q(m.orientation) - x_ref[QUAT])) <= 1e-12
        assert np.max(np.abs(np.array([m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z])
                             - x_ref[RATE])) <= 1e-12
        assert np.max(np.abs(np.asarray(m.rotor_momentum) - x_ref[MOMENTUM])) <= 1e-12
        assert np.max(np.abs(np.asarray(m.feedforward) - gains.u_ff[k])) <= 1e-12
        ns = _ns(s.header.stamp)
        assert np.max(np.abs(_q(ref_poses[ns].pose.orientation) - x_ref[QUAT])) <= 1e-12
        assert np.max(np.abs(_q(ref_tf[ns].transform.rotation) - x_ref[QUAT])) <= 1e-12
        assert ref_tf[ns].header.frame_id == "eci"
    assert len(ref_poses) == len(ref_tf) == gains.N


def test_line_of_sight_once_per_sim_second_along_the_boresight(loop, gains):
    from adcs_planner.quaternion import rotate
    from adcs_planner.state import QUAT
    from spacecraft_gnc.ros.viz import FLOWN_ID, REFERENCE_ID, TARGETS_ID
    got, reference = loop["got"], loop["reference"]
    states = _states_by_stamp(got)
    stamps = [_ns(m.markers[0].header.stamp) for m in got["los"]]
    assert np.all(np.diff(stamps) >= 10**9), "more than one marker array per simulated second"
    assert len(stamps) == int(np.ceil(gains.N * DT))              # 20 s: at steps 0, 10, 20, ...
    targets = rotate(reference.x[reference.observe, 0:4], [0.0, 0.0, 1.0])
    for arr, ns in zip(got["los"], stamps):
        s = states[ns]
        by_id = {m.id: m for m in arr.markers}
        assert set(by_id) == {FLOWN_ID, REFERENCE_ID, TARGETS_ID}
        for marker_id, q in ((FLOWN_ID, _q(s.orientation)), (REFERENCE_ID, gains.x_ref[s.step, QUAT])):
            tip = by_id[marker_id].points[1]
            assert np.allclose([tip.x, tip.y, tip.z], rotate(q, [0.0, 0.0, 1.0]), atol=1e-12, rtol=0)
        pts = np.array([[p.x, p.y, p.z] for p in by_id[TARGETS_ID].points])
        assert pts.shape == targets.shape and np.allclose(pts, targets, atol=1e-12, rtol=0)


def test_tf_publishers_offer_the_real_type_reliable_volatile(loop):
    from rclpy.qos import QoSDurabilityPolicy, QoSReliabilityPolicy
    endpoints = loop["tf_endpoints"]
    assert sorted(e.node_name for e in endpoints) == ["plant_node", "tracker_node"]
    for e in endpoints:
        assert e.topic_type == "tf2_msgs/msg/TFMessage"
        assert str(e.topic_type_hash) == JAZZY_TFMESSAGE_HASH
        assert e.qos_profile.reliability == QoSReliabilityPolicy.RELIABLE
        assert e.qos_profile.durability == QoSDurabilityPolicy.VOLATILE


def test_plant_reports_its_wheel_names(loop):
    from spacecraft_gnc.ros.diagnostics import status_values
    values = [status_values(s) for m in loop["got"]["diag"] for s in m.status if s.name.endswith("plant_node")]
    assert values and all(v.get("wheel_names") == "[px, py, pz, skew]" for v in values if "wheel_names" in v)
    assert any("wheel_names" in v for v in values)
