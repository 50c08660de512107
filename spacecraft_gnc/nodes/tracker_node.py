"""tracker_node: time-varying finite-horizon LQR against the plant (a managed node, thin over the core).

Wiring only: each reference on ``reference_trajectory`` gets its gains designed off the executor
(:func:`adcs_tracker.controllers.design_controller`: the TV-LQR, or the baseline ``controller`` names,
through :class:`spacecraft_gnc.service.latest_job.LatestJob`: designs are sequenced, an older one never
replaces a newer one); each ``GyrostatState`` on ``state`` (``feedback:=estimate``: on ``state_estimate``,
the estimator's) is answered with the gains of the reference it names, by a ``RotorTorque`` on
``torque_command`` and a ``TrackingError`` on ``tracking_error``, then the viewers' ``reference_sample``,
``reference_pose``, ``/tf``
and ``line_of_sight``. Wheel faults (``wheel_status``) and the replan's hand-over: docs/onboard.md. What is
refused, what waits, the viewer topics and the live parameters: docs/nodes.md (tracker_node).
"""
from __future__ import annotations

import threading
import time
from typing import NamedTuple

import numpy as np
from geometry_msgs.msg import PoseStamped
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from spacecraft_gnc_msgs.msg import (GyrostatState, ReferenceSample, ReferenceTrajectory, RotorTorque, TrackerDesign,
                                    TrackingError, WheelStatus)
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import MarkerArray

from adcs_planner.spacecraft import load_spacecraft
from adcs_planner.state import QUAT
from adcs_tracker.controllers import CONTROLLERS, design_controller
from adcs_tracker.lqr import ALPHA_DEFAULT
from adcs_tracker.onboard import FEEDBACK

from ..loop.deadlines import StageTimes
from ..loop.reconfiguration import DROP, EXPIRED, HOLD, TrackerWheels
from ..ros import names
from ..ros.conversions import LoopMessages, design_msg, reference_from_msg, state_array
from ..ros.diagnostics import ERROR, OK, WARN
from ..ros.managed import ManagedNode
from ..ros.params import ParamError, ParamSpec
from ..ros.peers import PeerWatch, watch_alive
from ..ros.qos import DESIGNS, LATCHED, STREAM, TF, WATCHED_LATCHED, WATCHED_STREAM
from ..ros.runtime import run_node
from ..ros.sensor_conversions import failed_wheels
from ..ros.viz import BORESIGHT, AttitudeStream, ReferenceView, boresight_vector, points, target_directions
from ..service.heap import return_large_blocks
from ..service.latest_job import LatestJob

FEEDBACKS = FEEDBACK + ("measured",)
FEEDBACK_TOPICS = {"truth": (names.STATE, "plant"), "estimate": (names.STATE_ESTIMATE, "estimator"),
                   "measured": (names.MEASURED_STATE, "plant")}   # the topic answered, and who sends it
