"""The one propagator of the gyrostat (eq. 3): classical RK4, vectorized over leading dimensions, with
zero- or first-order-hold rotor torques (eq. 41).

PTR's discretization (:mod:`adcs_planner.foh`), the plant (:mod:`adcs_tracker.plant`), the tracker's step
grid (:mod:`adcs_tracker.lqr`) and the synthetic test references (:mod:`adcs_tracker.synthetic`) all step
through :func:`rk4`; FOH torques come from :func:`foh_dynamics`. The independent check of a solution is
:func:`resimulate` (scipy's adaptive DOP853, not RK4).
"""
from __future__ import annotations

from typing import Callable

import numpy as np

from .quaternion import quat_normalize
from .spacecraft import Spacecraft, gyrostat_f, gyrostat_f_single
from .state import NX, QUAT

DEFAULT_MAX_SUBSTEP = 0.05   # [s] the plant's and the tracker's RK4 substep bound


def rk4(f: Callable, t0, x0: np.ndarray, h, n: int) -> np.ndarray:
    """n classical RK4 steps of size h of x' = f(t, x). ``h`` is a scalar or an array broadcasting over
    x's leading dimensions (one step size per trajectory); t advances with it."""
    x = np.asarray(x0, dtype=float)
    h = np.asarray(h, dtype=float)
    hx = h.reshape(h.shape + (1,) * (x.ndim - h.ndim)) if h.ndim else h
    t = np.asarray(t0, dtype=float)
    for _ in range(n):
        k1 = f(t, x)
        k2 = f(t + 0.5 * h, x + 0.5 * hx * k1)
        k3 = f(t + 0.5 * h, x + 0.5 * hx * k2)
        k4 = f(t + h, x + hx * k3)
        x = x + (hx / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        t = t + h
    return x


def n_substeps(dt: float, max_substep: float = DEFAULT_MAX_SUBSTEP) -> int:
    """Equal RK4 substeps of at most ``max_substep`` covering ``dt``."""
    return max(1, int(np.ceil(float(dt) / max_substep - 1e-9)))


def foh_torque(u0, du, s, t0=0.0) -> np.ndarray:
    """The FOH torque of eq. 41 at time(s) s: u0 + du (s - t0), du the slope over the interval."""
    return u0 + du * (np.asarray(s) - t0)[..., None]


def foh_dynamics(sc: Spacecraft, u0, du, t0=0.0) -> Callable:
    """f(s, x) of eq. 3 under the FOH torque of eq. 41 (vectorized over intervals: u0, du (..., 4))."""
    return lambda s, x: gyrostat_f(x, foh_torque(u0, du, s, t0), sc)


def propagate_foh(sc: Spacecraft, t, u, x0, max_substep: float = 0.02) -> np.ndarray:
    """Node states (K, 11) of the nominal model from x0 under the FOH torque through nodes (t, u) (eq. 41),
    RK4 substeps of at most ``max_substep``, the quaternion renormalized at each node."""
    t = np.asarray(t, dtype=float)
    u = np.asarray(u, dtype=float)
    x = np.empty((len(t), NX))
    x[0] = x0
    for j in range(len(t) - 1):
        h = t[j + 1] - t[j]
        n = n_substeps(h, max_substep)
        xj = rk4(foh_dynamics(sc, u[j], (u[j + 1] - u[j]) / h, t0=t[j]), t[j], x[j], h / n, n)
        xj[QUAT] = quat_normalize(xj[QUAT])
        x[j + 1] = xj
    return x


def resimulate(t, x0, u, sc: Spacecraft, rtol: float = 1e-10, atol: float = 1e-12) -> np.ndarray:
    """The independent check: eq. 3 under the FOH torques (eq. 41) from x0 with scipy's adaptive DOP853,
    restarted at every node (the FOH torque has a kink there); the states (K, 11) at the node times t."""
    from scipy.integrate import solve_ivp
    t = np.asarray(t, dtype=float)
    u = np.asarray(u, dtype=float)
    slope = np.diff(u, axis=0) / np.diff(t)[:, None]
    f = gyrostat_f_single(sc)
    x = np.empty((len(t), NX))
    x[0] = x0
    for j in range(len(t) - 1):
        sol = solve_ivp(lambda tt, y: f(y, u[j] + slope[j] * (tt - t[j])), (t[j], t[j + 1]), x[j],
                        method="DOP853", rtol=rtol, atol=atol)
        x[j + 1] = sol.y[:, -1]
    return x
