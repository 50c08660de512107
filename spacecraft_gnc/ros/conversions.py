"""Conversions between the cores' types and spacecraft_gnc_msgs (no rclpy import: messages only).

Quaternions are scalar-last on both sides (geometry_msgs/Quaternion x, y, z, w = the paper's q1..q4).
Flattened arrays in ReferenceTrajectory are row-major (K x 11 states, K x 4 inputs).
Frames: a state's header names the inertial frame (:data:`ECI`), its ``child_frame_id`` the body frame;
torques and errors name the body frame. A torque or error answering a state carries the state's stamp,
reference id, run id and step (:class:`LoopMessages`); so does a reference sample (frame eci).
"""
from __future__ import annotations

import math

import numpy as np

from adcs_planner.reference import ReferenceTrajectory, SolverReport
from adcs_planner.pointing_schedule import AttitudeTarget, PointingSchedule
from adcs_planner.state import MOMENTUM, QUAT, RATE, make_state

N_X, N_U = 11, 4
ECI = "eci"        # the inertial frame the attitude is expressed in (header.frame_id)
BODY = "body"      # the default body frame (child_frame_id; the plant's body_frame parameter)


# -- time ------------------------------------------------------------------------------------------------
def stamp(seconds: float):
    from builtin_interfaces.msg import Time
    seconds = max(0.0, float(seconds))
    sec = int(math.floor(seconds))
    nanosec = int(round((seconds - sec) * 1e9))
    if nanosec >= 1_000_000_000:
        sec, nanosec = sec + 1, nanosec - 1_000_000_000
    return Time(sec=sec, nanosec=nanosec)


def time_msg(t):
    """A builtin_interfaces/Time from seconds, a Time message or an rclpy Time."""
    if hasattr(t, "sec") and hasattr(t, "nanosec"):
        return t
    if hasattr(t, "to_msg"):
        return t.to_msg()
    return stamp(t)


# -- small pieces -------------------------------------------------------------------------------------------
def quaternion_msg(q):
    from geometry_msgs.msg import Quaternion
    q = [float(v) for v in q]
    return Quaternion(x=q[0], y=q[1], z=q[2], w=q[3])


def quaternion_array(msg) -> np.ndarray:
    return np.array([msg.x, msg.y, msg.z, msg.w], dtype=float)


def vector3_msg(v):
    from geometry_msgs.msg import Vector3
    v = [float(c) for c in v]
    return Vector3(x=v[0], y=v[1], z=v[2])


def vector3_array(msg) -> np.ndarray:
    return np.array([msg.x, msg.y, msg.z], dtype=float)


# -- gyrostat state -------------------------------------------------------------------------------------------
def state_msg(x, step: int = 0, time_from_start: float = 0.0, *, stamp_time=None, child_frame_id: str = BODY,
              reference_id: str = "", run_id: str = ""):
    """A new GyrostatState of ``x`` (the fields as :meth:`LoopMessages.state`); stamped ``stamp_time``
    (seconds or a Time; default: ``time_from_start``)."""
    from spacecraft_gnc_msgs.msg import GyrostatState
    msg = GyrostatState()
    msg.header.frame_id = ECI
    stamp_time = time_msg(time_from_start if stamp_time is None else stamp_time)
    return _fill_state(msg, x, step, time_from_start, stamp_time, child_frame_id, reference_id, run_id)


def state_array(msg) -> np.ndarray:
    return make_state(quaternion_array(msg.orientation), vector3_array(msg.angular_velocity),
                      np.asarray(msg.rotor_momentum, dtype=float))