PARAMS = (
    ParamSpec("controller", "tvlqr", "the law flown: the TV-LQR about the reference, or a classical baseline "
              "flying its targets (docs/comparison.md)", choices=CONTROLLERS, read_only=False),
    ParamSpec("dt", 0.1, "control step [s] (snapped so reference nodes are steps); 0: the reference's node "
              "spacing", low=0.0, high=100.0),
    ParamSpec("alpha", ALPHA_DEFAULT, "weight scale at observation nodes (eq. 82)", low=1.0, high=1e6,
              read_only=False),
    ParamSpec("q_weights", [0.0], "diagonal of Q (10 values: attitude phi, rate, rotor momentum errors); "
              "[0.0]: the default weights", read_only=False),
    ParamSpec("r_weights", [0.0], "diagonal of R (4 values, rotor torque); [0.0]: the default weights",
              read_only=False),
    ParamSpec("spacecraft_file", "", "YAML spacecraft file of the design model; empty: Table 1"),
    ParamSpec("accept_unconverged", False, "track references whose solve did not converge", read_only=False),
    ParamSpec("reference_frame", "body_reference", "child frame of the reference attitude's transform eci -> it "
              "on /tf"),
    ParamSpec("viz_period", 0.0, "simulated seconds between the reference's viewer messages (reference_sample, "
              "reference_pose, /tf) of a run; 0: with every answered step", low=0.0, high=3600.0),
    ParamSpec("feedback", "truth", "the state the tracker answers: truth (the plant's state, the paper's loop), "
              "estimate (the estimator's state_estimate, docs/onboard.md) or measured (a dispersed plant's "
              "measured_state, docs/montecarlo.md)", choices=FEEDBACKS),
    ParamSpec("boresight", list(BORESIGHT), "payload line of sight in body axes (line_of_sight markers); "
              "default body z, the scenario's pointing axis"),
    ParamSpec("replan_wait", 0.0, "wall seconds the state at a wheel fault's hand-over node waits for the replan "
              "(docs/onboard.md; below the plant's command_timeout); 0: no wait", low=0.0, high=600.0, read_only=False),
)
QUATERNION_TOL = 1e-3   # a state's quaternion norm must be within this of 1 (the plant renormalizes each step)
RETRY_PERIOD = 0.05     # [s] a held answer is retried until the plant's subscription has matched
STATS_PERIOD = 1.0      # [s] wall, between updates of the answer-time statistics on /diagnostics


def state_problem(x) -> str:
    """Why a state cannot be answered ('' when it can): non-finite values, or a quaternion far from unit."""
    if not np.all(np.isfinite(x)):
        return "non-finite values"
    norm = float(np.linalg.norm(x[QUAT]))
    if abs(norm - 1.0) > QUATERNION_TOL:
        return f"orientation is not a unit quaternion (norm {norm:.6g})"
    return ""


def weights(name: str, value, n: int):
    """None for the default ([0.0]), else ``n`` finite non-negative values (ParamError naming the field)."""
    w = np.asarray(value, dtype=float)
    if w.size == 1 and w[0] == 0.0:
        return None
    if w.shape != (n,) or not np.all(np.isfinite(w)) or np.any(w < 0) or (name == "r_weights" and np.any(w == 0)):
        raise ParamError(f"parameter {name}: {n} finite values >= 0 (> 0 for R), or [0.0] for the default; "
                         f"got {list(value)}")
    return w


class Design(NamedTuple):
    """One gain design: the reference it is for, the design options, and why it was started."""
    reference_id: str
    reference: object
    options: dict
    why: str
    step0: int = 0        # the run step of the reference's first node (a continuing reference's: > 0)


