"""tracker_node: time-varying finite-horizon LQR against the plant (a managed node, thin over the core).

On each converged reference (``reference_trajectory``, latched) it designs the gains for the whole horizon
(:func:`adcs_tracker.lqr.design_tracker`, on a worker thread so states keep being received). Designs are
**sequenced**: each gets a number when its reference arrives, and a finished design is installed only if
no newer one is installed already, so an older design never replaces a newer one.

It answers each ``GyrostatState`` of ``state`` with a ``RotorTorque`` on ``torque_command`` (feed-forward
+ feedback, saturated at u_max; ``duration`` = the step's length) and a ``TrackingError`` on
``tracking_error``, both carrying the state's stamp, reference id, run id and step. A state is answered
only with the gains of the reference it names; a state of a reference whose design is still running
waits (the newest is kept) and is answered when its gains are installed.

For viewers, after the torque and the error of each answered step: the reference sample of the step
(``ReferenceSample`` on ``reference_sample``: the reference on the gains' step grid, ``x_ref[k]`` and the
feed-forward), the reference attitude as ``PoseStamped`` on ``reference_pose`` and as the transform eci ->
``reference_frame`` on ``/tf``, all with the state's stamp; and at most once per simulated second a
``MarkerArray`` on ``line_of_sight``: the ``boresight`` (body axes) of the flown and of the reference
attitude as arrows from the origin in eci, and the target directions as points (the boresight rotated by
the reference's orientation at its observation nodes: the tracker knows the targets only through the
reference; none without observation flags). A viewer message nobody subscribes to is not built. With
``viz_period`` > 0 the sample, pose and transform go only with a step stamped at least that much simulated
time after the last ones of the run (docs/performance_ros.md).

Refused (logged, counted on ``/diagnostics``): a reference whose solve did not converge, unless
``accept_unconverged``; a state with NaN/inf values. Live parameters: ``alpha`` and the weights redesign
the current reference at once (the old gains serve until the new ones are installed);
``accept_unconverged`` applies to the next reference.
"""
from __future__ import annotations

import threading
import time

import numpy as np
from geometry_msgs.msg import PoseStamped
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from spacecraft_gnc_msgs.msg import GyrostatState, ReferenceSample, ReferenceTrajectory, RotorTorque, TrackingError
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import MarkerArray

from adcs_planner.spacecraft import load_spacecraft
from adcs_planner.state import QUAT
from adcs_tracker.lqr import ALPHA_DEFAULT, design_tracker

from ..ros import names
from ..ros.conversions import LoopMessages, reference_from_msg, state_array
from ..ros.diagnostics import ERROR, OK, WARN
from ..ros.managed import ManagedNode
from ..ros.params import ParamError, ParamSpec
from ..ros.peers import PeerWatch
from ..ros.qos import STREAM, TF, WATCHED_LATCHED, WATCHED_STREAM
from ..ros.runtime import run_node
from ..ros.viz import BORESIGHT, AttitudeMessages, boresight_vector, line_of_sight_msg, points, target_directions

PARAMS = (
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
    ParamSpec("boresight", list(BORESIGHT), "payload line of sight in body axes (line_of_sight markers); "
              "default body z, the scenario's pointing axis"),
)
QUATERNION_TOL = 1e-3   # a state's quaternion norm must be within this of 1 (the plant renormalizes each step)
RETRY_PERIOD = 0.05     # [s] a held answer is retried until the plant's subscription has matched
LOS_PERIOD_NS = 10**9   # [ns] of simulated time between line_of_sight marker arrays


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


