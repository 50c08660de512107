"""tracker_node: time-varying finite-horizon LQR against the plant (thin ROS adapter).

On each reference (``/gnc/reference_trajectory``, latched) it designs the gains for the whole horizon
(:func:`adcs_tracker.lqr.design_tracker`, on a worker thread so states keep being received), then answers
each ``GyrostatState`` of step k on ``/gnc/state`` with a ``RotorTorque`` for step k on
``/gnc/torque_command`` (feed-forward + feedback, saturated at u_max; ``duration`` = the step's length) and
publishes the ``TrackingError`` on ``/gnc/tracking_error``.

A reference whose solve did not converge is refused (logged) unless ``accept_unconverged`` is true.
A state with NaN/inf values is rejected (logged, counted), never answered. A state that arrives before
the gains are ready is kept (the newest) and answered as soon as they are.
"""
from __future__ import annotations

import threading
import time

import numpy as np
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.node import Node
from spacecraft_gnc_msgs.msg import GyrostatState, ReferenceTrajectory, RotorTorque, TrackingError

from adcs_planner.spacecraft import load_spacecraft
from adcs_tracker.lqr import ALPHA_DEFAULT, design_tracker

from ..ros import names
from ..ros.conversions import reference_from_msg, state_array, torque_msg, tracking_error_msg
from ..ros.params import ParamSpec, declare_params
from ..ros.qos import LATCHED, STREAM
from ..ros.runtime import run_node

PARAMS = (
    ParamSpec("dt", 0.1, "control step [s] (snapped so reference nodes are steps); 0: the reference's node "
              "spacing", low=0.0, high=100.0),
    ParamSpec("alpha", ALPHA_DEFAULT, "weight scale at observation nodes (eq. 82)", low=1.0, high=1e6),
    ParamSpec("spacecraft_file", "", "YAML spacecraft file of the design model; empty: Table 1"),
    ParamSpec("accept_unconverged", False, "track references whose solve did not converge"),
    ParamSpec("min_subscribers", 1, "answer the first state only when the torque topic has this many "
              "matched subscribers (the plant; 2 with a recorder)", low=0, high=100),
)


class TrackerNode(Node):
    def __init__(self):
        super().__init__("tracker_node")
        p = declare_params(self, PARAMS)
        self.dt, self.alpha = p["dt"], p["alpha"]
        self.accept_unconverged, self.min_subscribers = p["accept_unconverged"], p["min_subscribers"]
        self.spacecraft = load_spacecraft(p["spacecraft_file"] or None)   # design model: nominal J

        self.torque_pub = self.create_publisher(RotorTorque, names.TORQUE, STREAM)
        self.error_pub = self.create_publisher(TrackingError, names.TRACKING_ERROR, STREAM)
        self.create_subscription(ReferenceTrajectory, names.REFERENCE, self._on_reference, LATCHED,
                                 callback_group=MutuallyExclusiveCallbackGroup())
        self.create_subscription(GyrostatState, names.STATE, self._on_state, STREAM,
                                 callback_group=MutuallyExclusiveCallbackGroup())
        self._lock = threading.Lock()
        self.gains = None
        self._waiting_state = None
        self._answered_any = False
        self.counts = {"answered": 0, "rejected_nan": 0, "past_horizon": 0}
        self.get_logger().info(f"tracker ready: dt = {self.dt} s, alpha = {self.alpha}; waiting for a reference")

    def _on_reference(self, msg) -> None:
        try:
            ref = reference_from_msg(msg)
        except ValueError as exc:
            self.get_logger().error(f"reference rejected: {exc}")
            return
        if not ref.report.converged and not self.accept_unconverged:
            self.get_logger().error(f"reference {ref.schedule_id!r} refused: its solve did not converge "
                                    f"({ref.report.status!r}); set accept_unconverged to track it anyway")
            return
        threading.Thread(target=self._design, args=(ref,), name="lqr-design", daemon=True).start()

    def _design(self, ref) -> None:
        t0 = time.perf_counter()
        try:
            gains = design_tracker(ref, self.spacecraft, dt=self.dt or None, alpha=self.alpha)
        except Exception as exc:
            self.get_logger().error(f"gain design for {ref.schedule_id!r} failed: {exc}")
            return
        with self._lock:
            self.gains = gains
            waiting, self._waiting_state = self._waiting_state, None
        self.get_logger().info(f"gains for {ref.schedule_id!r} ready: {gains.N} steps of {gains.dt:.3g} s "
                               f"in {time.perf_counter() - t0:.2f} s")
        if waiting is not None:
            self._answer(gains, *waiting)

    def _on_state(self, msg) -> None:
        x = state_array(msg)
        if not np.all(np.isfinite(x)):
            self.counts["rejected_nan"] += 1
            self.get_logger().error(f"state of step {msg.step} rejected: non-finite values")
            return
        with self._lock:
            gains = self.gains
            if gains is None:
                self._waiting_state = (int(msg.step), x)
                return
        self._answer(gains, int(msg.step), x)

    def _answer(self, gains, step: int, x) -> None:
        if not self._answered_any and self.torque_pub.get_subscription_count() < self.min_subscribers:
            return          # not everyone is listening yet; the plant re-publishes its first state
        self._answered_any = True
        if step >= gains.N:
            self.counts["past_horizon"] += 1
            return          # the final state: nothing to command
        info = gains.command_info(step, x)
        cmd = torque_msg(info, step, gains.dt_steps[step])
        cmd.header.stamp = self.get_clock().now().to_msg()
        self.torque_pub.publish(cmd)               # first: the plant waits for it
        self.counts["answered"] += 1
        err = tracking_error_msg(info, step)
        err.header.stamp = cmd.header.stamp
        self.error_pub.publish(err)


def main(args=None) -> int:
    return run_node(TrackerNode, args)   # gains are designed on their own thread


if __name__ == "__main__":
    raise SystemExit(main())
