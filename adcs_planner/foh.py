"""First-order-hold discretization of the time-normalized dynamics (attitude paper, eqs. 30-49).

For each interval ``[tau_k, tau_k+1]`` of ``K`` equally spaced nodes on ``[0, 1]`` (eq. 38) the input is the
FOH of eq. 41, and the exact discretization of the linearization (eqs. 33-37) is eq. 43::

    x_k+1 = A_k x_k + B_k^- u_k + B_k^+ u_k+1 + Sigma_k t_f + e_k

The integrals of eqs. 45-48 are computed in their inverse-free form (no Phi^-1): with
``M = [Phi, P^-, P^+, P_Sigma, P_e]`` one integrates ``M' = A(tau) M + [0, lambda^- B, lambda^+ B, Sigma, e]``,
``M(tau_k) = [I, 0, 0, 0, 0]``, together with the nonlinear state ``x' = F(x, u, t_f)`` (eq. 32) started from the
nominal node ``x_bar_k`` (multiple shooting, section IV.C). All K-1 intervals are integrated at once with
fixed-step RK4, vectorized over intervals.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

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
    h = dtau / n_substeps
    uk, uk1 = u_ref[:-1], u_ref[1:]
    c_bm, c_bp, c_s, c_e = nx, nx + nu, nx + 2 * nu, nx + 2 * nu + 1

    def rhs(s: float, x: np.ndarray, M: np.ndarray):
        lam_p = s / dtau                                            # eq. 42
        lam_m = 1.0 - lam_p
        u = lam_m * uk + lam_p * uk1                                # eq. 41
        fx, Af, Bf = f_jac(x, u)
        A = tf * Af                                                 # eq. 34
        B = tf * Bf                                                 # eq. 35
        F = tf * fx                                                 # eq. 32
        dM = A @ M
        dM[..., c_bm:c_bp] += lam_m * B
        dM[..., c_bp:c_s] += lam_p * B
        Ax_Bu = np.einsum("kij,kj->ki", A, x) + np.einsum("kij,kj->ki", B, u)
        if free_final_time:
            dM[..., c_s] += fx                                      # eq. 36
            dM[..., c_e] += -Ax_Bu                                  # eq. 37
        else:
            dM[..., c_e] += F - Ax_Bu                               # t_f is a constant: offset keeps F
        return F, dM

    x = x_ref[:-1].copy()
    M = np.zeros((K - 1, nx, nx + 2 * nu + 2))
    M[:, :, :nx] = np.eye(nx)
    s = 0.0
    for _ in range(n_substeps):                                     # RK4 over all intervals at once
        k1x, k1M = rhs(s, x, M)
        k2x, k2M = rhs(s + 0.5 * h, x + 0.5 * h * k1x, M + 0.5 * h * k1M)
        k3x, k3M = rhs(s + 0.5 * h, x + 0.5 * h * k2x, M + 0.5 * h * k2M)
        k4x, k4M = rhs(s + h, x + h * k3x, M + h * k3M)
        x = x + (h / 6.0) * (k1x + 2.0 * k2x + 2.0 * k3x + k4x)
        M = M + (h / 6.0) * (k1M + 2.0 * k2M + 2.0 * k3M + k4M)
        s += h
    return Discretization(A=M[..., :nx].copy(), B_minus=M[..., c_bm:c_bp].copy(),
                          B_plus=M[..., c_bp:c_s].copy(), Sigma=M[..., c_s].copy(),
                          e=M[..., c_e].copy(), x_prop=x)
