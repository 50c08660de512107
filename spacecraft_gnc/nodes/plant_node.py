"""plant_node: the simulated gyrostat (perturbed inertia J~ of eq. 76 by default), a managed node.

It owns the suite's time base. In lock-step mode (default) simulated time is published on ``/clock``
and every state is stamped with it; the other nodes run with ``use_sim_time``. In real-time mode there is
no ``/clock``: states are stamped with the wall clock, as every other node's.

A converged reference on ``reference_trajectory`` (latched) starts a **run**: a new ``run_id``, step 0
at the reference's initial state, at the reference's ``start_time`` (or the current time if that has
passed: time never runs backwards). The plant publishes ``GyrostatState`` on ``state`` (frame ``eci``,
child frame ``body_frame``, with the reference id, run id and step) and applies ``RotorTorque`` commands of
``torque_command`` with :class:`adcs_tracker.plant.GyrostatPlant`, only those for its current reference,
run and step (the others are rejected and counted). An unconverged reference is refused unless
``accept_unconverged``; the same reference again is ignored.

Modes (``mode``, read-only): ``lockstep`` advances when the command answering the current step arrives, by
its ``duration``; ``realtime`` advances on a wall-clock timer at ``dt``.
Missing command rule (``missing_command``, live: ``hold`` | ``zero``): once the loop has started, a step
whose command has not arrived within ``command_timeout`` s (live; wall time, steady clock) or by the next
tick (real-time) is advanced with the last applied torque or zero torque, and counted.
Before the first command the current state is published again whenever a new subscriber matches, so a
tracker that starts late still gets it.

``plant_status`` (latched ``PlantStatus``) reports the run once a second and once more when it ends
(``done``); ``/diagnostics`` carries the same figures, and ``wheel_names``: the names of rotors 0..3 of
every rotor array (state, torque, reference sample).

For viewers, with each state (after it): the flown attitude as ``geometry_msgs/PoseStamped`` on ``pose``
(frame eci, zero position) and the transform eci -> ``body_frame`` on ``/tf`` (``tf2_msgs/TFMessage``),
both stamped with the state's stamp (:mod:`spacecraft_gnc.ros.viz`); not built when nobody subscribes.
With ``viz_period`` > 0 they go with a state only when its stamp is at least that much simulated time after
the last ones of the run (a viewer needs far fewer than the lock-step loop's thousands per second of wall
time; docs/performance_ros.md).
"""
from __future__ import annotations

import math
import time
import uuid

import numpy as np
from geometry_msgs.msg import PoseStamped
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rosgraph_msgs.msg import Clock
from spacecraft_gnc_msgs.msg import GyrostatState, PlantStatus, ReferenceTrajectory, RotorTorque
from tf2_msgs.msg import TFMessage

from adcs_planner.spacecraft import load_spacecraft
from adcs_planner.state import MOMENTUM, QUAT
from adcs_tracker.plant import GyrostatPlant

from ..ros import names
from ..ros.conversions import BODY, LoopMessages, reference_from_msg
from ..ros.diagnostics import OK, WARN
from ..ros.managed import ManagedNode
from ..ros.params import ParamError, ParamSpec
from ..ros.peers import PeerWatch
from ..ros.qos import LATCHED, STREAM, TF, WATCHED_LATCHED, WATCHED_STREAM
from ..ros.runtime import run_node
from ..ros.viz import AttitudeMessages

WHEEL_NAMES = ("rw1", "rw2", "rw3", "rw4")