# -- schedule -----------------------------------------------------------------------------------------------
def schedule_msg(schedule: PointingSchedule, stamp_s=0.0, start_time=None):
    """PointingSchedule message stamped ``stamp_s``, starting at ``start_time`` (default: the stamp);
    seconds, Time messages or rclpy Times."""
    from spacecraft_gnc_msgs.msg import AttitudeTarget as TargetMsg, PointingSchedule as ScheduleMsg
    msg = ScheduleMsg()
    msg.header.stamp = time_msg(stamp_s)
    msg.header.frame_id = ECI
    msg.start_time = time_msg(stamp_s if start_time is None else start_time)
    msg.schedule_id = schedule.schedule_id
    msg.horizon = float(schedule.horizon)
    msg.node_count = int(schedule.K)
    msg.initial_state = state_msg(make_state(schedule.q0, schedule.w0, schedule.r0), 0, 0.0)
    targets = []
    for tg in schedule.targets:
        m = TargetMsg()
        m.time_from_start = float(tg.t)
        m.orientation = quaternion_msg(tg.q)
        m.angular_velocity = vector3_msg(tg.w)
        m.rate_constrained = bool(tg.rate_constrained)
        m.observation = bool(tg.observation)
        m.label = str(tg.label)
        targets.append(m)
    msg.targets = targets
    msg.gamma = float(schedule.gamma)
    msg.rho = float(schedule.rho)
    msg.form = ScheduleMsg.FORM_CONSTRAINT if schedule.form == "constraint" else ScheduleMsg.FORM_PENALTY
    msg.eps_q = float(schedule.eps_q)
    msg.eps_w = float(schedule.eps_w)
    msg.has_final_orientation = schedule.q_final is not None
    if schedule.q_final is not None:
        msg.final_orientation = quaternion_msg(schedule.q_final)
    msg.final_rate_zero = bool(schedule.w_final_zero)
    msg.max_power = float(schedule.p_max or 0.0)
    msg.max_energy = float(schedule.e_max or 0.0)
    return msg


def schedule_from_msg(msg) -> PointingSchedule:
    """The core schedule of a message (no validation here: see adcs_planner.pointing_schedule.validation)."""
    from spacecraft_gnc_msgs.msg import PointingSchedule as ScheduleMsg
    from adcs_planner.pointing_schedule.validation import check_schedule_size
    check_schedule_size(len(msg.targets), msg.horizon, int(msg.node_count))   # before any target is built
    if msg.form not in (ScheduleMsg.FORM_PENALTY, ScheduleMsg.FORM_CONSTRAINT):
        raise ValueError(f"form: must be {ScheduleMsg.FORM_PENALTY} (penalty) or "
                         f"{ScheduleMsg.FORM_CONSTRAINT} (constraint), got {msg.form}")
    x0 = state_array(msg.initial_state)
    targets = [AttitudeTarget(t=float(m.time_from_start), q=tuple(quaternion_array(m.orientation)),
                              w=tuple(vector3_array(m.angular_velocity)),
                              rate_constrained=bool(m.rate_constrained), observation=bool(m.observation),
                              label=m.label)
               for m in msg.targets]
    return PointingSchedule(
        schedule_id=msg.schedule_id, horizon=float(msg.horizon), K=int(msg.node_count),
        q0=tuple(x0[QUAT]), w0=tuple(x0[RATE]), r0=tuple(x0[MOMENTUM]), targets=targets,
        gamma=float(msg.gamma), rho=float(msg.rho),
        form="constraint" if msg.form == ScheduleMsg.FORM_CONSTRAINT else "penalty",
        eps_q=float(msg.eps_q), eps_w=float(msg.eps_w),
        q_final=tuple(quaternion_array(msg.final_orientation)) if msg.has_final_orientation else None,
        w_final_zero=bool(msg.final_rate_zero),
        p_max=float(msg.max_power) if msg.max_power > 0 else None,
        e_max=float(msg.max_energy) if msg.max_energy > 0 else None)


# -- reference trajectory -----------------------------------------------------------------------------------
def reference_msg(ref: ReferenceTrajectory, stamp_s=0.0, reference_id: str = "", start_time=None):
    """ReferenceTrajectory message stamped ``stamp_s``, ``start_time`` default the stamp; the reference id
    defaults to the schedule id."""
    from spacecraft_gnc_msgs.msg import ReferenceTrajectory as ReferenceMsg
    msg = ReferenceMsg()
    msg.header.stamp = time_msg(stamp_s)
    msg.header.frame_id = ECI
    msg.start_time = time_msg(stamp_s if start_time is None else start_time)
    msg.reference_id = reference_id or ref.schedule_id
    msg.schedule_id = ref.schedule_id
    msg.node_times = ref.t.tolist()
    msg.states = ref.x.reshape(-1).tolist()
    msg.inputs = ref.u.reshape(-1).tolist()
    msg.observation = [bool(b) for b in ref.observe]
    rep = ref.report
    msg.converged = bool(rep.converged)
    msg.iterations = int(rep.iterations)
    msg.solve_time = float(rep.solve_time_s)
    msg.j_vc = float(rep.J_vc)
    msg.j_tr = float(rep.J_tr)
    msg.cost = float(rep.cost)
    msg.status = str(rep.status)
    return msg


