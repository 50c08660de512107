"""plant_node: the simulated gyrostat (perturbed inertia J~ of eq. 76 by default), a thin ROS adapter.

It waits for a reference on ``/gnc/reference_trajectory`` (latched) for its initial state and end time,
then publishes ``GyrostatState`` on ``/gnc/state`` and sim time on ``/clock``, and applies the
``RotorTorque`` commands of ``/gnc/torque_command`` with :class:`adcs_tracker.plant.GyrostatPlant`.

Modes (parameter ``mode``):
* ``lockstep`` (default): deterministic and faster than real time. The plant publishes the state of step k
  and advances only when the command answering step k arrives, by the command's ``duration``.
* ``realtime``: a wall-clock timer at ``dt``; each tick applies the command answering the current step.

Missing command rule (``missing_command``: ``hold`` (default) or ``zero``): once the loop has started (the
first command arrived), a step whose command has not arrived within ``command_timeout`` seconds of wall
time (lock-step) or by the next tick (real-time) is advanced with the last applied torque (hold) or zero
torque, and counted. Before the first command the current state is re-published every 0.5 s, so a
tracker that starts late still gets it. Commands with NaN/inf torques or for a step other than the
current one are rejected (logged, counted) and never applied.

A new, different reference restarts the run from its initial state; the same reference again is ignored.
While running, the plant publishes its progress once a second on ``/gnc/plant_status`` (latched, JSON in
std_msgs/String, ``done: false``); when the run ends (time reaches the reference's last node) the final
summary (``done: true``: steps, missing and rejected commands, wall time from the first command, real-time
factor) replaces it, and the plant stays idle.
"""
from __future__ import annotations

import hashlib
import json
import math
import time

import numpy as np
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from spacecraft_gnc_msgs.msg import GyrostatState, ReferenceTrajectory, RotorTorque
from std_msgs.msg import String

from adcs_planner.spacecraft import load_spacecraft
from adcs_tracker.plant import GyrostatPlant

from ..ros import names
from ..ros.conversions import clock_msg, reference_from_msg, state_msg
from ..ros.params import ParamError, ParamSpec, declare_params
from ..ros.qos import LATCHED, STREAM
from ..ros.runtime import run_node

PARAMS = (
    ParamSpec("mode", "lockstep", "lockstep (advance when the step's command arrives) or realtime "
              "(fixed-rate timer)", choices=("lockstep", "realtime")),
    ParamSpec("dt", 0.1, "real-time step, and the step used when a command is missing [s]", low=1e-4, high=10.0),
    ParamSpec("inertia", "perturbed", "plant inertia: perturbed (J~, eq. 76) or nominal (J)",
              choices=("perturbed", "nominal")),
    ParamSpec("spacecraft_file", "", "YAML spacecraft file; empty: Table 1"),
    ParamSpec("missing_command", "hold", "rule for a missing command: hold the last applied torque, or zero",
              choices=("hold", "zero")),
    ParamSpec("command_timeout", 1.0, "lock-step: seconds to wait for a step's command before applying the "
              "missing-command rule", low=0.001, high=600.0),
    ParamSpec("disturbance_torque", [0.0, 0.0, 0.0], "constant disturbance torque in body axes [N m]"),
    ParamSpec("momentum_limit", True, "enforce |r_i| <= r_max"),
    ParamSpec("min_subscribers", 1, "start the run only when the state topic has this many matched "
              "subscribers (the tracker; 2 with a recorder)", low=0, high=100),
)


