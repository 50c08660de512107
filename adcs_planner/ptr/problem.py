"""What a PTR problem describes: its dynamics, scaling, initial guess, costs and constraints.

A problem (the minimum-time slew, the multi-target pointing) subclasses :class:`PTRProblem`. It never
touches the engine's own parts (the discretized dynamics with virtual controls, their penalty, the trust
region): it adds its cost terms and constraints to a
:class:`~adcs_planner.ptr.subproblem.ConvexSubproblem` in ``define`` and refreshes their data in
``set_data`` (per solve) and ``update`` (per iteration), in physical units.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .subproblem import ConvexSubproblem


class PTRProblem:
    """Base class of a PTR problem. Override the marked methods.

    Attributes a subclass sets: ``nx, nu, K``, ``free_final_time`` (bool) and, for a fixed final
    time, ``tf`` [s].
    """
    nx: int
    nu: int
    K: int
    free_final_time: bool = True
    tf: float = 1.0

    # -- dynamics in physical time (eq. 29); vectorized over leading dims ---------------------------
    def f(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:            # override
        raise NotImplementedError

    def jacobians(self, x: np.ndarray, u: np.ndarray):                  # override -> (A, B)
        raise NotImplementedError

    def f_and_jacobians(self, x: np.ndarray, u: np.ndarray):
        """(f, A, B) at once for x (n, nx), u (n, nu); override when sharing work is cheaper."""
        A, B = self.jacobians(x, u)
        return self.f(x, u), A, B

    def discretize(self, x_ref, u_ref, tf_ref, settings):
        """The FOH discretization (eqs. 41-49) about the nominal; override with a compiled kernel (the
        numpy path, :func:`adcs_planner.foh.foh_discretize`, is the default and the reference)."""
        from ..foh import foh_discretize
        return foh_discretize(self.f_and_jacobians, x_ref, u_ref, tf_ref, self.free_final_time,
                              settings.n_substeps)

    def jacobian_sparsity(self) -> tuple[np.ndarray, np.ndarray]:
        """Boolean structural masks of df/dx (nx, nx) and df/du (nx, nu); default dense."""
        return np.ones((self.nx, self.nx), bool), np.ones((self.nx, self.nu), bool)

    # -- scaling (per solve; physical = scale * solver variable) --------------------------------------
    def scales(self) -> tuple[np.ndarray, np.ndarray, float]:
        return np.ones(self.nx), np.ones(self.nu), float(self.tf)

    def structure_key(self) -> tuple:
        """Everything that changes the sparsity pattern defined in ``define`` (compiled-problem cache)."""
        return (type(self).__name__, self.nx, self.nu, self.K, self.free_final_time)

    # -- the convex subproblem ------------------------------------------------------------------------
    def define(self, sub: "ConvexSubproblem") -> None:                  # override: costs, constraints
        pass

    def set_data(self, sub: "ConvexSubproblem") -> None:
        """Per-solve data (boundary conditions, targets...) into blocks created by ``define``."""

    def update(self, sub: "ConvexSubproblem", x_ref, u_ref, tf_ref) -> None:
        """Per-iteration data (e.g. linearized non-convex constraints, eq. 55) about the nominal."""

    def initial_guess(self) -> tuple[np.ndarray, np.ndarray, float]:    # override -> (x, u, tf)
        raise NotImplementedError