PARAMS = (
    ParamSpec("mode", "lockstep", "lockstep (advance when the step's command arrives; publishes /clock) or "
              "realtime (fixed-rate wall-clock timer)", choices=("lockstep", "realtime")),
    ParamSpec("dt", 0.1, "real-time step, and the step used when a command is missing [s]", low=1e-4, high=10.0),
    ParamSpec("inertia", "perturbed", "plant inertia: perturbed (J~, eq. 76) or nominal (J)",
              choices=("perturbed", "nominal")),
    ParamSpec("spacecraft_file", "", "YAML spacecraft file; empty: Table 1"),
    ParamSpec("body_frame", BODY, "the body frame's name (GyrostatState.child_frame_id)"),
    ParamSpec("missing_command", "hold", "rule for a missing command: hold the last applied torque, or zero",
              choices=("hold", "zero"), read_only=False),
    ParamSpec("command_timeout", 1.0, "lock-step: wall seconds to wait for a step's command before applying "
              "the missing-command rule", low=0.001, high=600.0, read_only=False),
    ParamSpec("disturbance_torque", [0.0, 0.0, 0.0], "constant disturbance torque in body axes [N m]",
              read_only=False),
    ParamSpec("momentum_limit", True, "enforce |r_i| <= r_max"),
    ParamSpec("accept_unconverged", False, "run references whose PTR solve did not converge"),
    ParamSpec("backend", "builtin", "the simulation: builtin (adcs_tracker.plant, RK4) or basilisk (Basilisk's "
              "spacecraft hub and reaction wheels; `make setup-basilisk`; needs a physical inertia)",
              choices=("builtin", "basilisk")),
    ParamSpec("viz_period", 0.0, "simulated seconds between the viewer messages (pose, /tf) of a run; 0: with "
              "every state. A state is always published", low=0.0, high=3600.0),
    ParamSpec("wheel_names", list(WHEEL_NAMES), "names of rotors 0..3 (the columns of A_r): the labels of every "
              "rotor array (rotor_momentum, torque, feedforward); on /diagnostics"),
)
STATUS_PERIOD = 1.0      # [s] wall, between progress reports
OFFER_PERIOD = 5.0       # [s] wall: before the first command, the initial state is published again this often
                         # (longer than a gain design takes, so a normal start sends it once)
TIME_LIMIT_S = 2.0**31 - 1  # builtin_interfaces/Time seconds are int32: a run must end before them
MAX_AHEAD_S = 86400.0       # after its first run, a plant takes references starting at most a day ahead
MAX_STEP_NODES = 2       # a command may hold for at most this many of the reference's node intervals


