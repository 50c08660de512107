"""planner_node: pointing schedules in, PTR-optimized reference trajectories out (a managed node).

Wiring only: each schedule on ``pointing_schedule`` is validated (adcs_planner.pointing_schedule.validation)
and solved (adcs_planner.pointing) off the executor, latest wins
(:class:`spacecraft_gnc.service.latest_job.LatestJob`, serial: the running solve finishes and is published;
of the schedules that come meanwhile only the newest is solved next, each replaced one logged and counted),
so the executor keeps serving ``estimate_slew``.
Out: ``reference_trajectory`` (latched) and ``planner_status``. A wheel reported failed on ``wheel_status``
queues a replan of the rest of the schedule in flight on the remaining wheels from the state at the
hand-over node (``state_estimate`` when an estimator runs, else ``state``;
:class:`spacecraft_gnc.loop.reconfiguration.ReplanWatch`), solved like a schedule and published as a new
reference that continues the run (docs/onboard.md). Validation, the publish policy, the status and the
parameters: docs/nodes.md (planner_node).
"""
from __future__ import annotations

import time
import traceback
import uuid

import numpy as np
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from builtin_interfaces.msg import Time
from spacecraft_gnc_msgs.msg import GyrostatState, PlannerStatus, PointingSchedule, ReferenceTrajectory, WheelStatus
from spacecraft_gnc_msgs.srv import EstimateSlew

from adcs_planner.pointing import solve_pointing
from adcs_planner.replan import replan_pointing
from adcs_planner.slew_table import SlewEstimator, default_estimator, estimate_slew
from adcs_planner.spacecraft import load_spacecraft
from adcs_planner.pointing_schedule.validation import unit_quaternion, validate_schedule

from ..loop.reconfiguration import Replan, ReplanWatch
from ..ros import names
from ..ros.conversions import quaternion_array, reference_msg, schedule_from_msg, state_array
from ..ros.diagnostics import ERROR, OK, WARN
from ..ros.managed import ManagedNode
from ..ros.params import ParamSpec
from ..ros.qos import LATCHED, LATCHED_INBOX, LATCHED_STATUS, STREAM
from ..ros.runtime import run_node
from ..ros.sensor_conversions import failed_wheels
from ..service.latest_job import LatestJob

PARAMS = (
    ParamSpec("spacecraft_file", "", "YAML spacecraft file (inertia, A_r, J_r, r_max, u_max); empty: Table 1"),
    ParamSpec("max_iterations", 0, "PTR iteration limit; 0: the problem's default (Table 2)", low=0, high=1000,
              read_only=False),
    ParamSpec("publish_unconverged", False, "publish references whose solve did not converge (flagged "
              "converged=false); default: report the failure only", read_only=False),
    ParamSpec("slew_table_file", "", "slew table CSV for EstimateSlew; empty: config/slew_table.csv"),
)


