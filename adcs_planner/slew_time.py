"""Rest-to-rest slew-time models of the double integrator about the Euler axis, defined once.

A rotation by theta about a fixed body axis e with angular acceleration at most a and rate at most w takes
``2 sqrt(theta / a)`` (bang-bang) while ``theta <= w^2 / a``, else ``theta / w + w / a`` (bang-coast-bang).
Two choices of (a, w) about e are used:

- optimistic, :func:`eigenaxis_inertia_torque`: J_e = e'Je and the largest torque along e,
  tau_e = u_max sum_j |e . A_r[:, j]| -- exact for principal axes until the rotors saturate; the PTR
  initial guess for t_f (:func:`eigenaxis_time_estimate`);
- conservative, :func:`eigenaxis_limits`: the minimum-norm allocation u = pinv(A_r) J e, a feasible
  choice -- the scheduler's insight model (:func:`double_integrator_time`).
"""
from __future__ import annotations

import numpy as np

from .quaternion import error_quaternion, quat_normalize, quat_to_axis_angle


def rest_to_rest_time(angle, accel, rate=np.inf) -> np.ndarray:
    """Minimum rest-to-rest time [s] of a rotation by ``angle`` [rad] with |dw/dt| <= accel [rad/s^2] and
    |w| <= rate [rad/s]."""
    th = np.asarray(angle, dtype=float)
    bang = 2.0 * np.sqrt(th / accel)
    coast = th / rate + rate / accel
    return np.where(th <= rate ** 2 / accel, bang, coast)


def eigenaxis_inertia_torque(axis, sc) -> tuple[float, float]:
    """(J_e [kg m^2], tau_e [N m]) about the unit body axis e: e'Je and u_max sum_j |e . A_r[:, j]|."""
    axis = np.asarray(axis, dtype=float)
    return float(axis @ sc.J @ axis), float(sc.u_max * np.abs(axis @ sc.A_r).sum())


def eigenaxis_time_estimate(q_initial, q_final, sc) -> float:
    """Optimistic double-integrator time 2 sqrt(theta J_e / tau_e) [s] of the rotation q_initial -> q_final
    (the PTR initial guess for t_f; exact for principal axes until rotor saturation)."""
    axis, theta = quat_to_axis_angle(error_quaternion(q_initial, quat_normalize(np.asarray(q_final, float))))
    J_e, tau_e = eigenaxis_inertia_torque(axis, sc)
    return 2.0 * np.sqrt(max(float(theta), 1e-9) * J_e / tau_e)


def eigenaxis_limits(axis, sc) -> tuple[np.ndarray, np.ndarray]:
    """Achievable angular acceleration and rate (...,) [rad/s^2, rad/s] about body ``axis`` with the
    minimum-norm rotor allocation u = pinv(A_r) J e (a conservative, feasible choice)."""
    e = np.asarray(axis, dtype=float)
    alloc = e @ (np.linalg.pinv(sc.A_r) @ sc.J).T          # (..., 4) per unit accel/rate
    worst = np.max(np.abs(alloc), axis=-1)
    return sc.u_max / worst, sc.r_max / worst


def double_integrator_time(angle, axis, sc) -> np.ndarray:
    """Conservative rest-to-rest eigenaxis slew time [s] with the limits of :func:`eigenaxis_limits`."""
    a, w = eigenaxis_limits(axis, sc)
    return rest_to_rest_time(angle, a, w)
