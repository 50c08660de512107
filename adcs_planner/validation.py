"""Validation of pointing schedules before the planner spends a solve on them (ROS-free).

Every failure raises :class:`ScheduleError` whose message starts with the offending field, e.g.
``targets[3].q: not a unit quaternion (norm 0.5)``. Reachability uses bounds that never reject a
feasible schedule: with zero total angular momentum (eq. 11: J w + A_r r = 0, the usual start), the body
rate is limited by the rotors' momentum capacity, ||w|| <= w_max, and the gyroscopic term vanishes so
||dw/dt|| = ||J^-1 A_r u|| <= a_max. Between two samples that both ask for rest (w_bar = 0, rate
constrained) an attitude change theta then needs at least the rest-to-rest bang-coast-bang time with
those limits; otherwise at least theta / w_max.
"""
from __future__ import annotations

import math

import numpy as np

from .quaternion import error_quaternion
from .slew_time import rest_to_rest_time
from .schedule import FORMS, PointingSchedule

K_MIN, K_MAX = 2, 5001
UNIT_TOL = 1e-6


class ScheduleError(ValueError):
    def __init__(self, field: str, message: str):
        super().__init__(f"{field}: {message}")
        self.field = field


def max_body_rate(spacecraft) -> float:
    """Upper bound on ||w|| [rad/s] with zero total angular momentum and |r_i| <= r_max."""
    M = spacecraft.J_inv @ spacecraft.A_r
    return float(np.linalg.norm(M, 2) * math.sqrt(M.shape[1]) * spacecraft.r_max)


def max_body_acceleration(spacecraft) -> float:
    """Upper bound on ||dw/dt|| [rad/s^2] with zero total momentum and |u_i| <= u_max."""
    M = spacecraft.J_inv @ spacecraft.A_r
    return float(np.linalg.norm(M, 2) * math.sqrt(M.shape[1]) * spacecraft.u_max)


def _finite(field: str, value) -> np.ndarray:
    a = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(a)):
        raise ScheduleError(field, f"must be finite, got {a.tolist() if a.ndim else float(a)}")
    return a


def unit_quaternion(field: str, q) -> np.ndarray:
    """``q`` as a finite unit quaternion (4,) (norm within UNIT_TOL of 1), or ScheduleError naming ``field``."""
    q = _finite(field, q)
    if q.shape != (4,):
        raise ScheduleError(field, f"a quaternion has 4 components, got {q.size}")
    n = float(np.linalg.norm(q))
    if n == 0.0:
        raise ScheduleError(field, "zero quaternion")
    if abs(n - 1.0) > UNIT_TOL:
        raise ScheduleError(field, f"not a unit quaternion (norm {n:.6g})")
    return q


