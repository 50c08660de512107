"""estimator_node: the onboard attitude estimator (a managed node, thin over the MEKF of adcs_tracker.mekf).

Wiring only: the plant's gyro (``gyro``, sensor_msgs/Imu), star tracker (``star_tracker``,
AttitudeMeasurement, turned to the body frame by the mounting on ``/tf_static``) and tachometers
(``tachometers``) go into :class:`spacecraft_gnc.loop.estimator_feed.EstimatorFeed` in the order they come;
at each control step (the plant's ``state``, read as the step's marker only: its stamp, ids and step) the
estimate goes out on ``state_estimate`` (GyrostatState x_hat = [q_hat, w_meas - b_hat, r_meas]) with its
covariance and gyro bias on ``attitude_estimate`` (AttitudeEstimate), same stamp, ids and step: what a
tracker with ``feedback:=estimate`` answers. On ``/diagnostics``: the windowed NIS and its band, the
updates used and rejected by the innovation gate, the star-tracker outage, dropped samples. A new run's
filter starts from the reference's first node (``reference_trajectory``) turned by the seeded initial
error. Beside the filter, the wheels are watched (:class:`spacecraft_gnc.loop.wheel_monitor.WheelMonitor`:
the tachometers against the ``torque_command`` of each step): a wheel found failed is published on
``wheel_status`` (latched) and named on ``/diagnostics``. docs/onboard.md gives the filter and the topics.
"""
from __future__ import annotations

import time

from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from sensor_msgs.msg import Imu
from spacecraft_gnc_msgs.msg import (AttitudeEstimate, AttitudeMeasurement, GyrostatState, ReferenceTrajectory,
                                     RotorTachometer, RotorTorque, WheelStatus)
from tf2_msgs.msg import TFMessage

from adcs_planner.spacecraft import load_spacecraft
from adcs_planner.state import MOMENTUM, QUAT
from adcs_planner.wheels import WHEEL_NAMES
from adcs_tracker.fault_detection import SuiteTachometer

from ..loop.deadlines import StageTimes
from ..loop.estimator_feed import ATTITUDE, GYRO, TACHOMETERS, EstimatorFeed
from ..loop.plant_sensors import PlantSensors
from ..loop.wheel_monitor import WheelMonitor
from ..ros import names
from ..ros.conversions import BODY, quaternion_array, reference_from_msg, vector3_array
from ..ros.diagnostics import OK, WARN
from ..ros.managed import ManagedNode
from ..ros.params import ParamError, ParamSpec
from ..ros.qos import LATCHED, STREAM, TF_STATIC
from ..ros.runtime import run_node
from ..ros.sensor_conversions import attitude_in_body, estimate_msgs, wheel_status_msg

PARAMS = (
    ParamSpec("sensors_file", "", "the sensor models the filter assumes (YAML; gyro noise, star-tracker latency, "
              "the estimator's settings); empty: config/sensors.yaml"),
    ParamSpec("seed", 0, "seed of the initial attitude error drawn for each run (as the plant's sensor_seed: "
              "the in-process chain's numbers)", low=0, high=2**31 - 1),
    ParamSpec("initial_error", True, "start each run's estimate off the reference's first attitude by a draw of "
              "the initial sigma; false: on it"),
    ParamSpec("outage_after", 1.0, "seconds without an accepted star-tracker update reported as an outage",
              low=0.0, high=3600.0),
    ParamSpec("star_tracker_wait", 0.05, "wall seconds a step waits for a star-tracker sample due at it (lock-step: "
              "DDS orders messages within a topic only; an outage sends none); 0 with the plant in realtime "
              "mode", low=0.0, high=10.0),
    ParamSpec("spacecraft_file", "", "YAML spacecraft file of the wheel monitor's model (u_max, r_max); empty: "
              "Table 1"),
    ParamSpec("body_frame", BODY, "the body frame (GyrostatState.child_frame_id; parent of the sensor frames)"),
)
KEEP_REFERENCES = 8     # the newest references kept for their first node (a run names its reference)
RETRY_PERIOD = 0.005    # [s] a waiting step is looked at again this often
STATS_PERIOD = 1.0      # [s] wall, between updates of the step-time statistics on /diagnostics


