"""The rotors' power and energy (attitude paper, eqs. 27-28), defined once.

P = sum_i |u_i r_i| / J_r [W] (eq. 27 integrand; u [N m], r [N m s]); E = integral of P dt [J] (eq. 28).
"""
from __future__ import annotations

import numpy as np

from .spacecraft import Spacecraft
from .state import MOMENTUM


def rotor_power(u, r, sc: Spacecraft) -> np.ndarray:
    """Instantaneous ADCS power [W] of rotor torques u (..., 4) at rotor momenta r (..., 4) (eq. 27)."""
    return np.abs(np.asarray(u) * np.asarray(r)).sum(axis=-1) / sc.J_r


def node_energy(t, x, u, sc: Spacecraft) -> float:
    """Eq. 28 [J] by the trapezoid over the nodes (as eq. 57 evaluates it)."""
    return float(np.trapezoid(rotor_power(u, np.asarray(x)[:, MOMENTUM], sc), t))


def cumulative_energy(t: np.ndarray, P: np.ndarray) -> np.ndarray:
    """E(t) = integral of P dt (eq. 28), trapezoidal, E(t_0) = 0."""
    return np.concatenate([[0.0], np.cumsum(0.5 * (P[1:] + P[:-1]) * np.diff(t))])


def power_profile(t, x, u, sc: Spacecraft, n_fine: int = 20):
    """Dense (time, power [W], |r| max) along a FOH solution: r is exactly quadratic within intervals."""
    h = np.diff(t)
    sig = np.linspace(0.0, 1.0, n_fine, endpoint=False)
    uk, du = u[:-1], np.diff(u, axis=0)
    r = (x[:-1, None, MOMENTUM] + h[:, None, None] * (uk[:, None] * sig[None, :, None]
                                                      + du[:, None] * 0.5 * sig[None, :, None] ** 2))
    uu = uk[:, None] + du[:, None] * sig[None, :, None]
    tt = np.r_[(t[:-1, None] + h[:, None] * sig[None]).ravel(), t[-1]]
    P = np.r_[rotor_power(uu, r, sc).ravel(), rotor_power(u[-1], x[-1, MOMENTUM], sc)]
    return tt, P, max(float(np.abs(r).max()), float(np.abs(x[-1, MOMENTUM]).max()))


def power_energy(t, x, u, sc: Spacecraft) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Dense time, instantaneous power (eq. 27) and cumulative energy (eq. 28) of a FOH solution."""
    tt, P, _ = power_profile(t, x, u, sc)
    return tt, P, cumulative_energy(tt, P)
