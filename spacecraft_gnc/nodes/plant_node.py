"""plant_node: the simulated gyrostat (perturbed inertia J~ of eq. 76 by default), a managed node that owns
the suite's time base (``/clock`` in lock-step).

Wiring only: a reference on ``reference_trajectory`` starts a run (:class:`spacecraft_gnc.loop.plant_run.PlantRun`
holds the run's state and its rules: the start time, the command gate, the missing-command rule, the counts);
this node feeds it the commands of ``torque_command``, publishes ``/clock`` and each state on ``state``, then
the viewers' ``pose`` and ``/tf``, and reports the run on ``plant_status`` and ``/diagnostics``. Modes,
parameters, topics and counts: docs/nodes.md (plant_node).
"""
from __future__ import annotations

import time

import numpy as np
from geometry_msgs.msg import PoseStamped
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rosgraph_msgs.msg import Clock
from spacecraft_gnc_msgs.msg import GyrostatState, PlantStatus, ReferenceTrajectory, RotorTorque, WheelStatus
from spacecraft_gnc_msgs.srv import InjectWheelFault
from tf2_msgs.msg import TFMessage

from adcs_planner.spacecraft import load_spacecraft
from adcs_planner.state import QUAT

from adcs_tracker.wheel_faults import FaultyPlant

from ..loop.deadlines import Durations, StepLatency
from ..loop.plant_dispersion import PlantDispersion
from ..loop.plant_faults import requested_fault, switch_off_failed
from ..loop.plant_run import PlantRun, plant_class
from ..loop.plant_sensors import PlantSensors
from ..ros import names
from ..ros.conversions import BODY, LoopMessages, reference_from_msg, time_of_ns
from ..ros.diagnostics import OK, WARN
from ..ros.managed import ManagedNode
from ..ros.params import ParamError, ParamSpec, disturbance_vector, wheel_names
from ..ros.peers import PeerWatch, watch_alive
from ..ros.qos import LATCHED, STREAM, TF, WATCHED_LATCHED, WATCHED_STREAM
from ..ros.runtime import run_node
from ..ros.sensor_conversions import failed_wheels
from ..ros.sensor_topics import SensorTopics
from ..ros.viz import AttitudeStream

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
    # -- the onboard loop (docs/onboard.md) ----------------------------------------------------------------
    ParamSpec("sensors", False, "publish the gyro, star tracker and tachometers (the plant steps by the gyro's "
              "period inside each command); false: the paper's loop, the state only"),
    ParamSpec("sensors_file", "", "sensor models (YAML); empty: config/sensors.yaml"),
    ParamSpec("star_tracker_outages", "", "star-tracker outages as a YAML list of [t_start, t_end] [s] on the "
              "reference's clock, e.g. '[[270, 330]]'; empty: the sensors file's"),
    ParamSpec("sensor_seed", 0, "seed of the sensors' noise (each run starts its sensors from it)", low=0,
              high=2**31 - 1),
    ParamSpec("gyro_frame", "gyro", "the gyro's frame (sensor_msgs/Imu header; body -> it on /tf_static)"),
    ParamSpec("star_tracker_frame", "star_tracker", "the star tracker's sensor frame (body -> it on /tf_static)"),
    # -- a dispersed run (docs/montecarlo.md, Monte Carlo run S through ROS) ---------------------------------
    ParamSpec("dispersion_seed", -1, "fly Monte Carlo run S of dispersions_file (its inertia, rotor axes, initial "
              "errors, disturbances, actuators, command delay; its sensor on measured_state, for the tracker's "
              "feedback:=measured) instead of the inertia case; -1: off", low=-1, high=2**31 - 1),
    ParamSpec("dispersions_file", "", "the dispersions of dispersion_seed (YAML); empty: config/dispersions.yaml"),
)
TICK = 0.02     # [s] lock-step: how often the missing-command timeout, the offer and the status are checked


