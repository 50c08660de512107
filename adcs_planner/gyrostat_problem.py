"""The gyrostat dynamics (eq. 3) as seen by the PTR engine: shared by every attitude problem."""
from __future__ import annotations

import numpy as np

from .ptr import PTRProblem
from .spacecraft import NU, NX, gyrostat_f, gyrostat_f_jacobians, gyrostat_jacobians
from .state import MOMENTUM, QUAT, RATE


def gyrostat_jacobian_sparsity() -> tuple[np.ndarray, np.ndarray]:
    """Non-zero pattern of A = df/dx and B = df/du of eq. 3."""
    A = np.zeros((NX, NX), bool)
    A[QUAT, QUAT.start:RATE.stop] = True            # q_dot(q, w), eq. 10
    A[RATE, RATE.start:MOMENTUM.stop] = True        # w_dot(w, r), eq. 11
    B = np.zeros((NX, NU), bool)
    B[RATE, :] = True
    B[MOMENTUM, :] = np.eye(NU, dtype=bool)  # r_dot = u, eq. 12
    return A, B


_KERNEL: list = []


def _compiled_foh():
    """adcs_planner.foh_compiled.foh_discretize_gyrostat, or None without numba (imported once, lazily)."""
    if not _KERNEL:
        try:
            from .foh_compiled import foh_discretize_gyrostat
        except ImportError:      # numba missing: the numpy path (same values to rounding)
            foh_discretize_gyrostat = None
        _KERNEL.append(foh_discretize_gyrostat)
    return _KERNEL[0]


class GyrostatProblem(PTRProblem):
    """A PTR problem on the gyrostat of spacecraft ``self.sc``: subclasses define costs and constraints."""

    def f(self, x, u):
        return gyrostat_f(x, u, self.sc)

    def jacobians(self, x, u):
        return gyrostat_jacobians(x, u, self.sc)

    def f_and_jacobians(self, x, u):
        return gyrostat_f_jacobians(x, u, self.sc)

    def discretize(self, x_ref, u_ref, tf_ref, settings):
        """eqs. 41-49 through the numba kernel (:mod:`adcs_planner.foh_compiled`) unless
        ``settings.discretization == "numpy"`` or numba is missing."""
        kernel = _compiled_foh() if settings.discretization == "compiled" else None
        if kernel is None:
            return super().discretize(x_ref, u_ref, tf_ref, settings)
        return kernel(x_ref, u_ref, tf_ref, self.sc, self.free_final_time, settings.n_substeps)

    def jacobian_sparsity(self):
        return gyrostat_jacobian_sparsity()

    # -- rotor power, eq. 27, convexified as IV.D.3 describes --------------------------------------------
    def define_rotor_power(self, sub, xc, uc) -> np.ndarray:
        """Epigraph variables s_ki >= |p_ki| of the linearized rotor power p_ki = ub r + rb u - ub rb (times
        J_r), and the node bound sum_i s_ki <= P_max J_r (eqs. 27, 56) when ``self.p_max`` is set.
        Handles: power_s, power_abs_hi, power_abs_lo[, power_max]. Returns s (K, 4) column indices."""
        K, H = self.K, sub.handles
        s = sub.add_variables(K * NU).reshape(K, NU)
        H["power_s"] = s
        cols = np.stack([xc[:, MOMENTUM], uc, s], axis=-1).reshape(-1, 3)
        zero = np.tile([0.0, 0.0, -1.0], (K * NU, 1))
        H["power_abs_hi"] = sub.add_linear_ineq(cols, zero, np.zeros(K * NU))
        H["power_abs_lo"] = sub.add_linear_ineq(cols, zero, np.zeros(K * NU))
        if self.p_max is not None:
            H["power_max"] = sub.add_linear_ineq(s, 1.0, np.full(K, self.p_max * self.sc.J_r))
        return s

    def update_rotor_power(self, sub, x_ref, u_ref) -> None:
        """Re-linearize p = ub r + rb u - ub rb about the nominal; p - s <= 0 and -p - s <= 0."""
        H = sub.handles
        rb, ub = x_ref[:, MOMENTUM].ravel(), u_ref.ravel()
        minus_one = -np.ones(rb.size)
        sub.set_values(H["power_abs_hi"], np.stack([ub, rb, minus_one], axis=1))
        sub.set_rhs(H["power_abs_hi"], ub * rb)
        sub.set_values(H["power_abs_lo"], np.stack([-ub, -rb, minus_one], axis=1))
        sub.set_rhs(H["power_abs_lo"], -ub * rb)
