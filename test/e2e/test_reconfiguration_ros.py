"""A wheel fault and its recovery through ROS (docs/onboard.md, Reconfiguration through ROS).

- every fault kind, asked of the plant through its service, is found by the estimator's monitor on the
  right wheel within 1 s of simulated time, on ``wheel_status`` and ``/diagnostics`` (a 10-s reference);
- the whole recovery: plant (sensors) + estimator + tracker (feedback:=estimate) + planner + schedule. A
  wheel stuck at a torque mid-schedule is detected; the tracker designs it out (its torque exactly 0 from
  the hand-over node on), the planner replans the rest of the schedule from the estimate at the first node
  after the detection on the three wheels and publishes it under a new reference id (converged); the plant
  continues the same run with it from that node (no jump of the state), the tracker flies it, and the run
  completes with every step.
"""
from __future__ import annotations

import math
import re
import time

import numpy as np
import pytest

from support.live_node import LiveNode

pytestmark = pytest.mark.ros

DT = 0.1
# the spike is sized above the threshold's torque-scale part at this reference's rw3 command (|u| ~ 0.04 N m
# at t = 4 s: 10% of it over the 1-s window is 0.004 N m s; docs/onboard_faults.md)
KINDS = [("stuck_zero", 0.0, 0.0), ("stuck_torque", 0.02, 0.0), ("friction_spike", 0.02, 0.5), ("lost", 0.0, 0.0)]


def _fault_time(answer) -> float:
    """The fault's start on the run's clock, as the plant's answer says it ('... from t = 4 s in run ...')."""
    return float(re.search(r"from t = ([0-9.eE+-]+) s", answer.message).group(1))


class Loop(LiveNode):
    """A test node keeping the loop's messages: states, torques, references, wheel status, /diagnostics
    (every array, not only each node's latest status), the plant's finished runs."""

    def __init__(self, ros_context):
        from diagnostic_msgs.msg import DiagnosticArray
        from spacecraft_gnc_msgs.msg import GyrostatState, PlantStatus, ReferenceTrajectory, RotorTorque, WheelStatus
        from spacecraft_gnc.ros import names, qos

        super().__init__(ros_context, "reconf_test", watch_diagnostics=False)
        self.got = {key: self.subscribe(cls, topic, profile)
                    for cls, topic, key, profile in ((GyrostatState, names.STATE, "state", qos.STREAM),
                                                     (RotorTorque, names.TORQUE, "torque", qos.STREAM),
                                                     (ReferenceTrajectory, names.REFERENCE, "reference", qos.LATCHED),
                                                     (WheelStatus, names.WHEEL_STATUS, "wheels", qos.LATCHED),
                                                     (DiagnosticArray, names.DIAGNOSTICS, "diag", qos.DIAGNOSTICS))}
        self.got["status"] = []
        self.node.create_subscription(PlantStatus, names.PLANT_STATUS,
                                      lambda m: m.done and self.got["status"].append(m), qos.LATCHED)

    def inject(self, **request):
        from spacecraft_gnc_msgs.srv import InjectWheelFault
        from spacecraft_gnc.ros import names
        return self.call_service(InjectWheelFault, names.INJECT_WHEEL_FAULT, InjectWheelFault.Request(**request),
                                 timeout=10.0)

    def statuses(self, node_name: str):
        return [s for m in self.got["diag"] for s in m.status if s.name.endswith(node_name)]


@pytest.fixture
def loop(ros_context):
    made = Loop(ros_context)
    yield made
    made.close()


def _first_failed(wheel_msgs):
    return next((m for m in wheel_msgs if not all(m.available)), None)


