"""First-order-hold discretization of the time-normalized dynamics (attitude paper, eqs. 30-49).

For each interval ``[tau_k, tau_k+1]`` of ``K`` equally spaced nodes on ``[0, 1]`` (eq. 38) the input is the
FOH of eq. 41, and the exact discretization of the linearization (eqs. 33-37) is eq. 43::

    x_k+1 = A_k x_k + B_k^- u_k + B_k^+ u_k+1 + Sigma_k t_f + e_k

The integrals of eqs. 45-48 are computed in their inverse-free form (no Phi^-1): with
``M = [Phi, P^-, P^+, P_Sigma, P_e]`` one integrates ``M' = A(tau) M + [0, lambda^- B, lambda^+ B, Sigma, e]``,
``M(tau_k) = [I, 0, 0, 0, 0]``, together with the nonlinear state ``x' = F(x, u, t_f)`` (eq. 32) started from the
nominal node ``x_bar_k`` (multiple shooting, section IV.C). All K-1 intervals are integrated at once with
fixed-step RK4 (:func:`adcs_planner.propagate.rk4`), vectorized over intervals.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from .propagate import rk4

# f_jac(x (n, nx), u (n, nu)) -> (f (n, nx), A = df/dx (n, nx, nx), B = df/du (n, nx, nu)), physical time
DynamicsJacobianFn = Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]


@dataclass
class Discretization:
    A: np.ndarray        # (K-1, nx, nx)  eq. 44
    B_minus: np.ndarray  # (K-1, nx, nu)  eq. 45
    B_plus: np.ndarray   # (K-1, nx, nu)  eq. 46
    Sigma: np.ndarray    # (K-1, nx)      eq. 47 (zeros for a fixed final time)
    e: np.ndarray        # (K-1, nx)      eq. 48 (holds t_f * f terms for a fixed final time)
    x_prop: np.ndarray   # (K-1, nx) nonlinear propagation of x_bar_k over interval k

    def defects(self, x_ref: np.ndarray) -> np.ndarray:
        """Nonlinear dynamic defects x_prop_k - x_bar_k+1 (zero for a dynamically feasible nominal)."""
        return self.x_prop - x_ref[1:]

    def predict(self, x: np.ndarray, u: np.ndarray, tf: float) -> np.ndarray:
        """Right-hand side of eq. 43 for node values x (K, nx), u (K, nu)."""
        return (np.einsum("kij,kj->ki", self.A, x[:-1]) + np.einsum("kij,kj->ki", self.B_minus, u[:-1])
                + np.einsum("kij,kj->ki", self.B_plus, u[1:]) + self.Sigma * tf + self.e)


def foh_discretize(f_jac: DynamicsJacobianFn, x_ref: np.ndarray, u_ref: np.ndarray, tf: float,
                   free_final_time: bool = True, n_substeps: int = 4) -> Discretization:
    """FOH discretization (eqs. 41-49) about the nominal ``(x_ref (K, nx), u_ref (K, nu), tf)``."""
    x_ref = np.asarray(x_ref, dtype=float)
    u_ref = np.asarray(u_ref, dtype=float)
    K, nx = x_ref.shape
    nu = u_ref.shape[1]
    dtau = 1.0 / (K - 1)                                            # eq. 38, equal spacing
    uk, uk1 = u_ref[:-1], u_ref[1:]
    c_bm, c_bp, c_s, c_e = nx, nx + nu, nx + 2 * nu, nx + 2 * nu + 1

    def rhs(s, Y: np.ndarray) -> np.ndarray:
        """d/dtau of Y = [M | x] (K-1, nx, ncols + 1): the integrals (eqs. 44-48) and the state (eq. 32)."""
        x = Y[..., -1]
        lam_p = s / dtau                                            # eq. 42
        lam_m = 1.0 - lam_p
        u = lam_m * uk + lam_p * uk1                                # eq. 41
        fx, Af, Bf = f_jac(x, u)
        A = tf * Af                                                 # eq. 34
        B = tf * Bf                                                 # eq. 35
        dY = A @ Y                                                  # [A M | A x]
        Ax_Bu = dY[..., -1] + np.einsum("kij,kj->ki", B, u)
        dY[..., c_bm:c_bp] += lam_m * B
        dY[..., c_bp:c_s] += lam_p * B
        dY[..., -1] = tf * fx                                       # eq. 32
        if free_final_time:
            dY[..., c_s] += fx                                      # eq. 36
            dY[..., c_e] += -Ax_Bu                                  # eq. 37
        else:
            dY[..., c_e] += dY[..., -1] - Ax_Bu                     # t_f is a constant: offset keeps F
        return dY

    Y = np.zeros((K - 1, nx, nx + 2 * nu + 3))
    Y[:, :, :nx] = np.eye(nx)
    Y[..., -1] = x_ref[:-1]
    Y = rk4(rhs, 0.0, Y, dtau / n_substeps, n_substeps)             # all intervals at once
    M, x = Y[..., :-1], Y[..., -1]
    return Discretization(A=M[..., :nx].copy(), B_minus=M[..., c_bm:c_bp].copy(),
                          B_plus=M[..., c_bp:c_s].copy(), Sigma=M[..., c_s].copy(),
                          e=M[..., c_e].copy(), x_prop=x.copy())