def reference_from_msg(msg) -> ReferenceTrajectory:
    """The core reference of a message; ValueError naming the field for sizes beyond the caps (checked
    before any array is built), ids too long, node times not finite and increasing, or wrong lengths."""
    from adcs_planner.pointing_schedule.validation import K_MAX, MAX_SCHEDULE_ID_LENGTH
    K = len(msg.node_times)
    if K < 2 or K > K_MAX:
        raise ValueError(f"node_times: a reference has 2 to {K_MAX} nodes, got {K}")
    for name in ("reference_id", "schedule_id"):
        if len(getattr(msg, name)) > MAX_SCHEDULE_ID_LENGTH:
            raise ValueError(f"{name}: at most {MAX_SCHEDULE_ID_LENGTH} characters, got {len(getattr(msg, name))}")
    t = np.asarray(msg.node_times, dtype=float)
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0.0):
        raise ValueError("node_times: must be finite and strictly increasing")
    states = np.asarray(msg.states, dtype=float)
    inputs = np.asarray(msg.inputs, dtype=float)
    if states.size != K * N_X:
        raise ValueError(f"states: expected K x {N_X} = {K * N_X} values, got {states.size}")
    if inputs.size != K * N_U:
        raise ValueError(f"inputs: expected K x {N_U} = {K * N_U} values, got {inputs.size}")
    observe = np.asarray(msg.observation, dtype=bool) if len(msg.observation) == K else None
    report = SolverReport(converged=bool(msg.converged), iterations=int(msg.iterations),
                          solve_time_s=float(msg.solve_time), J_vc=float(msg.j_vc), J_tr=float(msg.j_tr),
                          cost=float(msg.cost), status=msg.status)
    return ReferenceTrajectory(t=t, x=states.reshape(K, N_X),
                               u=inputs.reshape(K, N_U), observe=observe, schedule_id=msg.schedule_id,
                               report=report)


# -- the lock-step loop's messages, built once and updated in place ------------------------------------------
def _set_quaternion(m, q) -> None:
    m.x, m.y, m.z, m.w = q


def _set_vector3(m, v) -> None:
    m.x, m.y, m.z = v


def _set_stamp(dst, src) -> None:
    dst.sec, dst.nanosec = src.sec, src.nanosec


def _fill_state(msg, x, step: int, time_from_start: float, stamp_time, child_frame_id: str, reference_id: str,
                run_id: str):
    """Set a GyrostatState (header.frame_id already eci) to ``x`` at ``step``; ``stamp_time`` a Time."""
    v = np.asarray(x, dtype=float).reshape(N_X).tolist()
    _set_stamp(msg.header.stamp, stamp_time)
    msg.child_frame_id, msg.reference_id, msg.run_id = child_frame_id, reference_id, run_id
    _set_quaternion(msg.orientation, v[QUAT])
    _set_vector3(msg.angular_velocity, v[RATE])
    msg.rotor_momentum = v[MOMENTUM]
    msg.step, msg.time_from_start = int(step), float(time_from_start)
    return msg