@pytest.mark.parametrize("kind, magnitude, duration", KINDS, ids=[k[0] for k in KINDS])
def test_each_fault_kind_is_detected_on_its_wheel(loop, node_processes, kind, magnitude, duration):
    from adcs_tracker.synthetic import synthetic_reference
    from spacecraft_gnc.ros import names
    from spacecraft_gnc.ros.conversions import reference_msg
    from spacecraft_gnc.ros.diagnostics import status_values
    from spacecraft_gnc_msgs.msg import ReferenceTrajectory
    from spacecraft_gnc.ros import qos

    ref = synthetic_reference("smooth", T=10.0, h=1.0, seed=3)
    ref.report.converged = True
    node_processes.start("plant_node", ros_args=["-p", "command_timeout:=30.0", "-p", "sensors:=true"])
    node_processes.start("estimator_node")
    node_processes.start("tracker_node", ros_args=["-p", f"dt:={DT}", "-p", "feedback:=estimate"])
    pub = loop.node.create_publisher(ReferenceTrajectory, names.REFERENCE, qos.LATCHED)
    loop.spin_until(lambda: pub.get_subscription_count() >= 3, 30.0, "the nodes to subscribe")
    pub.publish(reference_msg(ref, time.time()))
    loop.spin_until(lambda: loop.got["state"], 60.0, "the run's first state")   # the run is in flight
    answer = loop.inject(wheel="rw3", kind=kind, start_time=4.0, magnitude=magnitude, duration=duration)
    assert answer.accepted, answer.message
    t_fault = _fault_time(answer)
    loop.spin_until(lambda: loop.got["status"], 120.0, "the plant to finish the run")
    loop.spin_until(lambda: _first_failed(loop.got["wheels"]) is not None, 5.0,
                    lambda: f"a wheel reported failed (the estimator: "
                            f"{status_values(loop.statuses(names.ESTIMATOR_NODE)[-1])})")
    first = _first_failed(loop.got["wheels"])
    print(f"\n{kind} on rw3 from {t_fault:g} s: detected at {first.detected_at[2]:.2f} s")
    assert first.available == [True, True, False, True] and first.names[2] == "rw3"
    assert t_fault < first.detected_at[2] <= t_fault + 1.0 + 1e-9
    assert loop.got["status"][-1].steps == int(round(10.0 / DT))
    mine = loop.statuses(names.ESTIMATOR_NODE)
    assert any("rw3" in s.message for s in mine) and "rw3" in status_values(mine[-1])["wheels_failed"]


def _schedule():
    """Two 10-deg slews, each followed by five observation nodes, in 40 s (K = 41): the fault comes in the
    first observation run, the replan keeps the second slew."""
    from adcs_planner.quaternion import axis_angle_to_quat, quat_multiply
    from adcs_planner.pointing_schedule import AttitudeTarget, PointingSchedule
    q, targets = np.array([0, 0, 0, 1.0]), []
    for ax, t0 in (([1, 0, 0], 14.0), ([0, 1, 0], 28.0)):
        q = quat_multiply(q, axis_angle_to_quat(ax, math.radians(10.0)))
        targets += [AttitudeTarget(t=t0 + i, q=tuple(q)) for i in range(5)]
    return PointingSchedule(schedule_id="reconf", horizon=40.0, K=41, targets=targets, rho=0.01)


