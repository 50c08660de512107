"""Trajectory assembly: a solved transfer re-integrated from its initial costates and sampled on [0, tf].

Canonical units (mu = 1, r0 = 1 DU, m0 = 1). The 2D polar state (r, u, v, lambda_r, lambda_u, lambda_v)
with the polar angle theta (theta' = v / r) is turned into the Cartesian frame of the initial orbit (x-y
plane, start at x = 1); the thrust direction is the primer vector's, eq. (8) in 2D, eqs. (23)-(24) in 3D.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from . import dynamics, problems
from .dynamics import Thrust

POLAR_COSTATE_NAMES = ("lambda_r", "lambda_u", "lambda_v")


@dataclass
class Trajectory:
    """A sampled transfer, canonical units: t (N,), position/velocity/thrust_direction (N, 3), mass (N,),
    costates (N, k) named by ``costate_names``, thrust_angles: {'phi'} in 2D or {'alpha', 'beta'} (rad)."""
    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    thrust_direction: np.ndarray
    mass: np.ndarray
    costates: np.ndarray
    costate_names: tuple
    thrust_angles: dict


def sample(rhs, z0, thrust: Thrust, tf: float, n: int, theta: bool = False):
    """Integrate the state/costate system (no sensitivities) and sample it at n points of [0, tf]."""
    def fun(t, y):
        a = thrust.acceleration(t)
        f = np.asarray(rhs(y[:z0.size], a), dtype=float)
        return np.append(f, y[2] / y[0]) if theta else f      # theta' = v / r
    y0 = np.append(z0, 0.0) if theta else z0
    t_eval = np.linspace(0.0, tf, max(int(n), 2))
    sol = solve_ivp(fun, (0.0, tf), y0, method="DOP853", rtol=1e-12, atol=1e-12, t_eval=t_eval)
    return sol.t, sol.y


def polar_trajectory(t, states, theta, mass) -> Trajectory:
    """The 2D samples (rows r, u, v, lambda_r, lambda_u, lambda_v; polar angle theta) in Cartesian form."""
    r, u, v, lam_r, lam_u, lam_v = states
    radial = np.stack([np.cos(theta), np.sin(theta), np.zeros_like(theta)], axis=1)
    along = np.stack([-np.sin(theta), np.cos(theta), np.zeros_like(theta)], axis=1)
    rho = np.hypot(lam_u, lam_v)
    direction = radial * (lam_u / rho)[:, None] + along * (lam_v / rho)[:, None]
    return Trajectory(t, radial * r[:, None], radial * u[:, None] + along * v[:, None], direction, mass,
                      np.stack([lam_r, lam_u, lam_v], axis=1), POLAR_COSTATE_NAMES,
                      {"phi": dynamics.polar_thrust_angle(lam_u, lam_v)})


def cartesian_trajectory(t, states, mass) -> Trajectory:
    """The 3D samples (rows x, y, z, xdot, ydot, zdot, then the six costates) as a Trajectory."""
    lam_v = states[9:12]
    direction = (lam_v / np.linalg.norm(lam_v, axis=0)).T
    alpha, beta = dynamics.cartesian_thrust_angles(*lam_v)
    return Trajectory(t, states[0:3].T, states[3:6].T, direction, mass, states[6:12].T,
                      problems.CARTESIAN_COSTATE_NAMES, {"alpha": alpha, "beta": beta})