class LoopMessages:
    """The messages the plant and the tracker publish at every step (GyrostatState, RotorTorque,
    TrackingError, ReferenceSample, rosgraph_msgs/Clock), each built once and updated in place, for a
    fraction of the cost of new messages (no constructors, no sub-message objects; floats set from one
    ``tolist()``). A publish serializes the message at once, so one instance per publishing thread (or
    under one lock) is safe; the returned message is only valid until the next call (a new instance gives
    messages of their own).

    An answer (torque, error) carries the answered state's stamp, reference and run ids, and its body frame
    as ``header.frame_id`` (without a state: the default body frame); a reference sample the state's stamp
    and ids, frame eci."""

    def __init__(self):
        from rosgraph_msgs.msg import Clock
        from spacecraft_gnc_msgs.msg import GyrostatState, ReferenceSample, RotorTorque, TrackingError
        self._state, self._torque, self._error = GyrostatState(), RotorTorque(), TrackingError()
        self._sample, self._clock = ReferenceSample(), Clock()
        self._state.header.frame_id = self._sample.header.frame_id = ECI

    def clock(self, ns: int):
        """Clock at ``ns`` of simulated time [ns]."""
        c = self._clock.clock
        c.sec, c.nanosec = ns // 1_000_000_000, ns % 1_000_000_000
        return self._clock

    def state(self, x, step: int, time_from_start: float, stamp_time, child_frame_id: str = BODY,
              reference_id: str = "", run_id: str = ""):
        """GyrostatState of ``x`` (11,) at ``step``, ``stamp_time`` a builtin_interfaces/Time."""
        return _fill_state(self._state, x, step, time_from_start, stamp_time, child_frame_id, reference_id,
                           run_id)

    @staticmethod
    def _answer(msg, state) -> None:
        msg.header.frame_id = state.child_frame_id if state is not None and state.child_frame_id else BODY
        if state is not None:
            _set_stamp(msg.header.stamp, state.header.stamp)
            msg.reference_id, msg.run_id = state.reference_id, state.run_id

    def torque(self, info: dict, step: int, duration: float, state=None):
        """RotorTorque for ``step`` from ``TrackerGains.command_info`` (torque, feedforward, saturated),
        answering the GyrostatState ``state``."""
        msg = self._torque
        self._answer(msg, state)
        msg.torque = np.asarray(info["torque"], dtype=float).tolist()
        msg.feedforward = np.asarray(info["feedforward"], dtype=float).tolist()
        msg.step, msg.duration, msg.saturated = int(step), float(duration), bool(info["saturated"])
        return msg

    def error(self, info: dict, step: int, state=None):
        """TrackingError for ``step`` from ``TrackerGains.command_info`` (phi, rate error,
        ||q_bar^+ q - q_I||), answering ``state``."""
        msg = self._error
        self._answer(msg, state)
        msg.step = int(step)
        _set_vector3(msg.attitude_error, np.asarray(info["attitude_error"], dtype=float).tolist())
        _set_vector3(msg.rate_error, np.asarray(info["rate_error"], dtype=float).tolist())
        msg.quaternion_error = float(info["quaternion_error"])
        return msg

    def sample(self, x_ref, feedforward, step: int, time_from_start: float, state=None):
        """ReferenceSample of the reference state ``x_ref`` (11,) and feed-forward torque (4,) of ``step``
        (the tracker's step grid: ``TrackerGains.x_ref[k]``, ``feedforward(k)``), answering ``state``."""
        v = np.asarray(x_ref, dtype=float).reshape(N_X).tolist()
        msg = self._sample
        if state is not None:
            _set_stamp(msg.header.stamp, state.header.stamp)
            msg.reference_id, msg.run_id = state.reference_id, state.run_id
        msg.step, msg.time_from_start = int(step), float(time_from_start)
        _set_quaternion(msg.orientation, v[QUAT])
        _set_vector3(msg.angular_velocity, v[RATE])
        msg.rotor_momentum = v[MOMENTUM]
        msg.feedforward = np.asarray(feedforward, dtype=float).reshape(N_U).tolist()
        return msg


# -- gain designs --------------------------------------------------------------------------------------------
def design_msg(reference_id: str, design: int, reason: str, options: dict, design_time: float, stamp_time):
    """TrackerDesign of one design a tracker flies: ``options`` as
    :func:`adcs_tracker.controllers.design_controller` takes them (``controller``, ``dt``: None for the
    reference's node spacing, ``alpha``, ``Q``/``R``: None for the default weights), stamped
    ``stamp_time`` (a builtin_interfaces/Time: the stamp of the first state it answered)."""
    from spacecraft_gnc_msgs.msg import TrackerDesign
    msg = TrackerDesign()
    _set_stamp(msg.header.stamp, stamp_time)
    msg.reference_id, msg.design, msg.reason = reference_id, int(design), reason
    msg.controller = options["controller"]
    msg.dt, msg.alpha = float(options["dt"] or 0.0), float(options["alpha"])
    msg.q_weights = [] if options["Q"] is None else np.asarray(options["Q"], dtype=float).tolist()
    msg.r_weights = [] if options["R"] is None else np.asarray(options["R"], dtype=float).tolist()
    msg.design_time = float(design_time)
    return msg


def design_options(msg) -> dict:
    """The ``design_controller`` options a TrackerDesign (rclpy or rosbags) records: the inverse of
    :func:`design_msg`. ValueError for a design this cannot redo (failed wheels, given by name only)."""
    if len(msg.failed_wheels):
        raise ValueError(f"design {msg.design} of {msg.reference_id!r} leaves out wheels "
                         f"{list(msg.failed_wheels)}: not redone from the recording")

    def weights(values):
        return None if len(values) == 0 else np.asarray(values, dtype=float)

    return {"controller": str(msg.controller), "dt": float(msg.dt) or None, "alpha": float(msg.alpha),
            "Q": weights(msg.q_weights), "R": weights(msg.r_weights)}