def time_of(ns: int):
    from builtin_interfaces.msg import Time
    return Time(sec=ns // 10**9, nanosec=ns % 10**9)


def wheel_names(value) -> list[str]:
    names_ = [str(v) for v in value]
    if len(names_) != 4 or not all(n.strip() for n in names_) or len(set(names_)) != 4:
        raise ParamError(f"parameter wheel_names: 4 distinct non-empty names, got {names_}")
    return names_


def run_start_ns(start_time, now_ns: int, horizon_s: float, first_run: bool) -> int:
    """When a run starts [ns]: the reference's ``start_time``, or now if that has passed (time never runs
    backwards). ValueError naming ``start_time`` when the run would end past int32 seconds
    (builtin_interfaces/Time), or, after the first run, when it starts more than MAX_AHEAD_S after now (one
    stray reference would otherwise push the clock decades ahead for every later run)."""
    start_ns = int(start_time.sec) * 10**9 + int(start_time.nanosec)
    if not first_run and start_ns - now_ns > MAX_AHEAD_S * 1e9:
        raise ValueError(f"start_time: {start_ns * 1e-9:.0f} s is more than {MAX_AHEAD_S:.0f} s after the "
                         f"plant's time {now_ns * 1e-9:.0f} s")
    start_ns = max(start_ns, now_ns)
    if start_ns * 1e-9 + horizon_s >= TIME_LIMIT_S:
        raise ValueError(f"start_time: the run would end after {TIME_LIMIT_S:.0f} s, beyond "
                         f"builtin_interfaces/Time's int32 seconds (it starts at {start_ns * 1e-9:.0f} s)")
    return start_ns


def plant_backend(backend: str, spacecraft, inertia: str):
    """The plant class of ``backend``; ParamError when Basilisk is missing or cannot take the inertia."""
    if backend == "builtin":
        return GyrostatPlant
    from adcs_planner.spacecraft import inertia_violation
    from adcs_tracker import basilisk_plant
    if not basilisk_plant.available():
        raise ParamError("parameter backend: basilisk is not installed here (make setup-basilisk)")
    problem = inertia_violation(spacecraft.J)
    if problem:
        raise ParamError(f"parameter inertia: {inertia}: {problem}; Basilisk needs a physical rigid body "
                         f"(inertia:=nominal, or a spacecraft_file with a physical J)")
    return basilisk_plant.BasiliskPlant


def disturbance_vector(value) -> np.ndarray:
    d = np.asarray(value, dtype=float)
    if d.shape != (3,) or not np.all(np.isfinite(d)):
        raise ParamError(f"parameter disturbance_torque: 3 finite values [N m], got {list(value)}")
    return d


class PlantNode(ManagedNode):
    PARAMS = PARAMS

    def __init__(self):
        self.now_ns = 0               # the plant's current time (simulated in lock-step) [ns]
        self.plant = None
        super().__init__(names.PLANT_NODE, health_stamp=self._now_msg)
        self.references_refused = 0
        self.clock_published = 0

    # -- lifecycle ---------------------------------------------------------------------------------------------
    def configure(self, p: dict) -> None:
        self.mode, self.dt, self.body_frame = p["mode"], p["dt"], p["body_frame"]
        self.momentum_limit, self.accept_unconverged = p["momentum_limit"], p["accept_unconverged"]
        self.disturbance = disturbance_vector(p["disturbance_torque"])
        self.wheel_names = wheel_names(p["wheel_names"])
        base = load_spacecraft(p["spacecraft_file"] or None)
        self.spacecraft = base.perturbed() if p["inertia"] == "perturbed" else base
        self.plant_class = plant_backend(p["backend"], self.spacecraft, p["inertia"])
        self.sim_time = self.mode == "lockstep"
        self.state_pub = self.publisher(GyrostatState, names.STATE, STREAM)
        self.clock_pub = self.publisher(Clock, names.CLOCK, STREAM) if self.sim_time else None
        self.status_pub = self.publisher(PlantStatus, names.PLANT_STATUS, LATCHED)
        self.pose_pub = self.publisher(PoseStamped, names.POSE, STREAM)
        self.tf_pub = self.publisher(TFMessage, names.TF, TF)
        self.attitude_msgs = AttitudeMessages(self.body_frame)
        self.loop_msgs = LoopMessages()            # state and clock, updated in place each step
        self.viz_period_ns = int(round(p["viz_period"] * 1e9))
        self._viz_last = None                      # (run id, stamp [ns]) of the last pose and transform
        group = MutuallyExclusiveCallbackGroup()   # one state machine: callbacks never overlap
        self.tracker_watch = PeerWatch(self, names.TORQUE, "tracker")
        self.planner_watch = PeerWatch(self, names.REFERENCE, "planner", severity=WARN)
        self.subscription(ReferenceTrajectory, names.REFERENCE, self._on_reference, WATCHED_LATCHED,
                          callback_group=group, event_callbacks=self.planner_watch.event_callbacks)
        self.subscription(RotorTorque, names.TORQUE, self._on_command, WATCHED_STREAM, callback_group=group,
                          event_callbacks=self.tracker_watch.event_callbacks)
        self.timer(self.dt if self.mode == "realtime" else 0.02, self._on_timer, callback_group=group)
        self.plant, self.reference_id, self.done = None, "", True
        self.health.update(mode=self.mode, inertia=p["inertia"], missing_command=p["missing_command"],
                           command_timeout=p["command_timeout"], rotor_momentum_limit=self.spacecraft.r_max,
                           wheel_names=self.wheel_names)
        self.get_logger().info(f"plant configured: {self.mode}, inertia {p['inertia']}, missing command -> "
                               f"{p['missing_command']}")

    def activate(self) -> None:
        # no /clock yet: the first tick goes out with the first state, when every subscriber has matched
        held, self._held = getattr(self, "_held", None), None
        if held is not None:
            self._on_reference(held)
        self.get_logger().info(f"plant active: waiting for a reference on "
                               f"{self.resolve_topic_name(names.REFERENCE)}")

    def validate_live(self, name, value) -> None:
        if name == "disturbance_torque":
            disturbance_vector(value)

    def apply_live(self, name, value) -> None:
        if name == "disturbance_torque":
            self.disturbance = disturbance_vector(value)
            if self.plant is not None:
                self.plant.disturbance = (lambda t, x, d=self.disturbance: d) if np.any(self.disturbance) else None
        self.health.update(**{name: value})

    # -- time --------------------------------------------------------------------------------------------------
    def _now_msg(self):
        """Now: simulated time in lock-step, the wall clock in real time."""
        if not getattr(self, "sim_time", True):
            return self.get_clock().now().to_msg()
        return time_of(self.now_ns)

    def _publish_clock(self) -> None:
        if self.clock_pub is not None:
            self.clock_pub.publish(self.loop_msgs.clock(self.now_ns))
            self.clock_published += 1

    # -- run control -------------------------------------------------------------------------------------------
    def _on_reference(self, msg) -> None:
        if not self.active:
            self._held = msg                        # latched while inactive: taken on activation
            return
        if msg.reference_id and msg.reference_id == self.reference_id:
            return
        rid = msg.reference_id or msg.schedule_id
        try:
            if not msg.converged and not self.accept_unconverged:
                raise ValueError(f"its solve did not converge ({msg.status!r}); set accept_unconverged to run it")
            ref = reference_from_msg(msg)
            now_ns = self.now_ns if self.sim_time else self.get_clock().now().nanoseconds
            start_ns = run_start_ns(msg.start_time, now_ns, float(ref.t[-1] - ref.t[0]), self.plant is None)
            plant = self.plant_class(self.spacecraft, ref.x[0], self.dt,
                                  disturbance=self.disturbance if np.any(self.disturbance) else None,
                                  t0=float(ref.t[0]), momentum_limit=self.momentum_limit,
                                  max_duration=max(self.dt, MAX_STEP_NODES * float(np.max(np.diff(ref.t)))))
        except ValueError as exc:
            self.references_refused += 1
            self.get_logger().error(f"reference {rid!r} refused: {exc}")
            self.health.set(WARN, f"reference {rid!r} refused", references_refused=self.references_refused,
                            last_refusal=str(exc)[:200])
            return
        self.start_ns = start_ns
        previous = self.run_id if self.plant is not None and not self.done else None
        self.plant, self.reference_id, self.schedule_id = plant, rid, ref.schedule_id
        self.run_id = uuid.uuid4().hex[:12]
        self.t0, self.t_end = float(ref.t[0]), float(ref.t[-1])
        self.step, self.started, self.done = 0, False, False
        self.last_u, self.last_duration = np.zeros(4), self.dt
        self.counts = {"steps": 0, "commands": 0, "missing": 0, "rejected_nan": 0, "rejected_step": 0,
                       "rejected_reference": 0, "states_published": 0}
        self.peak_momentum = float(np.max(np.abs(ref.x[0][MOMENTUM])))
        self._matched, self._offered_at = -1, time.monotonic()
        self._wait_since = self._last_status = self._wall_start = time.monotonic()
        self._pending = None
        self._set_time(0.0)
        replaced = f" (replaces run {previous})" if previous else ""
        self.get_logger().info(f"run {self.run_id} started for reference {rid!r}: {self.t_end - self.t0:.1f} s "
                               f"from t = {self.start_ns * 1e-9:.3f} s{replaced}")
        self.health.set(OK, f"running {rid!r}", run_id=self.run_id, reference_id=rid,
                        references_refused=self.references_refused)
        self._offer_state()

    def _set_time(self, elapsed: float) -> None:
        if self.sim_time:
            self.now_ns = self.start_ns + int(round(elapsed * 1e9))

    def _offer_state(self) -> None:
        """Before the loop starts: publish the current state when a new subscriber has matched, and again
        every OFFER_PERIOD while no command has come (the first command can be lost to discovery: a tracker
        may answer before the plant's torque subscription has matched it; the same state again is answered
        again)."""
        matched = self.state_pub.get_subscription_count()
        now = time.monotonic()
        if matched > max(self._matched, 0) or (matched and now - self._offered_at >= OFFER_PERIOD):
            self._matched = max(matched, self._matched)
            self._offered_at = now
            self._publish_state()

    def _publish_state(self) -> None:
        elapsed = self.plant.t - self.t0
        stamp = time_of(self.start_ns + int(round(elapsed * 1e9)))   # = now_ns in lock-step
        self._publish_clock()                                         # time moves first, then the state
        self.state_pub.publish(self.loop_msgs.state(self.plant.x, self.step, elapsed, stamp,
                                                    child_frame_id=self.body_frame,
                                                    reference_id=self.reference_id, run_id=self.run_id))
        self.counts["states_published"] += 1
        if self.viz_period_ns:
            ns, last = stamp.sec * 10**9 + stamp.nanosec, self._viz_last
            if last is not None and last[0] == self.run_id and ns - last[1] < self.viz_period_ns:
                return
            self._viz_last = (self.run_id, ns)
        q = self.plant.x[QUAT]                    # then what a viewer shows, if anyone listens
        if self.pose_pub.get_subscription_count():
            self.pose_pub.publish(self.attitude_msgs.pose(q, stamp))
        if self.tf_pub.get_subscription_count():
            self.tf_pub.publish(self.attitude_msgs.tf(q, stamp))

    def _advance(self, u, duration: float) -> None:
        self.plant.step(u, dt=duration)
        self.last_u = np.asarray(self.plant.last_applied, dtype=float)
        self.last_duration = duration
        self.step += 1
        self.counts["steps"] += 1
        self.peak_momentum = max(self.peak_momentum, float(np.max(np.abs(self.plant.x[MOMENTUM]))))
        self._wait_since = time.monotonic()
        self._set_time(self.plant.t - self.t0)
        self._publish_state()
        if self.plant.t >= self.t_end - 1e-6:
            self._finish()

    def status_msg(self, done: bool) -> PlantStatus:
        wall = time.monotonic() - self._wall_start
        sim = self.plant.t - self.t0
        msg = PlantStatus(run_id=self.run_id, reference_id=self.reference_id, schedule_id=self.schedule_id,
                          done=done, mode=self.mode, missing_command_rule=self.params["missing_command"],
                          step=self.step, sim_time=sim, sim_time_end=self.t_end - self.t0, wall_time=wall,
                          real_time_factor=sim / wall if wall > 0 else math.inf,
                          references_refused=self.references_refused, peak_rotor_momentum=self.peak_momentum,
                          rotor_momentum_limit=float(self.spacecraft.r_max),
                          **self.counts)
        msg.header.stamp = self._now_msg()
        return msg

    def _report(self, done: bool) -> None:
        msg = self.status_msg(done)
        self.status_pub.publish(msg)
        rejected = self.counts["rejected_nan"] + self.counts["rejected_step"] + self.counts["rejected_reference"]
        self.health.update(step=self.step, sim_time=msg.sim_time, real_time_factor=msg.real_time_factor,
                           peak_rotor_momentum=self.peak_momentum, rejected=rejected,
                           clock_published=self.clock_published, **self.counts)
        if self.peak_momentum > self.spacecraft.r_max * (1 + 1e-9):
            self.health.set(WARN, f"rotor momentum {self.peak_momentum:.4g} above r_max {self.spacecraft.r_max:.4g}")

    def _finish(self) -> None:
        self.done = True
        self._report(True)
        self.health.set(OK, f"run {self.run_id} done: {self.step} steps", done=True)
        self.get_logger().info(f"run {self.run_id} finished: {self.step} steps, {self.counts['missing']} "
                               f"missing, {self.counts['rejected_step'] + self.counts['rejected_nan']} "
                               f"rejected commands")

    def _fallback(self) -> tuple[np.ndarray, float]:
        u = self.last_u if self.params["missing_command"] == "hold" else np.zeros(4)
        return u, self.last_duration

    # -- commands ----------------------------------------------------------------------------------------------
    def _on_command(self, msg) -> None:
        if not self.active or self.plant is None or self.done:
            return
        u = np.asarray(msg.torque, dtype=float)
        if not np.all(np.isfinite(u)) or not (math.isfinite(msg.duration) and msg.duration >= 0.0):
            self.counts["rejected_nan"] += 1
            self.get_logger().error(f"command for step {msg.step} rejected: torque/duration not finite "
                                    f"({u.tolist()}, {msg.duration})")
            return
        if msg.duration > self.plant.max_duration:
            self.counts["rejected_nan"] += 1
            self.get_logger().error(f"command for step {msg.step} rejected: duration {msg.duration:g} s is "
                                    f"above max {self.plant.max_duration:g} s ({MAX_STEP_NODES} node intervals)")
            return
        if msg.reference_id != self.reference_id or msg.run_id != self.run_id:
            self.counts["rejected_reference"] += 1
            if self.counts["rejected_reference"] <= 3:
                self.get_logger().warning(f"command for reference {msg.reference_id!r} run {msg.run_id!r} "
                                          f"ignored: the plant runs {self.reference_id!r} run {self.run_id}")
            return
        if msg.step != self.step:
            self.counts["rejected_step"] += 1
            self.get_logger().warning(f"command for step {msg.step} ignored: the plant is at step {self.step}")
            return
        if not self.started:
            self.started = True
            self._wall_start = time.monotonic()      # the loop's wall time counts from its first command
        self.counts["commands"] += 1
        duration = float(msg.duration) if msg.duration > 0.0 else self.dt
        if self.mode == "lockstep":
            self._advance(u, duration)
        else:
            self._pending = (u, duration)

    def _on_timer(self) -> None:
        if not self.active or self.plant is None or self.done:
            return
        now = time.monotonic()
        if self.started and now - self._last_status >= STATUS_PERIOD:
            self._last_status = now
            self._report(False)
        if not self.started:
            self._offer_state()
            if self.mode == "realtime":
                self.start_ns = self.get_clock().now().nanoseconds   # real time starts with the loop
            return
        if self.mode == "realtime":
            pending, self._pending = self._pending, None
            if pending is None:
                self.counts["missing"] += 1
                pending = self._fallback()
            self._advance(*pending)
        elif now - self._wait_since > self.params["command_timeout"]:
            self.counts["missing"] += 1
            self.get_logger().warning(f"no command for step {self.step} within {self.params['command_timeout']} "
                                      f"s: {self.params['missing_command']} ({self.counts['missing']} missing)")
            self._advance(*self._fallback())


def main(args=None) -> int:
    return run_node(PlantNode, args, executor="events")   # docs/performance_ros.md


if __name__ == "__main__":
    raise SystemExit(main())