class PlantNode(ManagedNode):
    PARAMS = PARAMS

    def __init__(self):
        self.now_ns = 0               # the plant's current time (simulated in lock-step) [ns]
        self.run: PlantRun | None = None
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
        self.dispersion = self._dispersion(p)
        self.nominal = base
        self.spacecraft = base.perturbed() if p["inertia"] == "perturbed" and self.dispersion is None else base
        try:
            self.plant_class = plant_class(p["backend"], self.spacecraft, p["inertia"])
        except ValueError as exc:
            raise ParamError(f"parameter {exc}") from None
        self.sim_time = self.mode == "lockstep"
        # real time: sample-to-torque latency per step and the plant's own step work (docs/onboard.md)
        self.latency = None if self.sim_time else StepLatency()
        self.step_work = Durations("plant_step")
        self.sensors = self._sensors(p)
        self.state_pub = self.publisher(GyrostatState, names.STATE, STREAM)
        self.measured_pub = (None if self.dispersion is None
                             else self.publisher(GyrostatState, names.MEASURED_STATE, STREAM))
        self.feedback_pub = self.state_pub if self.measured_pub is None else self.measured_pub
        self.clock_pub = self.publisher(Clock, names.CLOCK, STREAM) if self.sim_time else None
        self.status_pub = self.publisher(PlantStatus, names.PLANT_STATUS, LATCHED)
        self.viz = AttitudeStream(self.publisher(PoseStamped, names.POSE, STREAM),
                                  self.publisher(TFMessage, names.TF, TF), self.body_frame,
                                  int(round(p["viz_period"] * 1e9)))
        self.loop_msgs = LoopMessages()            # state and clock, updated in place each step
        group = MutuallyExclusiveCallbackGroup()   # one state machine: callbacks never overlap
        self.tracker_watch = PeerWatch(self, names.TORQUE, "tracker")
        self.planner_watch = PeerWatch(self, names.REFERENCE, "planner", severity=WARN)
        self.node_watches = watch_alive(self, names.ALIVE_WATCHERS[names.PLANT_NODE])   # their ~/alive
        self.subscription(ReferenceTrajectory, names.REFERENCE, self._on_reference, WATCHED_LATCHED,
                          hold_while_inactive=True, callback_group=group,
                          event_callbacks=self.planner_watch.event_callbacks)
        self.subscription(RotorTorque, names.TORQUE, self._on_command, WATCHED_STREAM, callback_group=group,
                          event_callbacks=self.tracker_watch.event_callbacks)
        self.timer(self.dt if self.mode == "realtime" else TICK, self._on_timer, callback_group=group)
        self.sensor_topics = None if self.sensors is None else SensorTopics(
            self, self.sensors, self.body_frame, p["gyro_frame"], p["star_tracker_frame"], self.wheel_names)
        self.service(InjectWheelFault, names.INJECT_WHEEL_FAULT, self._on_inject_fault, callback_group=group)
        self.subscription(WheelStatus, names.WHEEL_STATUS, self._on_wheels, LATCHED, callback_group=group)
        self.faults_injected = 0
        self.run = None
        self.health.update(mode=self.mode, inertia=p["inertia"], dispersion_seed=p["dispersion_seed"],
                           missing_command=p["missing_command"],
                           command_timeout=p["command_timeout"], rotor_momentum_limit=self.spacecraft.r_max,
                           wheel_names=self.wheel_names)
        inertia = (p["inertia"] if self.dispersion is None else
                   f"of run {self.dispersion.seed} of {self.dispersion.dispersions.source}")
        self.get_logger().info(f"plant configured: {self.mode}, inertia {inertia}, missing command -> "
                               f"{p['missing_command']}")

    def _dispersion(self, p: dict) -> PlantDispersion | None:
        if p["dispersion_seed"] < 0:
            return None
        if p["sensors"]:
            raise ParamError("parameter dispersion_seed: a dispersed run has its own sensor (measured_state); "
                             "it excludes sensors:=true")
        if np.any(self.disturbance):
            raise ParamError("parameter disturbance_torque: a dispersed run has its own disturbances "
                             "(dispersions_file); leave it [0, 0, 0]")
        try:
            return PlantDispersion.load(p["dispersions_file"], p["dispersion_seed"])
        except ValueError as exc:
            raise ParamError(f"parameter {exc}") from None

    def _sensors(self, p: dict) -> PlantSensors | None:
        if not p["sensors"]:
            return None
        try:
            return PlantSensors.load(p["sensors_file"], p["star_tracker_outages"], p["sensor_seed"])
        except ValueError as exc:
            raise ParamError(f"parameter {exc}") from None

    def activate(self) -> None:
        if self.sensor_topics is not None:
            self.sensor_topics.publish_static(self._now_msg())

    # no /clock at activation: the first tick goes out with the first state, when every subscriber has matched
    def waiting_for(self) -> str:
        return f"a reference on {self.resolve_topic_name(names.REFERENCE)}"

    def time_base(self) -> str:
        return (f"sim (its own, published on {self.resolve_topic_name(names.CLOCK)})" if self.sim_time
                else "wall (system clock)")

    def time_now_ns(self) -> int:
        return self.now_ns if getattr(self, "sim_time", True) else self.get_clock().now().nanoseconds

    def validate_live(self, name, value) -> None:
        if name == "disturbance_torque":
            disturbance_vector(value)
            if getattr(self, "dispersion", None) is not None:
                raise ParamError("parameter disturbance_torque: a dispersed run has its own disturbances")

    def apply_live(self, name, value) -> None:
        if name == "disturbance_torque":
            self.disturbance = disturbance_vector(value)
            if self.run is not None:              # (the plant inside its FaultyPlant)
                self.run.plant.plant.disturbance = self._disturbance_fn()
        self.health.update(**{name: value})

    def _disturbance_fn(self):
        return (lambda t, x, d=self.disturbance: d) if np.any(self.disturbance) else None

    def _make_plant(self, x0, t0: float, max_duration: float):
        if self.dispersion is not None:
            return FaultyPlant(self.dispersion.make_plant(self.plant_class, self.nominal, x0, self.dt, t0,
                                                          self.momentum_limit, max_duration))
        return FaultyPlant(self.plant_class(self.spacecraft, x0, self.dt, disturbance=self._disturbance_fn(), t0=t0,
                                            momentum_limit=self.momentum_limit, max_duration=max_duration))

    # -- time --------------------------------------------------------------------------------------------------
    def _now_msg(self):
        """Now: simulated time in lock-step, the wall clock in real time."""
        if not getattr(self, "sim_time", True):
            return self.get_clock().now().to_msg()
        return time_of_ns(self.now_ns)

    # -- runs --------------------------------------------------------------------------------------------------
    def _on_reference(self, msg) -> None:
        run = self.run
        if msg.reference_id and run is not None and msg.reference_id == run.reference_id:
            return                                  # the latched reference again
        rid = msg.reference_id or msg.schedule_id
        try:
            ref = reference_from_msg(msg)
            if run is not None and self._continues(run, ref, rid, msg):
                return
            now_ns = self.now_ns if self.sim_time else self.get_clock().now().nanoseconds
            new = PlantRun.start(ref, rid, start_ns=msg.start_time.sec * 10**9 + msg.start_time.nanosec,
                                 now_ns=now_ns, first_run=run is None, make_plant=self._make_plant, dt=self.dt,
                                 wall_now=time.monotonic(), accept_unconverged=self.accept_unconverged)
        except ValueError as exc:
            self.references_refused += 1
            self.get_logger().error(f"reference {rid!r} refused: {exc}")
            self.health.set(WARN, f"reference {rid!r} refused", references_refused=self.references_refused,
                            last_refusal=str(exc)[:200])
            return
        replaced = f" (replaces run {run.run_id})" if run is not None and not run.done else ""
        self.run = new
        if self.latency is not None:
            self.latency.clear()
            self.step_work.clear()
        if self.sensors is not None:              # a fresh spacecraft: its sensors start with it
            new.tick = self.sensors.tick
            self.sensors.start(new.plant.x, new.plant.t)
        if self.sim_time:
            self.now_ns = new.start_ns
        self.get_logger().info(f"run {new.run_id} started for reference {rid!r}: {new.t_end - new.t0:.1f} s "
                               f"from t = {new.start_ns * 1e-9:.3f} s{replaced}")
        self.health.set(OK, f"running {rid!r}", run_id=new.run_id, reference_id=rid,
                        references_refused=self.references_refused)
        self._offer_state(time.monotonic())

    def _continues(self, run: PlantRun, ref, rid: str, msg) -> bool:
        """A reference continuing the run in flight (PlantRun.continuation): handed over now (the state
        goes out again naming it), or refused; False when it is a run of its own."""
        why = run.continuation(ref, msg.start_time.sec * 10**9 + msg.start_time.nanosec)
        if why is None:
            return False
        if why:
            self.references_refused += 1
            self.get_logger().error(f"reference {rid!r} refused: {why}; run {run.run_id} flies on")
            self.health.set(WARN, f"reference {rid!r} refused", references_refused=self.references_refused,
                            last_refusal=why[:200])
            return True
        old = run.reference_id
        run.hand_over(ref, rid)
        self.get_logger().info(f"run {run.run_id} continues at step {run.step} (t = {run.plant.t:g} s) with "
                               f"reference {rid!r} (was {old!r}) to t = {run.t_end:g} s")
        self.health.set(OK, f"running {rid!r}", reference_id=rid, handovers=run.handovers)
        self._publish_state()
        return True

    def _offer_state(self, wall_now: float) -> None:
        if self.run.offer_due(self.feedback_pub.get_subscription_count(), wall_now):
            if self.sensors is not None:          # tick 0's samples again with each offer of step 0
                self.sensor_topics.publish_samples(self.sensors.first, self.run)
            self._publish_state()

    def _publish_state(self) -> None:
        run = self.run
        stamp_ns = run.stamp_ns                   # = now_ns in lock-step
        stamp = time_of_ns(stamp_ns)
        if self.clock_pub is not None:            # time moves first, then the state
            self.clock_pub.publish(self.loop_msgs.clock(self.now_ns))
            self.clock_published += 1
        self.state_pub.publish(self.loop_msgs.state(run.plant.x, run.step, run.elapsed, stamp,
                                                    child_frame_id=self.body_frame,
                                                    reference_id=run.reference_id, run_id=run.run_id))
        run.counts.states_published += 1
        if self.measured_pub is not None:         # what the tracker sees of it (the run's sensor)
            self.measured_pub.publish(self.loop_msgs.state(run.plant.plant.measured(run.step), run.step,
                                                           run.elapsed, stamp, child_frame_id=self.body_frame,
                                                           reference_id=run.reference_id, run_id=run.run_id))
        if self.viz.due(run.run_id, stamp_ns):    # then what a viewer shows, if anyone listens
            self.viz.publish(run.plant.x[QUAT], stamp)

    def _advance(self, u, duration: float, wall_now: float) -> None:
        run = self.run
        done = run.advance(u, duration, wall_now, self.sensors)
        if self.sim_time:
            self.now_ns = run.stamp_ns
        else:                                     # the samples of step run.step leave now
            sent = time.monotonic()
            self.step_work.add(sent - wall_now)
            self.latency.published(run.run_id, run.step, sent)
        if self.sensors is not None:              # the samples first: the state is the step's marker
            self.sensor_topics.publish_samples(run.last_samples, run)
        self._publish_state()
        if done:
            self._report()
            c = run.counts
            self.health.set(OK, f"run {run.run_id} done: {run.step} steps", done=True)
            self.get_logger().info(f"run {run.run_id} finished: {run.step} steps, {c.missing} missing, "
                                   f"{c.rejected_step + c.rejected_nan + c.rejected_duration} rejected commands")

    def _report(self) -> None:
        run = self.run
        values = run.status(time.monotonic())
        msg = PlantStatus(mode=self.mode, missing_command_rule=self.params["missing_command"],
                          references_refused=self.references_refused,
                          rotor_momentum_limit=float(self.spacecraft.r_max), **values)
        msg.header.stamp = self._now_msg()
        self.status_pub.publish(msg)
        deadlines = {} if self.latency is None else {**self.latency.diagnostics(), **self.step_work.diagnostics()}
        self.health.update(step=run.step, sim_time=msg.sim_time, real_time_factor=msg.real_time_factor,
                           peak_rotor_momentum=run.peak_momentum, rejected=run.rejected,
                           clock_published=self.clock_published, **run.counts.as_dict(), **deadlines)
        if run.peak_momentum > self.spacecraft.r_max * (1 + 1e-9):
            self.health.set(WARN, f"rotor momentum {run.peak_momentum:.4g} above r_max {self.spacecraft.r_max:.4g}")

    def _on_inject_fault(self, request, response):
        run = self.run
        if run is None or run.done:
            response.accepted, response.message = False, "no run in flight: a fault acts on the current run"
            return response
        try:
            fault = requested_fault(request.wheel, request.kind, request.start_time, request.magnitude,
                                    request.duration, self.wheel_names, run.plant.t)
        except ValueError as exc:
            response.accepted, response.message = False, str(exc)
            return response
        run.plant.inject(fault)
        self.faults_injected += 1
        response.accepted = True
        response.message = (f"{fault.kind} on {self.wheel_names[fault.wheel]} from t = {fault.t:g} s in run "
                            f"{run.run_id}")
        self.get_logger().warning(f"wheel fault injected: {response.message}")
        self.health.update(faults_injected=self.faults_injected, last_fault=response.message)
        return response

    def _on_wheels(self, msg) -> None:
        """The fault detection's word: a wheel reported failed in this run is switched off."""
        run = self.run
        if run is None or run.done or msg.run_id != run.run_id:
            return
        off = switch_off_failed(run.plant, failed_wheels(msg))
        if off:
            self.get_logger().warning(f"wheel(s) {[self.wheel_names[i] for i in off]} switched off at t = "
                                      f"{run.plant.t:g} s (reported failed)")
            self.health.update(wheels_off=[self.wheel_names[i] for i in sorted(run.plant.off)])

    # -- commands and the clock ----------------------------------------------------------------------------------
    def _on_command(self, msg) -> None:
        run = self.run
        if not self.active or run is None:
            return
        now = time.monotonic()
        if self.latency is not None and msg.run_id == run.run_id:
            self.latency.answered(msg.run_id, msg.step, now)   # late ones too: they show in the tail
        verdict = run.check_command(msg.torque, msg.duration, msg.reference_id, msg.run_id, msg.step, now)
        if verdict.log and verdict.error:         # (rclpy: one severity per call site)
            self.get_logger().error(verdict.log)
        elif verdict.log:
            self.get_logger().warning(verdict.log)
        if not verdict.applied:
            return
        if self.mode == "lockstep":
            self._advance(verdict.u, verdict.duration, now)
        else:
            run.pending = (verdict.u, verdict.duration)

    def _on_timer(self) -> None:
        run = self.run
        if not self.active or run is None or run.done:
            return
        now = time.monotonic()
        if run.status_due(now):
            self._report()
        if not run.started:
            self._offer_state(now)
            if self.mode == "realtime":
                run.start_ns = self.get_clock().now().nanoseconds   # real time starts with the loop
            return
        rule = self.params["missing_command"]
        if self.mode == "realtime":
            self._advance(*run.take_pending(rule), now)
        elif run.overdue(now, self.params["command_timeout"]):
            u, duration = run.missing_command(rule)
            self.get_logger().warning(f"no command for step {run.step} within {self.params['command_timeout']} "
                                      f"s: {rule} ({run.counts.missing} missing)")
            self._advance(u, duration, now)


def main(args=None) -> int:
    return run_node(PlantNode, args, executor="events")   # docs/performance_ros.md


if __name__ == "__main__":
    raise SystemExit(main())