def validate_schedule(schedule: PointingSchedule, spacecraft=None, check_reachability: bool = True) -> None:
    """Raise ScheduleError naming the first bad field; return None for a schedule the planner can take."""
    if not schedule.schedule_id:
        pass  # an empty id is allowed; the planner names it by its stamp
    horizon = float(_finite("horizon", schedule.horizon))
    if horizon <= 0.0:
        raise ScheduleError("horizon", f"must be > 0 s, got {horizon}")
    if not isinstance(schedule.K, (int, np.integer)) or not K_MIN <= schedule.K <= K_MAX:
        raise ScheduleError("K", f"node count must be an integer in [{K_MIN}, {K_MAX}], got {schedule.K}")
    for name in ("gamma", "rho"):
        v = float(_finite(name, getattr(schedule, name)))
        if v < 0.0:
            raise ScheduleError(name, f"weight must be >= 0, got {v}")
    if schedule.form not in FORMS:
        raise ScheduleError("form", f"must be one of {FORMS}, got {schedule.form!r}")
    if schedule.form == "constraint":
        for name in ("eps_q", "eps_w"):
            v = float(_finite(name, getattr(schedule, name)))
            if v < 0.0:
                raise ScheduleError(name, f"tolerance must be >= 0, got {v}")
    q0 = unit_quaternion("q0", schedule.q0)
    w_max = max_body_rate(spacecraft) if spacecraft is not None else math.inf
    w0 = _finite("w0", schedule.w0)
    r0 = _finite("r0", schedule.r0)
    if spacecraft is not None:
        if np.any(np.abs(r0) > spacecraft.r_max * (1 + 1e-9)):
            raise ScheduleError("r0", f"rotor momentum beyond r_max = {spacecraft.r_max} N m s")
        if np.linalg.norm(w0) > w_max:
            raise ScheduleError("w0", f"rate {np.linalg.norm(w0):.4g} rad/s beyond what the rotors allow "
                                      f"({w_max:.4g} rad/s)")
    if schedule.q_final is not None:
        unit_quaternion("q_final", schedule.q_final)
    targets = schedule.targets
    if not targets:
        raise ScheduleError("targets", "empty: a schedule needs at least one target")
    times = np.array([_finite(f"targets[{i}].t", tg.t) for i, tg in enumerate(targets)], dtype=float)
    for i, tg in enumerate(targets):
        if not 0.0 <= times[i] <= horizon:
            raise ScheduleError(f"targets[{i}].t", f"{times[i]} s is outside [0, horizon = {horizon}] s")
        unit_quaternion(f"targets[{i}].q", tg.q)
        w = _finite(f"targets[{i}].w", tg.w)
        if w.shape != (3,):
            raise ScheduleError(f"targets[{i}].w", f"a rate has 3 components, got {w.size}")
        if np.linalg.norm(w) > w_max:
            raise ScheduleError(f"targets[{i}].w", f"rate {np.linalg.norm(w):.4g} rad/s beyond what the "
                                                   f"rotors allow ({w_max:.4g} rad/s)")
    steps = np.diff(times)
    if np.any(steps < 0.0):
        i = int(np.argmax(steps < 0.0)) + 1
        raise ScheduleError(f"targets[{i}].t", f"times must be sorted ({times[i - 1]} then {times[i]})")
    if np.any(steps == 0.0):
        i = int(np.argmax(steps == 0.0)) + 1
        raise ScheduleError(f"targets[{i}].t", f"duplicate time {times[i]} s")
    if check_reachability and spacecraft is not None:
        zero_momentum = not np.any(w0) and not np.any(r0)
        _check_reachable(schedule, q0, times, w_max, max_body_acceleration(spacecraft) if zero_momentum
                         else None)


def _check_reachable(schedule: PointingSchedule, q0: np.ndarray, times: np.ndarray, w_max: float,
                     a_max: float | None) -> None:
    qs = np.vstack([q0, schedule.quaternions])
    ts = np.concatenate([[0.0], times])
    qe = error_quaternion(qs[:-1], qs[1:])
    angle = 2.0 * np.arctan2(np.linalg.norm(qe[:, :3], axis=1), np.abs(qe[:, 3]))
    needed = angle / w_max
    if a_max is not None:
        at_rest = np.array([True] + [tg.rate_constrained and not np.any(tg.w) for tg in schedule.targets])
        both = at_rest[:-1] & at_rest[1:]
        needed = np.where(both, rest_to_rest_time(angle, a_max, w_max), needed)
    available = np.diff(ts)
    bad = np.nonzero(needed > available + 1e-9)[0]
    if bad.size:
        i = int(bad[0])
        where = "q0" if i == 0 else f"targets[{i - 1}]"
        raise ScheduleError(f"targets[{i}]", f"unreachable: {math.degrees(angle[i]):.2f} deg from {where} in "
                                             f"{available[i]:.3g} s needs at least {needed[i]:.3g} s "
                                             f"(rate limit {w_max:.4g} rad/s"
                                             + (f", acceleration limit {a_max:.4g} rad/s^2)" if a_max else ")"))