@pytest.mark.slow
def test_recovery_through_ros(loop, node_processes, tmp_path):
    from adcs_planner.pointing_schedule import save_schedule
    from adcs_tracker.error_model import quaternion_error_norm
    from spacecraft_gnc.ros import names
    from spacecraft_gnc.ros.conversions import reference_from_msg, state_array
    from spacecraft_gnc.ros.diagnostics import status_values

    path = save_schedule(_schedule(), tmp_path / "reconf.json")
    node_processes.start("plant_node", ros_args=["-p", "command_timeout:=120.0", "-p", "sensors:=true"])
    node_processes.start("estimator_node")
    node_processes.start("tracker_node", ros_args=["-p", f"dt:={DT}", "-p", "feedback:=estimate",
                                                   "-p", "replan_wait:=90.0"])
    planner = node_processes.start("planner_node")
    node_processes.start("schedule_node", ros_args=["-p", f"schedule_file:={path}"])
    loop.spin_until(lambda: loop.got["state"], 240.0, "the run's first state")
    answer = loop.inject(wheel="rw2", kind="stuck_torque", start_time=15.0, magnitude=0.02)
    assert answer.accepted, answer.message
    t_fault = _fault_time(answer)
    loop.spin_until(lambda: loop.got["status"], 300.0, "the plant to finish the run")
    loop.executor.spin_once(timeout_sec=1.0)

    # detection: rw2, within 1 s, named on /diagnostics
    first = _first_failed(loop.got["wheels"])
    assert first is not None and first.available == [True, False, True, True]
    t_d = first.detected_at[1]
    assert t_fault < t_d <= t_fault + 1.0 + 1e-9
    assert any("rw2" in s.message for s in loop.statuses(names.ESTIMATOR_NODE))

    # the replan: a new reference id, converged, from the first node after the detection
    refs = {m.reference_id: m for m in loop.got["reference"]}
    assert len(refs) == 2, list(refs)
    old, new = loop.got["reference"][0], loop.got["reference"][-1]
    assert new.reference_id != old.reference_id and new.converged
    t_s = float(math.floor(t_d) + 1.0)
    assert new.node_times[0] == pytest.approx(t_s) and new.schedule_id == f"reconf@{t_s:g}s"
    assert "(the estimate)" in planner.log_text()

    # the plant: one run, every step, continued with the new reference from t_s without a jump
    status = loop.got["status"][-1]
    N, k_s = int(round(40.0 / DT)), int(round(t_s / DT))
    assert status.steps == N and status.missing == 0 and status.reference_id == new.reference_id, status
    assert status.rejected_nan == status.rejected_duration == 0
    states = [m for m in loop.got["state"] if m.run_id == status.run_id]
    assert {m.run_id for m in loop.got["state"]} == {status.run_id}
    by_ref = {}
    for m in states:
        by_ref.setdefault((m.reference_id, m.step), m)
    assert sorted(k for r, k in by_ref if r == old.reference_id) == list(range(k_s + 1))
    assert sorted(k for r, k in by_ref if r == new.reference_id) == list(range(k_s, N + 1))
    assert np.array_equal(state_array(by_ref[(old.reference_id, k_s)]), state_array(by_ref[(new.reference_id, k_s)]))

    # the tracker: rw2 designed out (exactly 0 from the hand-over node on), the new reference flown
    torques = [m for m in loop.got["torque"] if m.run_id == status.run_id]
    late = [m for m in torques if m.step >= k_s]
    assert late and all(m.torque[1] == 0.0 and m.feedforward[1] == 0.0 for m in late)
    assert {m.reference_id for m in late} == {new.reference_id}
    assert {m.step for m in late} == set(range(k_s, N))
    values = status_values(loop.statuses(names.TRACKER_NODE)[-1])
    assert values["wheels_in_use"] == "[rw1, rw3, rw4]" and int(values["redesigns"]) == 1
    assert int(values["handovers"]) == 1 and values["reference_id"] == new.reference_id

    # tracking the replanned reference at its observation nodes (eq. 72)
    replanned = reference_from_msg(new)
    nodes = np.flatnonzero(replanned.observe)
    q_e = [quaternion_error_norm(replanned.x[j, :4], state_array(by_ref[(new.reference_id, k_s + 10 * j)])[:4])
           for j in nodes]
    print(f"\nstuck_torque on rw2 from {t_fault:g} s: detected at {t_d:.2f} s, replan from {t_s:g} s "
          f"({new.iterations} iterations), {len(nodes)} observation nodes left, q_e max {max(q_e):.3g}")
    assert len(nodes) == sum(t > t_s for t in [14, 15, 16, 17, 18, 28, 29, 30, 31, 32])
    assert max(q_e) < 0.01