class TrackerNode(ManagedNode):
    PARAMS = PARAMS

    def __init__(self):
        super().__init__(names.TRACKER_NODE)
        self._lock = threading.Lock()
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
        self.reference_frame = p["reference_frame"]
        self.torque_pub = self.publisher(RotorTorque, names.TORQUE, STREAM)
        self.error_pub = self.publisher(TrackingError, names.TRACKING_ERROR, STREAM)
        self.sample_pub = self.publisher(ReferenceSample, names.REFERENCE_SAMPLE, STREAM)
        self.reference_pose_pub = self.publisher(PoseStamped, names.REFERENCE_POSE, STREAM)
        self.tf_pub = self.publisher(TFMessage, names.TF, TF)
        self.los_pub = self.publisher(MarkerArray, names.LINE_OF_SIGHT, STREAM)
        self.reference_msgs = AttitudeMessages(self.reference_frame)
        self.loop_msgs = LoopMessages()     # torque, error, sample: updated in place (under _answer_lock)
        self.plant_watch = PeerWatch(self, names.STATE, "plant")
        self.planner_watch = PeerWatch(self, names.REFERENCE, "planner", severity=WARN)
        self.subscription(ReferenceTrajectory, names.REFERENCE, self._on_reference, WATCHED_LATCHED,
                          callback_group=MutuallyExclusiveCallbackGroup(),
                          event_callbacks=self.planner_watch.event_callbacks)
        self.subscription(GyrostatState, names.STATE, self._on_state, WATCHED_STREAM,
                          callback_group=MutuallyExclusiveCallbackGroup(),
                          event_callbacks=self.plant_watch.event_callbacks)
        self.timer(RETRY_PERIOD, self._retry, callback_group=MutuallyExclusiveCallbackGroup())
        self.gains, self.gains_ref, self.gains_seq = None, "", 0
        self.targets = []                   # target directions (Points, eci) of the installed gains' reference
        self._los_last = None               # (run id, stamp [ns]) of the last line_of_sight
        self.viz_period_ns = int(round(p["viz_period"] * 1e9))
        self._viz_last = None               # (run id, stamp [ns]) of the last sample, pose and transform
        self.reference = None          # (reference_id, core reference) of the newest accepted reference
        self._seq = 0
        self._designing: dict[int, str] = {}
        self._waiting = None
        self._last_answered = None
        self._update_health()

    def activate(self) -> None:
        held, self._held = getattr(self, "_held", None), None
        if held is not None:
            self._on_reference(held)

    def deactivate(self) -> None:
        with self._lock:
            self._waiting = None

    def validate_live(self, name, value) -> None:
        if name in ("q_weights", "r_weights"):
            weights(name, value, 10 if name == "q_weights" else 4)

    def apply_live(self, name, value) -> None:
        if name == "q_weights":
            self.Q = weights(name, value, 10)
        elif name == "r_weights":
            self.R = weights(name, value, 4)
        if name != "accept_unconverged" and self.reference is not None:
            self._start_design(*self.reference, why=f"{name} changed")   # takes effect now
        self._update_health()

    # -- references and designs --------------------------------------------------------------------------------
    def _on_reference(self, msg) -> None:
        if not self.active:
            self._held = msg                        # latched while inactive: taken on activation
            return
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
        self.reference = (rid, ref)
        self._start_design(rid, ref, why="new reference")

    def _start_design(self, rid: str, ref, why: str) -> None:
        with self._lock:
            self._seq += 1
            seq = self._seq
            self._designing[seq] = rid
        options = {"dt": self.dt or None, "alpha": self.params["alpha"], "Q": self.Q, "R": self.R}
        threading.Thread(target=self._design, args=(seq, rid, ref, options, why), name=f"lqr-design-{seq}",
                         daemon=True).start()
        self._update_health()

    def _design(self, seq: int, rid: str, ref, options: dict, why: str) -> None:
        t0 = time.perf_counter()
        try:
            gains = design_tracker(ref, self.spacecraft, **options)
            targets = points(target_directions(ref, self.boresight))   # built once per design
        except Exception as exc:  # noqa: BLE001  (a numerical failure: report it, keep the old gains)
            with self._lock:
                self._designing.pop(seq, None)
            self.get_logger().error(f"gain design for {rid!r} failed: {exc}")
            self.health.set(ERROR, f"gain design for {rid!r} failed: {exc}"[:200])
            return
        elapsed = time.perf_counter() - t0
        with self._lock:
            self._designing.pop(seq, None)
            if seq < self.gains_seq:
                self.counts["stale_designs"] += 1
                installed = False
            else:
                self.gains, self.gains_ref, self.gains_seq, self.targets = gains, rid, seq, targets
                self.counts["designs"] += 1
                installed = True
        if not installed:
            self.get_logger().warning(f"design {seq} for {rid!r} discarded: a newer design is installed")
            self._update_health()
            return
        self.get_logger().info(f"gains for {rid!r} ready ({why}): {gains.N} steps of {gains.dt:.3g} s in "
                               f"{elapsed:.2f} s")
        self.health.set(OK, f"tracking {rid!r}", design_time_s=elapsed)
        self._update_health()
        self._retry()

    # -- states ------------------------------------------------------------------------------------------------
    def _on_state(self, msg) -> None:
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
            self._waiting = (msg, x)
        self._retry()

    def _retry(self) -> None:
        """Answer the waiting state if its reference's gains are installed and the plant listens."""
        with self._lock:
            if self._waiting is None or self.gains is None:
                return
            msg, x = self._waiting
            if msg.reference_id != self.gains_ref:
                if msg.reference_id not in self._designing.values():
                    self.counts["foreign_states"] += 1
                    self._waiting = None
                return
            if self.torque_pub.get_subscription_count() == 0:
                return                              # nobody would get it yet: keep it
            self._waiting = None
            gains, targets = self.gains, self.targets
        with self._answer_lock:
            self._answer(gains, msg, x, targets)

    def _answer(self, gains, state, x, targets=None) -> None:
        step = int(state.step)
        self._last_answered = (state.run_id, state.step)
        if step >= gains.N:
            self.counts["past_horizon"] += 1
            self._update_health()
            return          # the final state: nothing to command
        info = gains.command_info(step, x)
        if not (np.all(np.isfinite(info["torque"])) and np.all(np.isfinite(info["attitude_error"]))):
            self.counts["nonfinite_commands"] += 1            # never sent: the plant would get garbage
            self.get_logger().error(f"no command for step {step}: the feedback is not finite for this state")
            return
        # the torque first: it is the lock-step's critical path (the plant waits for it); the error, as the
        # viewer messages, goes out while the plant steps. Both carry the state's stamp (one time base by
        # value, spacecraft_gnc.bag.timebase)
        self.torque_pub.publish(self.loop_msgs.torque(info, step, gains.dt_steps[step], state))
        self.error_pub.publish(self.loop_msgs.error(info, step, state))
        self._publish_reference(gains, step, state, x, targets)       # then what a viewer shows
        self.counts["answered"] += 1
        self.counts["saturated_steps"] += bool(info["saturated"])
        if self.counts["answered"] % 100 == 0:
            self._update_health()

    def _publish_reference(self, gains, step: int, state, x, targets) -> None:
        """The reference of ``step`` as the gains see it (sample, pose, transform), stamped as ``state``
        (at most once per ``viz_period`` of simulated time in a run when it is > 0); the line-of-sight
        markers at most once per LOS_PERIOD_NS. A message nobody subscribes to is not built."""
        x_ref, stamp = gains.x_ref[step], state.header.stamp
        ns = int(stamp.sec) * 10**9 + int(stamp.nanosec)
        viz = self.viz_period_ns == 0
        if not viz:
            last = self._viz_last
            viz = last is None or last[0] != state.run_id or ns - last[1] >= self.viz_period_ns
            if viz:
                self._viz_last = (state.run_id, ns)
        if viz:
            self._publish_reference_viz(gains, step, state, x_ref, stamp)
        last = self._los_last
        if last is None or last[0] != state.run_id or ns - last[1] >= LOS_PERIOD_NS:
            self._los_last = (state.run_id, ns)
            if self.los_pub.get_subscription_count():
                self.los_pub.publish(line_of_sight_msg(x[QUAT], x_ref[QUAT], self.boresight, stamp, targets))

    def _publish_reference_viz(self, gains, step: int, state, x_ref, stamp) -> None:
        if self.sample_pub.get_subscription_count():
            self.sample_pub.publish(self.loop_msgs.sample(x_ref, gains.feedforward(step), step,
                                                          gains.t[step] - gains.t[0], state))
        if self.reference_pose_pub.get_subscription_count():
            self.reference_pose_pub.publish(self.reference_msgs.pose(x_ref[QUAT], stamp))
        if self.tf_pub.get_subscription_count():
            self.tf_pub.publish(self.reference_msgs.tf(x_ref[QUAT], stamp))

    def _update_health(self) -> None:
        self.health.update(gains_ready=self.gains is not None, reference_id=self.gains_ref,
                           designing=len(self._designing), alpha=self.params["alpha"],
                           accept_unconverged=self.params["accept_unconverged"], **self.counts)


def main(args=None) -> int:
    return run_node(TrackerNode, args, executor="events")   # gains are designed on their own threads


if __name__ == "__main__":
    raise SystemExit(main())
