"""State and costate equations of the minimum-time transfer, in canonical units (mu = 1, r0 = 1, m0 = 1).

Two coordinate sets, as in Thorne & Hall:

* 2D polar, z = (r, u, v, lambda_r, lambda_u, lambda_v), eqs. (2)-(8). The polar angle theta is ignorable
  (its costate is zero because the final angle is free) and is only integrated for plots.
* 3D Cartesian, z = (x, y, z, xdot, ydot, zdot, lambda_x, lambda_y, lambda_z, lambda_xdot, lambda_ydot,
  lambda_zdot), eqs. (19)-(30).

The thrust acceleration is a(t) = T / (m_start + mdot t) (the paper's a(t) below eq. 7; its 3D equations
print A but the tables need T/m(t)). Each right-hand side has an analytic Jacobian so the shooting
Jacobian can come from the variational equations. The functions take plain floats in the hot path and
also work element-wise on numpy arrays (used for sampling thrust angles along a trajectory).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

POLAR_STATE_NAMES = ("r", "u", "v", "lambda_r", "lambda_u", "lambda_v")
CARTESIAN_STATE_NAMES = ("x", "y", "z", "xdot", "ydot", "zdot",
                         "lambda_x", "lambda_y", "lambda_z", "lambda_xdot", "lambda_ydot", "lambda_zdot")


@dataclass(frozen=True)
class Thrust:
    """Constant thrust T and mass-flow rate mdot (< 0 burns mass), canonical units.

    ``m_start`` is the mass at t = 0 (1 for the forward problem; the reversed orbit-lowering problem
    starts from the final mass).
    """
    thrust: float
    mdot: float = 0.0
    m_start: float = 1.0

    def mass(self, t):
        return self.m_start + self.mdot * t

    def acceleration(self, t):
        """a(t) = T / m(t) (below eq. 7)."""
        return self.thrust / (self.m_start + self.mdot * t)

    @property
    def burnout_time(self) -> float:
        """Time at which m(t) reaches zero (inf if mass does not decrease)."""
        return -self.m_start / self.mdot if self.mdot < 0 else math.inf


# ---------------------------------------------------------------- 2D polar, eqs. (1)-(8)

def polar_thrust_angle(lambda_u, lambda_v):
    """phi = atan(lambda_u / lambda_v), eq. (8), measured from the local horizon (quadrant-correct)."""
    return np.arctan2(lambda_u, lambda_v)


def polar_rhs(z, a):
    """Right-hand side of eqs. (2)-(7) with the optimal control (8); a is the thrust acceleration."""
    r, u, v, lambda_r, lambda_u, lambda_v = z
    rho = (lambda_u * lambda_u + lambda_v * lambda_v) ** 0.5
    sin_phi, cos_phi = lambda_u / rho, lambda_v / rho
    inv_r = 1.0 / r
    return (
        u,                                                                   # (2)
        v * v * inv_r - inv_r * inv_r + a * sin_phi,                         # (3)
        -u * v * inv_r + a * cos_phi,                                        # (4)
        lambda_u * (v * v - 2.0 * inv_r) * inv_r * inv_r
        - lambda_v * u * v * inv_r * inv_r,                                  # (5)
        -lambda_r + lambda_v * v * inv_r,                                    # (6)
        (-2.0 * lambda_u * v + lambda_v * u) * inv_r,                        # (7)
    )


def polar_jacobian(z, a) -> np.ndarray:
    """d(polar_rhs)/dz, 6 x 6, for the variational equations."""
    r, u, v, lambda_r, lambda_u, lambda_v = z
    rho = math.hypot(lambda_u, lambda_v)
    s, c = lambda_u / rho, lambda_v / rho
    ir = 1.0 / r
    ir2 = ir * ir
    ir3 = ir2 * ir
    return np.array((
        (0.0, 1.0, 0.0, 0.0, 0.0, 0.0),
        (-v * v * ir2 + 2.0 * ir3, 0.0, 2.0 * v * ir, 0.0, a * c * c / rho, -a * s * c / rho),
        (u * v * ir2, -v * ir, -u * ir, 0.0, -a * s * c / rho, a * s * s / rho),
        (-2.0 * lambda_u * v * v * ir3 + 6.0 * lambda_u * ir2 * ir2 + 2.0 * lambda_v * u * v * ir3,
         -lambda_v * v * ir2, (2.0 * lambda_u * v - lambda_v * u) * ir2, 0.0,
         v * v * ir2 - 2.0 * ir3, -u * v * ir2),
        (-lambda_v * v * ir2, 0.0, lambda_v * ir, -1.0, 0.0, v * ir),
        ((2.0 * lambda_u * v - lambda_v * u) * ir2, lambda_v * ir, -2.0 * lambda_u * ir, 0.0,
         -2.0 * v * ir, u * ir),
    ))


def polar_thrust_direction_jacobian(z) -> np.ndarray:
    """d(polar_rhs)/da: the thrust direction (0, sin phi, cos phi, 0, 0, 0)."""
    rho = math.hypot(z[4], z[5])
    return np.array((0.0, z[4] / rho, z[5] / rho, 0.0, 0.0, 0.0))


# ---------------------------------------------------------------- 3D Cartesian, eqs. (19)-(30)

def cartesian_thrust_angles(lambda_xdot, lambda_ydot, lambda_zdot):
    """alpha and beta of eqs. (23)-(24): in-plane angle from +x and elevation above the x-y plane."""
    alpha = np.arctan2(lambda_ydot, lambda_xdot)
    beta = np.arctan2(lambda_zdot, np.hypot(lambda_xdot, lambda_ydot))
    return alpha, beta


def cartesian_rhs(z, a) -> np.ndarray:
    """Right-hand side of eqs. (19)-(21), (25)-(30); the thrust is along lambda_vdot, eqs. (23)-(24)."""
    pos, vel, lam_r, lam_v = z[0:3], z[3:6], z[6:9], z[9:12]
    r2 = pos @ pos
    r = math.sqrt(r2)
    ir3 = 1.0 / (r2 * r)
    direction = lam_v / math.sqrt(lam_v @ lam_v)
    out = np.empty(12)
    out[0:3] = vel
    out[3:6] = -ir3 * pos + a * direction                                   # (19)-(21)
    out[6:9] = ir3 / r2 * (r2 * lam_v - 3.0 * (pos @ lam_v) * pos)          # (25)-(27)
    out[9:12] = -lam_r                                                      # (28)-(30)
    return out


def cartesian_jacobian(z, a) -> np.ndarray:
    """d(cartesian_rhs)/dz, 12 x 12."""
    pos, lam_v = z[0:3], z[9:12]
    r2 = pos @ pos
    r = math.sqrt(r2)
    ir3 = 1.0 / (r2 * r)
    ir5 = ir3 / r2
    eye = np.eye(3)
    gravity_gradient = ir5 * (3.0 * np.outer(pos, pos) - r2 * eye)          # d(-r/r^3)/dr
    norm_lv = math.sqrt(lam_v @ lam_v)
    direction = lam_v / norm_lv
    p_dot_l = pos @ lam_v
    # d/dr of G lambda_v, where G is the gravity gradient; lambda_r' = -G lambda_v
    d_g_lambda = (3.0 * ir5 * (p_dot_l * eye + np.outer(pos, lam_v) + np.outer(lam_v, pos))
                  - 15.0 * ir5 / r2 * p_dot_l * np.outer(pos, pos))
    jac = np.zeros((12, 12))
    jac[0:3, 3:6] = eye
    jac[3:6, 0:3] = gravity_gradient
    jac[3:6, 9:12] = a / norm_lv * (eye - np.outer(direction, direction))
    jac[6:9, 0:3] = -d_g_lambda
    jac[6:9, 9:12] = -gravity_gradient
    jac[9:12, 6:9] = -eye
    return jac


def cartesian_thrust_direction_jacobian(z) -> np.ndarray:
    """d(cartesian_rhs)/da."""
    out = np.zeros(12)
    lam_v = z[9:12]
    out[3:6] = lam_v / math.sqrt(lam_v @ lam_v)
    return out


def polar_variational(y, a, n_cols, force=0.0):
    """Fused right-hand side of eqs. (2)-(7) and of the variational equations Phi' = J Phi, in plain
    floats (the 2D system is small enough that numpy call overhead dominates).

    y = [z (6), Phi row-major (6 x n_cols)]. If ``force`` is non-zero the last column also gets the
    forcing force * d(rhs)/da (sensitivity to a parameter that scales the acceleration).
    """
    r, u, v, lambda_r, lambda_u, lambda_v = y[0:6]
    rho = math.sqrt(lambda_u * lambda_u + lambda_v * lambda_v)
    s, c = lambda_u / rho, lambda_v / rho
    ir = 1.0 / r
    ir2 = ir * ir
    ir3 = ir2 * ir
    out = [u, v * v * ir - ir2 + a * s, -u * v * ir + a * c,
           lambda_u * (v * v - 2.0 * ir) * ir2 - lambda_v * u * v * ir2,
           -lambda_r + lambda_v * v * ir, (-2.0 * lambda_u * v + lambda_v * u) * ir]
    j10, j12, j14, j15 = -v * v * ir2 + 2.0 * ir3, 2.0 * v * ir, a * c * c / rho, -a * s * c / rho
    j20, j21, j22, j24, j25 = u * v * ir2, -v * ir, -u * ir, -a * s * c / rho, a * s * s / rho
    j30 = -2.0 * lambda_u * v * v * ir3 + 6.0 * lambda_u * ir2 * ir2 + 2.0 * lambda_v * u * v * ir3
    j31, j32 = -lambda_v * v * ir2, (2.0 * lambda_u * v - lambda_v * u) * ir2
    j34, j35 = v * v * ir2 - 2.0 * ir3, -u * v * ir2
    j40, j42, j45 = -lambda_v * v * ir2, lambda_v * ir, v * ir
    j50, j51, j52, j54, j55 = (2.0 * lambda_u * v - lambda_v * u) * ir2, lambda_v * ir, -2.0 * lambda_u * ir, \
        -2.0 * v * ir, u * ir
    m = n_cols
    p0, p1, p2, p3, p4, p5 = (y[6 + i * m: 6 + (i + 1) * m] for i in range(6))
    rows = [[], [], [], [], [], []]
    for j in range(m):
        a0, a1, a2, a3, a4, a5 = p0[j], p1[j], p2[j], p3[j], p4[j], p5[j]
        rows[0].append(a1)
        rows[1].append(j10 * a0 + j12 * a2 + j14 * a4 + j15 * a5)
        rows[2].append(j20 * a0 + j21 * a1 + j22 * a2 + j24 * a4 + j25 * a5)
        rows[3].append(j30 * a0 + j31 * a1 + j32 * a2 + j34 * a4 + j35 * a5)
        rows[4].append(j40 * a0 + j42 * a2 - a3 + j45 * a5)
        rows[5].append(j50 * a0 + j51 * a1 + j52 * a2 + j54 * a4 + j55 * a5)
    if force:
        rows[1][-1] += force * s
        rows[2][-1] += force * c
    for row in rows:
        out.extend(row)
    return out