class TrackerNode(ManagedNode):
    PARAMS = PARAMS

    def __init__(self):
        super().__init__(names.TRACKER_NODE)
        self._lock = threading.Lock()       # the waiting state and the counts
        # answers in step order: the first answer of a design comes from its thread, the next from the state
        # callback as soon as the torque is out, while the first one still publishes its reference
        self._answer_lock = threading.Lock()
        self.counts = {"answered": 0, "rejected_nan": 0, "past_horizon": 0, "references_refused": 0,
                       "designs": 0, "stale_designs": 0, "foreign_states": 0, "saturated_steps": 0,
                       "duplicate_states": 0, "nonfinite_commands": 0}

    # -- lifecycle ---------------------------------------------------------------------------------------------
    def configure(self, p: dict) -> None:
        self.dt = p["dt"]
        self.Q, self.R = weights("q_weights", p["q_weights"], 10), weights("r_weights", p["r_weights"], 4)
        self.spacecraft = load_spacecraft(p["spacecraft_file"] or None)   # design model: nominal J
        try:
            self.boresight = boresight_vector(p["boresight"])
        except ValueError as exc:
            raise ParamError(f"parameter {exc}") from None
        self.torque_pub = self.publisher(RotorTorque, names.TORQUE, STREAM)
        self.error_pub = self.publisher(TrackingError, names.TRACKING_ERROR, STREAM)
        pose = AttitudeStream(self.publisher(PoseStamped, names.REFERENCE_POSE, STREAM),
                              self.publisher(TFMessage, names.TF, TF), p["reference_frame"],
                              int(round(p["viz_period"] * 1e9)))
        self.view = ReferenceView(self.publisher(ReferenceSample, names.REFERENCE_SAMPLE, STREAM), pose,
                                  self.publisher(MarkerArray, names.LINE_OF_SIGHT, STREAM), self.boresight)
        self.design_pub = self.publisher(TrackerDesign, names.TRACKER_DESIGN, DESIGNS)
        self._flown = None             # the design job that answered last (under _answer_lock)
        self.loop_msgs = LoopMessages()     # torque and error, updated in place (under _answer_lock)
        state_topic, sender = FEEDBACK_TOPICS[p["feedback"]]
        self.plant_watch = PeerWatch(self, state_topic, sender)
        self.planner_watch = PeerWatch(self, names.REFERENCE, "planner", severity=WARN)
        self.node_watches = watch_alive(self, names.ALIVE_WATCHERS[names.TRACKER_NODE])   # their ~/alive
        self.subscription(ReferenceTrajectory, names.REFERENCE, self._on_reference, WATCHED_LATCHED,
                          hold_while_inactive=True, callback_group=MutuallyExclusiveCallbackGroup(),
                          event_callbacks=self.planner_watch.event_callbacks)
        self.subscription(GyrostatState, state_topic, self._on_state, WATCHED_STREAM,
                          callback_group=MutuallyExclusiveCallbackGroup(),
                          event_callbacks=self.plant_watch.event_callbacks)
        self.subscription(WheelStatus, names.WHEEL_STATUS, self._on_wheels, LATCHED,
                          callback_group=MutuallyExclusiveCallbackGroup())
        self.wheels = TrackerWheels()
        self.timer(RETRY_PERIOD, self._retry, callback_group=MutuallyExclusiveCallbackGroup())
        self.designs = LatestJob(self._design, serial=False, name="lqr-design", on_installed=self._installed,
                                 on_stale=self._stale, on_error=self._design_failed)
        self.reference = None          # (reference_id, core reference, step0) of the newest accepted one
        self._waiting = None           # (state message, x, wall time of its arrival): the newest unanswered
        # a state's arrival to its torque out (wall), and the answer's CPU time [s]
        self.times = StageTimes("tracker_answer", "tracker_answer_cpu")
        self.timer(STATS_PERIOD, self._report_times, callback_group=MutuallyExclusiveCallbackGroup())
        self._last_answered = None
        self._update_health()

    def waiting_for(self) -> str:
        return (f"a reference on {self.resolve_topic_name(names.REFERENCE)} (gains are designed for it), then "
                f"states on {self.resolve_topic_name(FEEDBACK_TOPICS[self.params['feedback']][0])}")

    def deactivate(self) -> None:
        with self._lock:
            self._waiting = None

    def cleanup(self) -> None:
        self.designs.close()           # a design under way is dropped
        self.reference = None          # (nothing to redesign until a reference comes again)

    def validate_live(self, name, value) -> None:
        if name in ("q_weights", "r_weights"):
            weights(name, value, 10 if name == "q_weights" else 4)

    def apply_live(self, name, value) -> None:
        if name == "q_weights":
            self.Q = weights(name, value, 10)
        elif name == "r_weights":
            self.R = weights(name, value, 4)
        if name not in ("accept_unconverged", "replan_wait") and self.reference is not None:
            self._start_design(*self.reference, why=f"{name} changed")   # takes effect now
        self._update_health()

    # -- references and designs --------------------------------------------------------------------------------
    def _on_reference(self, msg) -> None:
        rid = msg.reference_id or msg.schedule_id
        if self.reference is not None and rid == self.reference[0]:
            return                                  # the latched reference again
        try:
            ref = reference_from_msg(msg)
            if not ref.report.converged and not self.params["accept_unconverged"]:
                raise ValueError(f"its solve did not converge ({ref.report.status!r}); set accept_unconverged "
                                 f"to track it anyway")
        except ValueError as exc:
            self.counts["references_refused"] += 1
            self.get_logger().error(f"reference {rid!r} refused: {exc}")
            self.health.set(WARN, f"reference {rid!r} refused", last_refusal=str(exc)[:200])
            self._update_health()
            return
        installed = self.designs.installed
        step0 = 0 if installed is None else self.wheels.continues(installed.result[0].t, installed.payload.step0,
                                                                  rid, ref.t[0])
        if step0:                      # a replan of the rest: flown from that run step
            self.get_logger().info(f"reference {rid!r} continues the run from step {step0}")
        self.reference = (rid, ref, step0)
        self._start_design(rid, ref, step0, why="new reference")

    def _start_design(self, rid: str, ref, step0: int, why: str) -> None:
        options = {"controller": self.params["controller"], "dt": self.dt or None, "alpha": self.params["alpha"],
                   "Q": self.Q, "R": self.R}
        if self.wheels.failed and options["controller"] == "tvlqr":
            options["failed_wheels"] = self.wheels.failed   # designed out (a baseline's command is masked)
        self.designs.submit(Design(rid, ref, options, why, step0))
        self._update_health()

    def _on_wheels(self, msg) -> None:
        """A newly failed wheel: designed out of the flown reference's gains (loop.reconfiguration.TrackerWheels)."""
        wait = self.params["replan_wait"] if self.count_publishers(self.resolve_topic_name(names.REFERENCE)) else 0
        flown = self.reference and self.reference[:2]
        lost = self.wheels.report(failed_wheels(msg), msg.names, msg.run_id, flown, wait)
        if lost:
            self.get_logger().warning(f"wheel(s) {lost} failed (run {msg.run_id}): redesigning without them")
            if self.reference is not None:
                self._start_design(*self.reference, why=f"{lost} failed")

    def _design(self, job):
        """On the design's thread: the gains and the target points of its reference (built once)."""
        d, t0 = job.payload, time.perf_counter()
        gains = design_controller(d.reference, self.spacecraft, **d.options)
        targets = points(target_directions(d.reference, self.boresight))
        return gains, targets, time.perf_counter() - t0

    def _installed(self, job) -> None:
        gains, _, elapsed = job.result
        with self._lock:
            self.counts["designs"] += 1
        self.get_logger().info(f"gains for {job.payload.reference_id!r} ready ({job.payload.why}): {gains.N} "
                               f"steps of {gains.dt:.3g} s in {elapsed:.2f} s")
        self.health.set(OK, f"tracking {job.payload.reference_id!r}", design_time_s=elapsed)
        self._update_health()
        self._retry()

    def _stale(self, job) -> None:
        with self._lock:
            self.counts["stale_designs"] += 1
        self.get_logger().warning(f"design {job.seq} for {job.payload.reference_id!r} discarded: a newer design "
                                  f"is installed")
        self._update_health()

    def _design_failed(self, job, exc) -> None:   # a numerical failure: report it, keep the old gains
        self.get_logger().error(f"gain design for {job.payload.reference_id!r} failed: {exc}")
        self.health.set(ERROR, f"gain design for {job.payload.reference_id!r} failed: {exc}"[:200])

    # -- states ------------------------------------------------------------------------------------------------
    def _on_state(self, msg) -> None:
        arrived = time.monotonic()
        if not self.active:
            return
        x = state_array(msg)
        problem = state_problem(x)
        if problem:
            self.counts["rejected_nan"] += 1
            self.get_logger().error(f"state of step {msg.step} rejected: {problem}")
            return
        if self._last_answered == (msg.run_id, msg.step):
            self.counts["duplicate_states"] += 1     # the plant offers a state again when its command was
                                                     # lost: answered again (the same command)
        with self._lock:
            self._waiting = (msg, x, arrived)
        self._retry()

    def _retry(self) -> None:
        """Answer the waiting state if its reference's gains are installed and the plant listens; drop it
        (counted) when no design for its reference is installed or running."""
        with self._lock:
            installed = self.designs.installed
            if self._waiting is None or installed is None:
                return
            msg, x, arrived = self._waiting
            if self._held(msg, installed):
                return
            if msg.reference_id != installed.payload.reference_id:
                installed, designing = self.designs.snapshot()      # both at one instant
                if msg.reference_id != installed.payload.reference_id:
                    if msg.reference_id not in {job.payload.reference_id for job in designing} and \
                            not self.wheels.hold.active(msg.run_id):     # (a continuing reference may come later)
                        self.counts["foreign_states"] += 1
                        self._waiting = None
                    return
            if self.torque_pub.get_subscription_count() == 0:
                return                              # nobody would get it yet: keep it
            self._waiting = None
        gains, targets, _ = installed.result
        with self._answer_lock:
            cpu = time.thread_time()
            answered = self._answer(gains, msg, x, targets, installed.payload.step0)
            self.times.add(msg.run_id, tracker_answer=time.monotonic() - arrived,
                           tracker_answer_cpu=time.thread_time() - cpu)
            if answered and installed is not self._flown:
                self._flown = installed
                self._publish_design(installed, msg)

    def _publish_design(self, job, state) -> None:
        """A design's first answer: what it was designed with, stamped with the answered state's stamp, so
        that a recording tells which design commanded each step (docs/nodes.md, tracker_node)."""
        d, (_, _, elapsed) = job.payload, job.result
        self.design_pub.publish(design_msg(d.reference_id, job.seq, d.why, d.options, elapsed, state.header.stamp))

    def _held(self, msg, installed) -> bool:
        """The hand-over's hold (loop.reconfiguration.HandoverHold): True while the state waits or is dropped."""
        verdict = self.wheels.verdict(msg, installed.result[0].t, installed.payload.step0, time.monotonic())
        self._waiting = None if verdict == DROP else self._waiting
        if verdict == EXPIRED:
            self.get_logger().warning(f"no replan within replan_wait: step {msg.step} flies the three-wheel redesign")
        return verdict in (HOLD, DROP)

    def _answer(self, gains, state, x, targets=None, step0: int = 0) -> bool:
        """Command ``state`` (True), or count why it gets no command (False)."""
        step = int(state.step) - step0     # the gains' step (a continuing reference starts at run step step0)
        self._last_answered = (state.run_id, state.step)
        if step >= gains.N:
            self.counts["past_horizon"] += 1
            self._update_health()
            return False    # the final state: nothing to command
        info = gains.command_info(step, x)
        self.wheels.mask(info["torque"])                      # a failed wheel: never commanded again
        if not (np.all(np.isfinite(info["torque"])) and np.all(np.isfinite(info["attitude_error"]))):
            self.counts["nonfinite_commands"] += 1            # never sent: the plant would get garbage
            self.get_logger().error(f"no command for step {step}: the feedback is not finite for this state")
            return False
        # the torque first: it is the lock-step's critical path (the plant waits for it); the error, as the
        # viewer messages, goes out while the plant steps. Both carry the state's stamp (one time base by
        # value, spacecraft_gnc.bag.timebase)
        self.torque_pub.publish(self.loop_msgs.torque(info, state.step, gains.dt_steps[step], state))
        self.error_pub.publish(self.loop_msgs.error(info, state.step, state))
        self.view.publish(gains, step, state, x, targets)            # then what a viewer shows
        self.counts["answered"] += 1
        self.counts["saturated_steps"] += bool(info["saturated"])
        if self.counts["answered"] % 100 == 0:
            self._update_health()
        return True

    def _report_times(self) -> None:
        self.health.update(**self.times.diagnostics())

    def _update_health(self) -> None:
        installed, designing = self.designs.snapshot()
        self.health.update(gains_ready=installed is not None,
                           reference_id=installed.payload.reference_id if installed is not None else "",
                           designing=len(designing), controller=self.params["controller"],
                           alpha=self.params["alpha"],
                           accept_unconverged=self.params["accept_unconverged"],
                           wheels_in_use=self.wheels.in_use(), redesigns=self.wheels.redesigns,
                           handovers=self.wheels.handovers, **self.counts)


def main(args=None) -> int:
    return_large_blocks()      # each design's arrays go back to the system when it is replaced (service/heap.py)
    return run_node(TrackerNode, args, executor="events")   # gains are designed on their own threads


if __name__ == "__main__":
    raise SystemExit(main())