class PlannerNode(ManagedNode):
    PARAMS = PARAMS

    def __init__(self):
        super().__init__(names.PLANNER_NODE)
        self.counts = {"accepted": 0, "rejected": 0, "superseded": 0, "converged": 0, "failed": 0,
                       "published": 0, "replans": 0}
        self.solves = None

    def configure(self, p: dict) -> None:
        self.slew_table_file = p["slew_table_file"]
        self.spacecraft = load_spacecraft(p["spacecraft_file"] or None)
        self.reference_pub = self.publisher(ReferenceTrajectory, names.REFERENCE, LATCHED)
        self.status_pub = self.publisher(PlannerStatus, names.PLANNER_STATUS, LATCHED_STATUS)
        self.subscription(PointingSchedule, names.SCHEDULE, self._on_schedule, LATCHED_INBOX,
                          hold_while_inactive=True, callback_group=MutuallyExclusiveCallbackGroup())
        self.service(EstimateSlew, names.ESTIMATE_SLEW, self._on_estimate_slew,
                     callback_group=MutuallyExclusiveCallbackGroup())
        self.timer(1.0, self._heartbeat, callback_group=MutuallyExclusiveCallbackGroup())
        self.watch = ReplanWatch(self.spacecraft.A_r)   # the replan after a wheel fault
        group = MutuallyExclusiveCallbackGroup()
        self.subscription(WheelStatus, names.WHEEL_STATUS, self._on_wheels, LATCHED, callback_group=group)
        for topic, source in ((names.STATE, "truth"), (names.STATE_ESTIMATE, "estimate")):
            self.subscription(GyrostatState, topic, lambda m, s=source: self._on_state(m, s), STREAM,
                              callback_group=group)
        self._solving = None            # (schedule_id, start [s, monotonic]) of the solve under way
        self._progress = {"iteration": 0, "J_vc": float("nan"), "J_tr": float("nan")}
        self._estimator = None
        self._last_solve_time = float("nan")
        self.solves = LatestJob(self._solve, serial=True, name="ptr-solver", on_installed=self._solved,
                                on_error=self._solve_failed, on_superseded=self._superseded)
        self.health.update(state="idle", schedule_id="", iteration=0, last_solve_time_s=self._last_solve_time,
                           max_iterations=p["max_iterations"], publish_unconverged=p["publish_unconverged"],
                           **self.counts)
        self.get_logger().info(f"planner configured (spacecraft {self.spacecraft.name}); schedules on "
                               f"{self.resolve_topic_name(names.SCHEDULE)}")

    def waiting_for(self) -> str:
        return (f"schedules on {self.resolve_topic_name(names.SCHEDULE)} and requests on "
                f"{self.resolve_service_name(names.ESTIMATE_SLEW)}")

    def cleanup(self) -> None:
        self.close()

    def apply_live(self, name, value) -> None:
        self.health.update(**{name: value})

    # -- schedules ------------------------------------------------------------------------------------------
    def _on_schedule(self, msg) -> None:
        sid = msg.schedule_id or f"schedule@{msg.header.stamp.sec}.{msg.header.stamp.nanosec:09d}"
        try:
            schedule = schedule_from_msg(msg)
            schedule.schedule_id = sid
            validate_schedule(schedule, self.spacecraft)
        except (ValueError, TypeError) as exc:
            self.get_logger().error(f"schedule {sid!r} rejected: {exc}")
            self.counts["rejected"] += 1
            self._status(PlannerStatus.REJECTED, sid, message=f"rejected: {exc}")
            self.health.set(WARN, f"schedule {sid!r} rejected: {exc}"[:200], **self.counts)
            return
        self.solves.submit((schedule, msg.start_time))
        self.counts["accepted"] += 1
        self.get_logger().info(f"schedule {sid!r} accepted: {len(schedule.targets)} targets, "
                               f"K = {schedule.K}, horizon {schedule.horizon} s")

    def _on_wheels(self, msg) -> None:
        self._replan(self.watch.wheels(msg.run_id, failed_wheels(msg)))
        if self.watch.note:
            self.get_logger().warning(f"wheel status of run {msg.run_id}: {self.watch.note}")

    def _on_state(self, msg, source: str) -> None:
        stamp_ns = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
        self._replan(self.watch.state(source, msg.run_id, msg.time_from_start, state_array(msg), stamp_ns))

    def _replan(self, replan: Replan | None) -> None:
        if replan is None or not self.active:
            return
        self.solves.submit(replan)
        self.counts["replans"] += 1
        self.get_logger().warning(f"replanning the rest of {replan.schedule.schedule_id!r} from t = "
                                  f"{replan.t_start:g} s (the {replan.source}) without wheel(s) "
                                  f"{list(replan.failed)}")

    def _superseded(self, old, new) -> None:
        self.counts["superseded"] += 1
        self.get_logger().warning(f"schedule {old.payload[0].schedule_id!r} superseded by "
                                  f"{new.payload[0].schedule_id!r} before its solve started (latest wins; "
                                  f"{self.solves.superseded} superseded so far)")

    def _on_iteration(self, record) -> None:
        get = record.get if isinstance(record, dict) else (lambda k, d=None: getattr(record, k, d))
        self._progress = {"iteration": int(get("iteration", 0) or 0), "J_vc": float(get("J_vc", np.nan)),
                          "J_tr": float(get("J_tr", np.nan))}
        self._status(PlannerStatus.SOLVING, self._solving[0] if self._solving else "", message="solving")
        self.health.update(iteration=self._progress["iteration"])

    def _solve(self, job):
        """On the solver thread: the schedule's PTR solve (or a replan's) and its reference."""
        replan = job.payload if isinstance(job.payload, Replan) else None
        schedule = job.payload[0]
        self._progress = {"iteration": 0, "J_vc": float("nan"), "J_tr": float("nan")}
        self._solving = (schedule.schedule_id, time.monotonic())
        self._status(PlannerStatus.SOLVING, schedule.schedule_id, message="solving")
        self.health.set(OK, f"solving {schedule.schedule_id!r}", state="solving", schedule_id=schedule.schedule_id)
        options = {}
        if self.params["max_iterations"] > 0:
            options["N_max"] = int(self.params["max_iterations"])
        if replan is not None:        # the rest, from the node's state; its first node at the state's stamp
            result, reference = replan_pointing(schedule, replan.t_start, replan.x_start, replan.failed,
                                                self.spacecraft, previous=replan.previous,
                                                on_iteration=self._on_iteration, **options)
            origin = replan.stamp_ns - int(round(replan.t_start * 1e9))
            return result, reference, Time(sec=origin // 10**9, nanosec=origin % 10**9)
        result = solve_pointing(schedule, self.spacecraft, on_iteration=self._on_iteration, **options)
        reference = result.to_reference()
        reference.schedule_id = schedule.schedule_id
        return result, reference, job.payload[1]

    def _solved(self, job) -> None:
        """Publish the solve's reference (converged, or with publish_unconverged), report it."""
        schedule, (result, reference, start_time) = job.payload[0], job.result
        rep = reference.report
        ok = bool(rep.converged)
        summary = (f"{'converged' if ok else 'NOT converged'} in {rep.iterations} iterations, "
                   f"{rep.solve_time_s:.2f} s, J_vc = {rep.J_vc:.3g}, J_tr = {rep.J_tr:.3g}")
        self._last_solve_time = float(rep.solve_time_s)
        reference_id = f"{reference.schedule_id}@{uuid.uuid4().hex[:8]}"
        if ok or (self.params["publish_unconverged"] and result.finite):
            self.watch.flying(schedule, reference)
            self.reference_pub.publish(reference_msg(reference, self.get_clock().now(), reference_id, start_time))
            self.counts["published"] += 1
        self.counts["converged" if ok else "failed"] += 1
        self.health.update(state="idle", last_solve_time_s=self._last_solve_time, last_reference_id=reference_id,
                           iteration=rep.iterations, **self.counts)
        if ok:
            self.get_logger().info(f"reference {reference_id!r} published: {summary}")
            self._status(PlannerStatus.CONVERGED, schedule.schedule_id, message=summary)
            self.health.set(OK, f"{schedule.schedule_id!r} converged")
        else:
            self.get_logger().error(f"schedule {schedule.schedule_id!r}: {summary}; {rep.status}")
            self._status(PlannerStatus.FAILED, schedule.schedule_id, message=f"{summary}; {rep.status}")
            self.health.set(WARN, f"{schedule.schedule_id!r} did not converge")
        self._solving = None

    def _solve_failed(self, job, exc) -> None:
        """A bug or a numerical failure: say so, keep serving."""
        sid = job.payload[0].schedule_id
        self.get_logger().error(f"solve of {sid!r} failed: {exc}\n{''.join(traceback.format_exception(exc))}")
        self._status(PlannerStatus.FAILED, sid, message=f"solver error: {exc}")
        self.health.set(ERROR, f"solve of {sid!r} failed: {exc}"[:200])
        self._solving = None

    # -- status ----------------------------------------------------------------------------------------------
    def _status(self, state: int, schedule_id: str, message: str = "") -> None:
        msg = PlannerStatus()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.schedule_id = schedule_id
        msg.state = state
        msg.iteration = self._progress["iteration"]
        msg.j_vc = self._progress["J_vc"]
        msg.j_tr = self._progress["J_tr"]
        solving = self._solving
        msg.elapsed = time.monotonic() - solving[1] if solving else 0.0
        msg.queued = 1 if self.solves.waiting is not None else 0
        msg.superseded = self.solves.superseded
        msg.message = message
        self.status_pub.publish(msg)

    def _heartbeat(self) -> None:
        solving = self._solving
        if solving and self.active:
            self._status(PlannerStatus.SOLVING, solving[0], message="solving")

    # -- EstimateSlew ----------------------------------------------------------------------------------------
    def _on_estimate_slew(self, request, response):
        if not self.active:
            response.success, response.message = False, "planner_node is not active"
            return response
        try:
            q_from = quaternion_array(request.from_orientation)
            q_to = quaternion_array(request.to_orientation)
            for name, q in (("from_orientation", q_from), ("to_orientation", q_to)):
                unit_quaternion(name, q)
            est = estimate_slew(q_from, q_to, exact=request.exact, spacecraft=self.spacecraft,
                                estimator=None if request.exact else self._slew_estimator())
            response.slew_time, response.energy = float(est.t_min_s), float(est.energy_J)
            response.rotation_angle, response.method = float(est.angle_rad), est.method
            response.success = bool(est.success)
            response.message = "ok" if est.success else est.method
        except Exception as exc:
            response.success = False
            response.message = str(exc)
            self.get_logger().warning(f"EstimateSlew failed: {exc}")
        return response

    def _slew_estimator(self):
        if self._estimator is None:
            self._estimator = (SlewEstimator.from_file(self.slew_table_file) if self.slew_table_file
                               else default_estimator())
        return self._estimator

    def close(self) -> None:
        if self.solves is not None:
            self.solves.close()        # a solve under way finishes unpublished


def main(args=None) -> int:
    return run_node(PlannerNode, args, threads=3)


if __name__ == "__main__":
    raise SystemExit(main())