class PlantNode(Node):
    def __init__(self):
        super().__init__("plant_node")
        p = declare_params(self, PARAMS)
        self.mode, self.dt, self.missing_rule = p["mode"], p["dt"], p["missing_command"]
        self.command_timeout, self.momentum_limit = p["command_timeout"], p["momentum_limit"]
        self.min_subscribers = p["min_subscribers"]
        d = np.asarray(p["disturbance_torque"], dtype=float)
        if d.shape != (3,) or not np.all(np.isfinite(d)):
            raise ParamError(f"parameter disturbance_torque: 3 finite values, got {d.tolist()}")
        base = load_spacecraft(p["spacecraft_file"] or None)
        self.spacecraft = base.perturbed() if p["inertia"] == "perturbed" else base
        self.disturbance = d if np.any(d) else None

        self.state_pub = self.create_publisher(GyrostatState, names.STATE, STREAM)
        self.clock_pub = self.create_publisher(Clock, names.CLOCK, STREAM)
        self.status_pub = self.create_publisher(String, names.PLANT_STATUS, LATCHED)
        group = MutuallyExclusiveCallbackGroup()   # one lock-step state machine: callbacks never overlap
        self.create_subscription(ReferenceTrajectory, names.REFERENCE, self._on_reference, LATCHED,
                                 callback_group=group)
        self.create_subscription(RotorTorque, names.TORQUE, self._on_command, STREAM, callback_group=group)
        self.create_timer(self.dt if self.mode == "realtime" else 0.05, self._on_timer, callback_group=group)

        self.plant = None
        self._ref_digest = None
        self.get_logger().info(f"plant ready: {self.mode}, inertia {p['inertia']}, missing command -> "
                               f"{self.missing_rule}; waiting for a reference on {names.REFERENCE}")

    # -- run control -------------------------------------------------------------------------------------------
    def _on_reference(self, msg) -> None:
        digest = hashlib.sha1(np.asarray(msg.states).tobytes() + np.asarray(msg.node_times).tobytes()).hexdigest()
        if digest == self._ref_digest:
            return
        try:
            ref = reference_from_msg(msg)
        except ValueError as exc:
            self.get_logger().error(f"reference rejected: {exc}")
            return
        self._ref_digest = digest
        self.plant = GyrostatPlant(self.spacecraft, ref.x[0], self.dt, disturbance=self.disturbance,
                                   t0=float(ref.t[0]), momentum_limit=self.momentum_limit)
        self.t_end = float(ref.t[-1])
        self.t0 = float(ref.t[0])
        self._last_progress = time.monotonic()
        self.schedule_id = ref.schedule_id
        self.step = 0
        self.started = False
        self.done = False
        self.last_u = np.zeros(4)
        self.last_duration = self.dt
        self.counts = {"steps": 0, "commands": 0, "missing": 0, "rejected_nan": 0, "rejected_step": 0}
        self._wait_since = time.monotonic()
        self._last_publish = 0.0
        self._wall_start = time.monotonic()
        self.get_logger().info(f"run started for {ref.schedule_id!r}: {ref.t[-1] - ref.t[0]:.1f} s of sim time")
        self._publish_state()

    def _subscribers_ready(self) -> bool:
        return self.state_pub.get_subscription_count() >= self.min_subscribers

    def _publish_state(self) -> None:
        if not self.started and not self._subscribers_ready():
            return                       # before the loop starts, wait until every subscriber is matched
        t = self.plant.t
        self.state_pub.publish(state_msg(self.plant.x, self.step, t))
        self.clock_pub.publish(clock_msg(t))
        self._last_publish = time.monotonic()

    def _advance(self, u, duration: float) -> None:
        self.plant.step(u, dt=duration)
        self.last_u = np.asarray(self.plant.last_applied, dtype=float)
        self.last_duration = duration
        self.step += 1
        self.counts["steps"] += 1
        self._wait_since = time.monotonic()
        self._publish_state()
        if self.plant.t >= self.t_end - 1e-6:
            self._finish()

    def _summary(self, done: bool) -> dict:
        wall = time.monotonic() - self._wall_start
        sim = self.plant.t - self.t0
        return {"schedule_id": self.schedule_id, "done": done, "step": self.step, "sim_time": sim,
                "sim_time_end": self.t_end - self.t0, "wall_time": wall,
                "real_time_factor": sim / wall if wall > 0 else math.inf,
                "mode": self.mode, "missing_command_rule": self.missing_rule, **self.counts}

    def _finish(self) -> None:
        self.done = True
        summary = self._summary(True)
        self.status_pub.publish(String(data=json.dumps(summary)))
        self.get_logger().info(f"run finished: {summary}")

    def _fallback(self) -> tuple[np.ndarray, float]:
        u = self.last_u if self.missing_rule == "hold" else np.zeros(4)
        return u, self.last_duration

    # -- commands ----------------------------------------------------------------------------------------------
    def _on_command(self, msg) -> None:
        if self.plant is None or self.done:
            return
        u = np.asarray(msg.torque, dtype=float)
        if not np.all(np.isfinite(u)) or not (math.isfinite(msg.duration) and msg.duration >= 0.0):
            self.counts["rejected_nan"] += 1
            self.get_logger().error(f"command for step {msg.step} rejected: torque/duration not finite "
                                    f"({u.tolist()}, {msg.duration})")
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
            self._pending_u = (u, duration)

    def _on_timer(self) -> None:
        if self.plant is None or self.done:
            return
        now = time.monotonic()
        if self.started and now - self._last_progress >= 1.0:     # progress, once a second (not latched
            self._last_progress = now                             # for long: the final summary replaces it)
            self.status_pub.publish(String(data=json.dumps(self._summary(False))))
        if self.mode == "realtime":
            pending = getattr(self, "_pending_u", None)
            self._pending_u = None
            if pending is None:
                if not self.started:
                    self._publish_state()
                    return
                self.counts["missing"] += 1
                pending = self._fallback()
            self._advance(*pending)
            return
        if not self.started:
            if now - self._last_publish > 0.5:
                self._publish_state()
            return
        if now - self._wait_since > self.command_timeout:
            self.counts["missing"] += 1
            u, duration = self._fallback()
            self.get_logger().warning(f"no command for step {self.step} within {self.command_timeout} s: "
                                      f"{self.missing_rule} ({self.counts['missing']} missing so far)")
            self._advance(u, duration)


def main(args=None) -> int:
    return run_node(PlantNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
