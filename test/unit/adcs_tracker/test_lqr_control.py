"""The tracker's fast paths checked against python-control (an independent implementation).

- The ZOH discretization of the error model (eq. 79), batched matrix exponentials in
  :func:`adcs_tracker.error_model.zoh_discretize`, equals ``control.c2d(..., method="zoh")`` per step along
  a real step grid.
- The backward recursion of eqs. 83-84 (:func:`adcs_tracker.lqr.riccati_recursion`), run long on a
  time-invariant model, reaches the infinite-horizon gain of ``control.dlqr`` (the DARE). The full error
  model cannot be given to dlqr: the inertial angular momentum (3 directions) is uncontrollable by the
  rotors, so its DARE has no stabilizing solution; the attitude part (phi, dw) with the rotor torques as
  input is controllable and is what the check uses.
"""
from __future__ import annotations

import control
import numpy as np
import pytest

from adcs_planner.state import RATE
from adcs_tracker.error_model import error_jacobians, zoh_discretize
from adcs_tracker.lqr import Q_DEFAULT, R_DEFAULT, riccati_recursion, step_grid
from adcs_tracker.synthetic import synthetic_reference


def test_zoh_equals_control_c2d_along_a_step_grid(sc):
    ref = synthetic_reference("smooth", T=20.0, h=1.0, seed=2, sc=sc)
    grid = step_grid(ref, sc, dt=0.1)
    idx = np.arange(0, len(grid.dt), 17)
    A, B = error_jacobians(grid.x[idx], sc)
    Ad, Bd = zoh_discretize(A, B, grid.dt[idx])
    for i, k in enumerate(idx):
        sysd = control.c2d(control.ss(A[i], B[i], np.eye(A.shape[-1]), 0.0), float(grid.dt[k]), method="zoh")
        np.testing.assert_allclose(Ad[i], sysd.A, rtol=0.0, atol=1e-9)
        np.testing.assert_allclose(Bd[i], sysd.B, rtol=0.0, atol=1e-9)


@pytest.mark.parametrize("dt", [0.1, 1.0])
def test_long_riccati_recursion_reaches_the_dlqr_gain(sc, dt):
    A, B = error_jacobians(np.r_[0.0, 0.0, 0.0, 1.0, 0.01, -0.02, 0.005, 0.0, 0.0, 0.0, 0.0], sc)
    keep = np.r_[0:3, 3:6]                                   # phi and dw of the error state dx (eq. 77)
    A, B = A[np.ix_(keep, keep)], B[keep]
    Ad, Bd = zoh_discretize(A, B, dt)
    Q = Q_DEFAULT[np.ix_(keep, keep)]
    N = 4000
    K, _ = riccati_recursion(np.broadcast_to(Ad, (N,) + Ad.shape), np.broadcast_to(Bd, (N,) + Bd.shape),
                             np.broadcast_to(Q, (N + 1,) + Q.shape), np.broadcast_to(R_DEFAULT, (N,) + R_DEFAULT.shape))
    K_inf, _, poles = control.dlqr(Ad, Bd, Q, R_DEFAULT)
    assert np.all(np.abs(poles) < 1.0)
    np.testing.assert_allclose(K[0], K_inf, rtol=0.0, atol=1e-9 * np.abs(K_inf).max())
    assert not np.allclose(K[-1], K_inf, atol=1e-3 * np.abs(K_inf).max())    # the horizon end still differs


def test_full_error_model_has_an_uncontrollable_momentum(sc):
    """Why the hold gain is the recursion's limit and not dlqr: 3 directions of the error model
    (the inertial angular momentum) are uncontrollable."""
    A, B = error_jacobians(np.r_[0.0, 0.0, 0.0, 1.0, np.zeros(RATE.stop - RATE.start), np.zeros(4)], sc)
    Ad, Bd = zoh_discretize(A, B, 0.1)
    s = np.linalg.svd(control.ctrb(Ad, Bd), compute_uv=False)
    assert np.sum(s > 1e-9 * s[0]) == A.shape[0] - 3
