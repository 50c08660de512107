"""The gyrostat dynamics (eq. 3) as seen by the PTR engine: shared by every attitude problem."""
from __future__ import annotations

import numpy as np

from .ptr import PTRProblem
from .spacecraft import NU, NX, gyrostat_f, gyrostat_f_jacobians, gyrostat_jacobians


def gyrostat_jacobian_sparsity() -> tuple[np.ndarray, np.ndarray]:
    """Non-zero pattern of A = df/dx and B = df/du of eq. 3."""
    A = np.zeros((NX, NX), bool)
    A[0:4, 0:7] = True                  # q_dot(q, w), eq. 10
    A[4:7, 4:11] = True                 # w_dot(w, r), eq. 11
    B = np.zeros((NX, NU), bool)
    B[4:7, :] = True
    B[7:11, :] = np.eye(NU, dtype=bool)  # r_dot = u, eq. 12
    return A, B


class GyrostatProblem(PTRProblem):
    """A PTR problem on the gyrostat of spacecraft ``self.sc``: subclasses define costs and constraints."""

    def f(self, x, u):
        return gyrostat_f(x, u, self.sc)

    def jacobians(self, x, u):
        return gyrostat_jacobians(x, u, self.sc)

    def f_and_jacobians(self, x, u):
        return gyrostat_f_jacobians(x, u, self.sc)

    def jacobian_sparsity(self):
        return gyrostat_jacobian_sparsity()