class EstimatorNode(ManagedNode):
    PARAMS = PARAMS

    def __init__(self):
        self.stamp_ns = 0             # the last marker's time (the plant's time base)
        super().__init__(names.ESTIMATOR_NODE, health_stamp=self._stamp_msg)

    def configure(self, p: dict) -> None:
        try:
            suite = PlantSensors.load(p["sensors_file"]).suite
        except ValueError as exc:
            raise ParamError(f"parameter {exc}") from None
        self.feed = EstimatorFeed(suite, p["seed"], p["initial_error"], p["outage_after"], p["star_tracker_wait"])
        self.body_frame = p["body_frame"]
        self.mounting: dict = {}      # sensor frame -> q_bs (its orientation in the body frame)
        self.references: dict = {}    # reference_id -> the first node's attitude
        self.pending = None           # a marker whose samples have not all come
        self.answered = None          # (run_id, step) of the last estimate published
        self.wheel_names = list(WHEEL_NAMES)
        self.monitor = WheelMonitor(load_spacecraft(p["spacecraft_file"] or None),
                                    SuiteTachometer(suite.tachometers).measurement_sigma)
        self.wheel_pub = self.publisher(WheelStatus, names.WHEEL_STATUS, LATCHED)
        self.state_pub = self.publisher(GyrostatState, names.STATE_ESTIMATE, STREAM)
        self.estimate_pub = self.publisher(AttitudeEstimate, names.ATTITUDE_ESTIMATE, STREAM)
        group = MutuallyExclusiveCallbackGroup()   # one feed: callbacks never overlap
        self.subscription(TFMessage, names.TF_STATIC, self._on_static, TF_STATIC, callback_group=group)
        self.subscription(ReferenceTrajectory, names.REFERENCE, self._on_reference, LATCHED, callback_group=group)
        self.subscription(Imu, names.GYRO, self._on_gyro, STREAM, callback_group=group)
        self.subscription(RotorTachometer, names.TACHOMETERS, self._on_tachometers, STREAM, callback_group=group)
        self.subscription(AttitudeMeasurement, names.STAR_TRACKER, self._on_star_tracker, STREAM,
                          callback_group=group)
        self.subscription(RotorTorque, names.TORQUE, self._on_torque, STREAM, callback_group=group)
        self.subscription(GyrostatState, names.STATE, self._on_marker, STREAM, callback_group=group)
        self.timer(RETRY_PERIOD, self._retry, callback_group=group)
        self.timer(STATS_PERIOD, self._report_times, callback_group=group)
        self.pending_since = 0.0
        self.published = 0
        # per step: the marker's arrival to the estimate out (wall), the filter's share of it (wall and CPU)
        self.times = StageTimes("estimator_step", "estimator_filter", "estimator_filter_cpu")
        self.health.update(sensors_file=suite.source, seed=p["seed"], gate_probability=suite.estimator.gate_probability)

    def _stamp_msg(self):
        from builtin_interfaces.msg import Time
        return Time(sec=self.stamp_ns // 10**9, nanosec=self.stamp_ns % 10**9)

    # -- inputs ------------------------------------------------------------------------------------------------
    def _on_static(self, msg) -> None:
        for tf in msg.transforms:
            if tf.header.frame_id == self.body_frame:
                self.mounting[tf.child_frame_id] = quaternion_array(tf.transform.rotation)
        self._retry()

    def _on_reference(self, msg) -> None:
        try:
            ref = reference_from_msg(msg)
        except ValueError as exc:
            self.get_logger().warning(f"reference {msg.reference_id!r} not usable as a prior: {exc}")
            return
        self.references[msg.reference_id or msg.schedule_id] = ref.x[0][QUAT]
        while len(self.references) > KEEP_REFERENCES:
            self.references.pop(next(iter(self.references)))
        self._retry()

    def _on_gyro(self, msg) -> None:
        self.feed.add(GYRO, _ns(msg.header.stamp), vector3_array(msg.angular_velocity))
        self._retry()

    def _on_torque(self, msg) -> None:   # (it may complete a step measured before it came)
        self._wheel_found(self.monitor.command(msg.run_id, msg.step, msg.torque, msg.duration), self._stamp_msg())

    def _on_tachometers(self, msg) -> None:
        if len(msg.names) == 4:
            self.wheel_names = list(msg.names)
        self.feed.add(TACHOMETERS, _ns(msg.header.stamp), list(msg.momentum))
        self._retry()                             # the step's marker may be waiting for this sample

    def _on_star_tracker(self, msg) -> None:
        q_bs = self.mounting.get(msg.child_frame_id)
        if q_bs is None:
            self.feed.counts["attitude_dropped"] += 1
            self.get_logger().warning(f"star tracker frame {msg.child_frame_id!r} not on /tf_static: sample "
                                      f"{msg.sample} dropped", throttle_duration_sec=5.0)
            return
        self.feed.add(ATTITUDE, _ns(msg.header.stamp), attitude_in_body(msg, q_bs), key=(msg.run_id, msg.sample))

    def _on_marker(self, msg) -> None:
        if self.active:
            self.pending, self.pending_since = msg, time.monotonic()
            self._retry()

    # -- the estimate -------------------------------------------------------------------------------------------
    def _retry(self) -> None:
        msg = self.pending
        if msg is None or not self.active:
            return
        stamp_ns = _ns(msg.header.stamp)
        began, began_cpu = time.monotonic(), time.thread_time()
        est = self.feed.marker(msg.run_id, msg.reference_id, msg.step, stamp_ns, msg.time_from_start,
                               prior=self.references.get(msg.reference_id), waited=began - self.pending_since)
        if est is None:
            return
        self.times.add(est.run_id, estimator_filter=time.monotonic() - began,
                       estimator_filter_cpu=time.thread_time() - began_cpu)
        self.pending, self.stamp_ns = None, stamp_ns
        f = self.feed
        state, estimate = estimate_msgs(est.x_hat, est.P, est.bias, msg.header.stamp, self.body_frame,
                                        est.reference_id, est.run_id, est.step, est.time_from_start,
                                        int(f.filter.used[0]), int(f.filter.rejected[0]), f.outage(stamp_ns))
        self.state_pub.publish(state)
        self.times.add(est.run_id, estimator_step=time.monotonic() - self.pending_since)
        self.estimate_pub.publish(estimate)
        self.published += 1
        if (est.run_id, est.step) != self.answered:
            self.answered = (est.run_id, est.step)
            self._watch_wheels(est, msg.header.stamp)
        self._report(stamp_ns)

    def _watch_wheels(self, est, stamp) -> None:
        r = est.x_hat[MOMENTUM]
        if est.step == 0:
            self.monitor.start(est.run_id, est.time_from_start, r)
            self.wheel_pub.publish(wheel_status_msg(self.wheel_names, self.monitor.failed, stamp, est.run_id))
        else:
            self._wheel_found(self.monitor.measured(est.run_id, est.step, est.time_from_start, r), stamp)

    def _wheel_found(self, det, stamp) -> None:
        if det is not None:
            self.wheel_pub.publish(wheel_status_msg(self.wheel_names, self.monitor.failed, stamp,
                                                    self.monitor.run_id))
            self.get_logger().error(f"wheel {self.wheel_names[det.wheel]} failed at t = {det.t:.2f} s: residual "
                                    f"{det.residual:.3g} N m s above {det.threshold:.3g}")

    def _report_times(self) -> None:
        self.health.update(**self.times.diagnostics())

    def _report(self, stamp_ns: int) -> None:
        values = {**self.feed.diagnostics(stamp_ns), **self.monitor.diagnostics()}
        failed = [self.wheel_names[i] for i in values.pop("wheels_failed")]
        if failed:
            self.health.set(WARN, f"wheel failed: {', '.join(failed)}", estimates=self.published,
                            wheels_failed=failed, **values)
            return
        lo, hi, nis = values["nis_band_low"], values["nis_band_high"], values["nis_window"]
        if values["star_tracker_outage"]:
            self.health.set(WARN, "star tracker outage: propagating on the gyro", estimates=self.published,
                            **values)
        elif values["updates_used"] >= self.feed.suite.estimator.nis_window and not lo <= nis <= hi:
            self.health.set(WARN, "windowed NIS outside its 95% band", estimates=self.published, **values)
        else:
            self.health.set(OK, f"estimating run {values['run_id']}", estimates=self.published, **values)


def _ns(stamp) -> int:
    return stamp.sec * 10**9 + stamp.nanosec


def main(args=None) -> int:
    return run_node(EstimatorNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
