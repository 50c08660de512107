"""Penalized Trust Region (PTR) sequential convex programming (attitude paper, Algorithm 1; eqs. 30-53, 71).

The engine is problem-agnostic. A problem (a :class:`PTRProblem` subclass) gives the dynamics, its
variable scaling, an initial guess, and its own cost terms and constraints, which it adds to a
:class:`ConvexSubproblem` once (``define``) and refreshes each iteration (``update``). The engine owns
the discretized dynamics with virtual controls (eqs. 43, 50), the L1 penalty (eq. 51) and the soft trust
region (eqs. 52-53).

Each convex subproblem is assembled directly as Clarabel's standard form (min 1/2 z'Pz + q'z s.t.
A z + s = b, s in cones) with scipy.sparse. The sparsity pattern is fixed when the problem is compiled;
an iteration only overwrites data arrays (the A_k, B_k^-, B_k^+, Sigma_k, e_k blocks, the trust-region
centre, and whatever the problem updates) and calls ``solver.update`` before re-solving, so Clarabel keeps
its symbolic factorization. A compiled subproblem can be re-used across solves of the same structure.

Variables are scaled for the solver: physical ``x = S_x x_hat``, ``u = S_u u_hat``, ``t_f = s_tf tf_hat``;
the problem API is always in physical units, the engine applies the column scaling. The trust-region
weight matrix of eq. 53 acts on the scaled variables ("assuming the system has been scaled").
"""
from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from .foh import Discretization, foh_discretize

log = logging.getLogger(__name__)

ZERO, NONNEG, SOC = "zero", "nonneg", "soc"


# ----------------------------------------------------------------------------------------------------
# settings, history, result
# ----------------------------------------------------------------------------------------------------
@dataclass
class PTRSettings:
    N_max: int = 20                  # Algorithm 1
    w_vc: float = 1e5                # eq. 51
    w_tr: float = 1e-1               # eq. 53
    eps_vc: float = 1e-5             # eq. 71
    eps_tr: float = 1e-5             # eq. 71
    # "quad": w_tr ||dz_k||_2^2 (default); "norm": w_tr ||dz_k||_2 (eq. 52 literally). The unsquared norm
    # is an exact penalty: the iterates stall in a dead zone where the cost decrease per step is below
    # K w_tr (measured: 60 deg x-slew converges 2% above the minimum time); the squared norm is smooth
    # at the fixed point, whose first-order conditions are then those of the discretized OPT.
    trust_region: str = "quad"
    n_substeps: int = 3              # RK4 steps per interval in the FOH discretization
    tol: float = 1e-8                # Clarabel gap / feasibility tolerances
    max_solver_iter: int = 100
    direct_solve_method: str = "faer"   # Clarabel KKT solver ("qdldl" is the portable fallback)
    max_threads: int = 1                # Clarabel threads (1: small KKT systems on a shared machine)
    solver_options: tuple = ()          # further Clarabel settings as (name, value) pairs
    verbose: bool = False


@dataclass
class IterationRecord:
    iteration: int
    J_vc: float                      # eq. 51 at the solution of this iteration
    J_tr: float                      # eq. 52 at the solution of this iteration
    cost: float                      # the problem's own cost terms (e.g. t_f), physical units
    defect: float                    # max |x_prop - x_bar_k+1| of the nominal (nonlinear feasibility)
    tf: float
    status: str
    solver_iterations: int
    t_discretize: float              # [s]
    t_update: float                  # [s]
    t_solve: float                   # [s]


@dataclass
class PTRResult:
    x: np.ndarray                    # (K, nx)
    u: np.ndarray                    # (K, nu)
    tf: float
    converged: bool
    iterations: int
    J_vc: float
    J_tr: float
    cost: float
    status: str
    solve_time_s: float
    setup_time_s: float
    history: list[IterationRecord] = field(default_factory=list)
    extras: dict = field(default_factory=dict)     # problem-specific values (e.g. epigraph variables)

    def history_array(self, name: str) -> np.ndarray:
        return np.array([getattr(h, name) for h in self.history], dtype=float)


# ----------------------------------------------------------------------------------------------------
# the problem interface
# ----------------------------------------------------------------------------------------------------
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


# ----------------------------------------------------------------------------------------------------
# the convex subproblem: fixed-pattern sparse assembly for Clarabel
# ----------------------------------------------------------------------------------------------------
@dataclass
class Block:
    """A group of constraint rows of one cone type. COO entries occupy ``coo[slice]`` of the global list;
    rhs values ``b`` are in physical units."""
    cone: str
    nrows: int
    rows: np.ndarray                 # local row of each entry
    cols: np.ndarray                 # global column of each entry
    vals: np.ndarray                 # physical coefficient of each entry
    b: np.ndarray                    # (nrows,)
    soc_dims: tuple = ()             # SOC: dimension of each cone, in row order
    row0: int = -1                   # global first row, set by compile
    coo: slice = field(default_factory=lambda: slice(0, 0))
    layout: tuple = ()               # SOC blocks made by add_soc: (n cones, d, m terms, p t-terms)


class ConvexSubproblem:
    """Variables, costs and constraints of one convex subproblem (the OPT of eqs. 58-63 / 64-69).

    Column layout: ``X`` (K*nx, node-major), ``U`` (K*nu), ``tf`` (one column if the final time is
    free), then engine variables (virtual controls and their L1 epigraph, trust-region epigraphs), then
    problem variables from :meth:`add_variables`.

    All problem-facing methods take physical units and return a block handle for later updates with
    :meth:`set_values` / :meth:`set_rhs`, or a cost handle for :meth:`set_cost`.
    """

    def __init__(self, K: int, nx: int, nu: int, free_final_time: bool, settings: PTRSettings,
                 A_mask: np.ndarray, B_mask: np.ndarray):
        self.K, self.nx, self.nu = K, nx, nu
        self.free_final_time = free_final_time
        self.settings = settings
        self.n = 0
        self._x0 = self._alloc(K * nx)
        self._u0 = self._alloc(K * nu)
        self.tf_col = self._alloc(1) if free_final_time else -1
        self.blocks: list[Block] = []
        self.handles: dict = {}          # a problem's block / cost handles, kept with the compiled structure
        self._costs: list[tuple[np.ndarray, np.ndarray]] = []
        self._compiled = False
        self._engine_define(A_mask, B_mask)

    # -- columns --------------------------------------------------------------------------------------
    def _alloc(self, n: int) -> int:
        start = self.n
        self.n += n
        return start

    def x_cols(self, k=None) -> np.ndarray:
        """Columns of x_k (nx,), or of all nodes (K, nx) when k is None; k may be an index array."""
        c = self._x0 + np.arange(self.K * self.nx).reshape(self.K, self.nx)
        return c if k is None else c[k]

    def u_cols(self, k=None) -> np.ndarray:
        c = self._u0 + np.arange(self.K * self.nu).reshape(self.K, self.nu)
        return c if k is None else c[k]

    def add_variables(self, n: int) -> np.ndarray:
        """n new problem variables (e.g. epigraph or slack variables); unit scaling; returns columns."""
        assert not self._compiled, "add variables in define()"
        return np.arange(self._alloc(n), self.n)

    # -- generic blocks -------------------------------------------------------------------------------
    def add_block(self, cone: str, nrows: int, rows, cols, vals, b, soc_dims=()) -> int:
        """Raw block: rows ``b - A_block z`` in ``cone`` (Clarabel convention). Returns a handle."""
        assert not self._compiled, "add blocks in define()"
        rows = np.asarray(rows, dtype=np.int64).ravel()
        cols = np.asarray(cols, dtype=np.int64).ravel()
        vals = np.asarray(vals, dtype=float)
        vals = vals.ravel() if vals.size == rows.size else np.broadcast_to(vals, rows.shape).astype(float)
        b = np.broadcast_to(np.asarray(b, dtype=float), (nrows,)).astype(float)
        self.blocks.append(Block(cone, nrows, rows, cols, vals, b, tuple(soc_dims)))
        return len(self.blocks) - 1

    def add_linear_eq(self, cols, a, b) -> int:
        """Rows ``sum_j a[i, j] z[cols[i, j]] = b[i]``; cols and a of shape (m, n_terms)."""
        cols = np.atleast_2d(np.asarray(cols))
        a = np.broadcast_to(np.asarray(a, dtype=float), cols.shape)
        m = cols.shape[0]
        rows = np.repeat(np.arange(m), cols.shape[1])
        return self.add_block(ZERO, m, rows, cols, a, b)

    def add_linear_ineq(self, cols, a, b) -> int:
        """Rows ``sum_j a[i, j] z[cols[i, j]] <= b[i]``."""
        cols = np.atleast_2d(np.asarray(cols))
        a = np.broadcast_to(np.asarray(a, dtype=float), cols.shape)
        m = cols.shape[0]
        rows = np.repeat(np.arange(m), cols.shape[1])
        return self.add_block(NONNEG, m, rows, cols, a, b)

    def add_bounds(self, cols, lo=None, hi=None) -> tuple[int | None, int | None]:
        """Box bounds ``lo <= z[cols] <= hi`` (None: no bound). Returns (lower handle, upper handle)."""
        cols = np.asarray(cols).ravel()
        h_lo = h_hi = None
        if hi is not None:
            h_hi = self.add_linear_ineq(cols[:, None], 1.0, np.broadcast_to(hi, cols.shape))
        if lo is not None:
            h_lo = self.add_linear_ineq(cols[:, None], -1.0, -np.broadcast_to(lo, cols.shape))
        return h_lo, h_hi

    def add_soc(self, t_cols, t_coef, t_const, cols, M, c) -> int:
        """n second-order cones ``|| M_i z[cols_i] - c_i ||_2 <= t_coef_i . z[t_cols_i] + t_const_i``.

        cols (n, m), M (n, d, m), c (n, d); t_cols (n, p), t_coef (n, p), t_const (n,) (p may be 0)."""
        cols = np.atleast_2d(np.asarray(cols))
        n, m = cols.shape
        M = np.broadcast_to(np.asarray(M, dtype=float), (n, M.shape[-2], m))
        d = M.shape[1]
        t_cols = np.asarray(t_cols).reshape(n, -1)
        p = t_cols.shape[1]
        t_coef = np.broadcast_to(np.asarray(t_coef, dtype=float), (n, p))
        dim = d + 1
        # cone i rows: [t; v] with s = b - A z: t-row: b = t_const, A = -t_coef; v-rows: b = -c, A = -M
        r_t = np.repeat(np.arange(n) * dim, p)
        r_v = (np.arange(n)[:, None, None] * dim + 1 + np.arange(d)[None, :, None]) + np.zeros((1, 1, m), int)
        c_v = np.broadcast_to(cols[:, None, :], (n, d, m))
        rows = np.concatenate([r_t, r_v.ravel()])
        allc = np.concatenate([t_cols.ravel(), c_v.ravel()])
        vals = np.concatenate([-t_coef.ravel(), -M.ravel()])
        b = np.empty((n, dim))
        b[:, 0] = np.broadcast_to(t_const, (n,))
        b[:, 1:] = -np.broadcast_to(c, (n, d))
        h = self.add_block(SOC, n * dim, rows, allc, vals, b.ravel(), soc_dims=(dim,) * n)
        self.blocks[h].layout = (n, d, m, p)
        return h

    def add_norm_cost(self, weight, cols, M, c) -> tuple[int, np.ndarray]:
        """Cost ``sum_i weight_i ||M_i z[cols_i] - c_i||_2`` via epigraph variables (e.g. eq. 17 terms).

        Returns (SOC block handle, epigraph columns)."""
        cols = np.atleast_2d(np.asarray(cols))
        n = cols.shape[0]
        t = self.add_variables(n)
        self.add_cost(t, np.broadcast_to(weight, (n,)))
        h = self.add_soc(t[:, None], 1.0, 0.0, cols, M, c)
        return h, t

    def add_norm_constraint(self, bound, cols, M, c) -> int:
        """``||M_i z[cols_i] - c_i||_2 <= bound_i`` (e.g. eqs. 25-26, a slew-rate bound)."""
        cols = np.atleast_2d(np.asarray(cols))
        n = cols.shape[0]
        return self.add_soc(np.zeros((n, 0), int), np.zeros((n, 0)), bound, cols, M, c)

    def add_cost(self, cols, coefs) -> int:
        """Linear cost ``sum coefs * z[cols]`` (physical units). Returns a cost handle."""
        cols = np.asarray(cols, dtype=np.int64).ravel()
        self._costs.append((cols, np.broadcast_to(np.asarray(coefs, float), cols.shape).astype(float)))
        return len(self._costs) - 1

    # -- updates ------------------------------------------------------------------------------------
    def set_values(self, handle: int, vals) -> None:
        """New coefficients of a block, in the order its entries were given (SOC: t-entries, then M)."""
        blk = self.blocks[handle]
        self._coo_vals[blk.coo] = np.asarray(vals, dtype=float).ravel()
        self._dirty_A = True

    def soc_values(self, handle: int, M, t_coef=None) -> None:
        """Update the M (and t_coef) of an SOC block made by :meth:`add_soc` / :meth:`add_norm_cost`."""
        blk = self.blocks[handle]
        n, d, m, p = blk.layout
        cur = self._coo_vals[blk.coo]
        if t_coef is not None:
            cur[:n * p] = -np.broadcast_to(t_coef, (n, p)).ravel()
        cur[n * p:] = -np.broadcast_to(M, (n, d, m)).ravel()
        self._coo_vals[blk.coo] = cur
        self._dirty_A = True

    def soc_rhs(self, handle: int, c=None, t_const=None) -> None:
        blk = self.blocks[handle]
        n, d, m, p = blk.layout
        b = self._b_phys[blk.row0:blk.row0 + blk.nrows].reshape(n, d + 1)
        if t_const is not None:
            b[:, 0] = t_const
        if c is not None:
            b[:, 1:] = -np.broadcast_to(c, (n, d))

    def set_rhs(self, handle: int, b) -> None:
        blk = self.blocks[handle]
        self._b_phys[blk.row0:blk.row0 + blk.nrows] = b

    def set_cost(self, handle: int, coefs) -> None:
        cols, _ = self._costs[handle]
        self._costs[handle] = (cols, np.broadcast_to(np.asarray(coefs, float), cols.shape).astype(float))
        self._dirty_q = True

    # -- engine-owned parts ---------------------------------------------------------------------------
    def _engine_define(self, A_mask, B_mask):
        K, nx, nu = self.K, self.nx, self.nu
        N = K - 1
        self.v_cols = np.arange(self._alloc(N * nx), self.n).reshape(N, nx)       # eq. 50 (scaled)
        self.nu_cols = np.arange(self._alloc(N * nx), self.n).reshape(N, nx)      # |v| epigraph
        # structural pattern of Phi (closure of A's pattern) and of B^-/B^+ (eqs. 44-46)
        reach = A_mask | np.eye(nx, dtype=bool)
        for _ in range(nx):
            nxt = (reach.astype(int) @ reach.astype(int)) > 0
            if (nxt == reach).all():
                break
            reach = nxt
        Bpat = (reach.astype(int) @ B_mask.astype(int)) > 0
        self._Ai, self._Aj = np.nonzero(reach)
        self._Bi, self._Bj = np.nonzero(Bpat)
        k = np.arange(N)
        xc, uc = self.x_cols(), self.u_cols()
        # rows: x_k+1 - A_k x_k - B^- u_k - B^+ u_k+1 - Sigma t_f - S_x v_hat = e_k   (eq. 50)
        r_A = (k[:, None] * nx + self._Ai[None]).ravel()
        c_A = xc[k][:, self._Aj].ravel()
        r_B = (k[:, None] * nx + self._Bi[None]).ravel()
        c_Bm = uc[k][:, self._Bj].ravel()
        c_Bp = uc[k + 1][:, self._Bj].ravel()
        r_I = np.arange(N * nx)
        parts_r = [r_A, r_B, r_B, r_I, r_I]
        parts_c = [c_A, c_Bm, c_Bp, xc[1:].ravel(), self.v_cols.ravel()]
        self._dyn_sizes = [len(r_A), len(r_B), len(r_B)]
        if self.free_final_time:
            parts_r.append(r_I)
            parts_c.append(np.full(N * nx, self.tf_col))
        rows = np.concatenate(parts_r)
        cols = np.concatenate(parts_c)
        self.h_dyn = self.add_block(ZERO, N * nx, rows, cols, 0.0, 0.0)
        # L1 epigraph (eq. 51): v_hat - nu <= 0, -v_hat - nu <= 0
        m = N * nx
        vr, nr = self.v_cols.ravel(), self.nu_cols.ravel()
        self.add_block(NONNEG, 2 * m, np.repeat(np.arange(2 * m), 2),
                       np.stack([np.r_[vr, vr], np.r_[nr, nr]], axis=1),
                       np.stack([np.r_[np.ones(m), -np.ones(m)], -np.ones(2 * m)], axis=1), 0.0)
        # trust region (eqs. 52-53) on scaled z_k = [x_hat_k, u_hat_k, tf_hat]
        self._tr_cols = np.concatenate([xc, uc] + ([np.full((K, 1), self.tf_col)] if self.free_final_time
                                                   else []), axis=1)
        if self.settings.trust_region == "norm":
            self.eta_cols = np.arange(self._alloc(K), self.n)
            d = self._tr_cols.shape[1]
            self.h_tr = self.add_soc(self.eta_cols[:, None], 1.0, 0.0, self._tr_cols,
                                     np.broadcast_to(np.eye(d), (K, d, d)), np.zeros((K, d)))
        elif self.settings.trust_region != "quad":
            raise ValueError("trust_region must be 'norm' or 'quad'")

    # -- compile ------------------------------------------------------------------------------------
    def compile(self) -> None:
        """Fix the pattern: order blocks by cone, build the CSC permutation and the cone list."""
        order = ([i for i, b in enumerate(self.blocks) if b.cone == ZERO]
                 + [i for i, b in enumerate(self.blocks) if b.cone == NONNEG]
                 + [i for i, b in enumerate(self.blocks) if b.cone == SOC])
        row0, pos = 0, 0
        rows, cols, vals = [], [], []
        for i in order:
            blk = self.blocks[i]
            blk.row0 = row0
            blk.coo = slice(pos, pos + len(blk.rows))
            rows.append(blk.rows + row0)
            cols.append(blk.cols)
            vals.append(blk.vals)
            row0 += blk.nrows
            pos += len(blk.rows)
        # keep the COO arrays in block-list order of `order`; index by block slices
        self.m = row0
        self._coo_rows = np.concatenate(rows)
        self._coo_cols = np.concatenate(cols)
        self._coo_vals = np.concatenate(vals)
        self._b_phys = np.zeros(self.m)
        for blk in self.blocks:
            self._b_phys[blk.row0:blk.row0 + blk.nrows] = blk.b
        nnz = len(self._coo_rows)
        tag = sp.coo_matrix((np.arange(1, nnz + 1, dtype=float), (self._coo_rows, self._coo_cols)),
                            shape=(self.m, self.n)).tocsc()
        if tag.nnz != nnz:
            raise ValueError("duplicate (row, column) entries in the subproblem")
        self._perm = tag.data.astype(np.int64) - 1
        self._csc_indices, self._csc_indptr = tag.indices.copy(), tag.indptr.copy()
        n_zero = sum(self.blocks[i].nrows for i in order if self.blocks[i].cone == ZERO)
        n_nonneg = sum(self.blocks[i].nrows for i in order if self.blocks[i].cone == NONNEG)
        self._cone_spec = [(ZERO, n_zero), (NONNEG, n_nonneg)] + [
            (SOC, d) for i in order if self.blocks[i].cone == SOC for d in self.blocks[i].soc_dims]
        # P: quadratic trust region or zero
        diag = np.zeros(self.n)
        if self.settings.trust_region == "quad":
            w = 2.0 * self.settings.w_tr
            diag[self.x_cols().ravel()] = w
            diag[self.u_cols().ravel()] = w
            if self.free_final_time:
                diag[self.tf_col] = w * self.K
        self._P = sp.diags(diag).tocsc() if self.settings.trust_region == "quad" else \
            sp.csc_matrix((self.n, self.n))
        self._solver = None
        self._compiled = True
        self._dirty_A = self._dirty_q = True
        dy = self.blocks[self.h_dyn].coo
        self._dyn_slice = dy

    # -- per solve / per iteration --------------------------------------------------------------------
    def set_scales(self, s_x, s_u, s_tf) -> None:
        self.s_x = np.asarray(s_x, float)
        self.s_u = np.asarray(s_u, float)
        self.s_tf = float(s_tf)
        cs = np.ones(self.n)
        cs[self.x_cols().ravel()] = np.tile(self.s_x, self.K)
        cs[self.u_cols().ravel()] = np.tile(self.s_u, self.K)
        if self.free_final_time:
            cs[self.tf_col] = self.s_tf
        self.colscale = cs
        rs = np.ones(self.m)
        blk = self.blocks[self.h_dyn]
        rs[blk.row0:blk.row0 + blk.nrows] = 1.0 / np.tile(self.s_x, self.K - 1)
        self.rowscale = rs
        self._factor = rs[self._coo_rows] * cs[self._coo_cols]
        # identity on x_k+1 and -S_x on v_hat (physical units; scaled rows give +1 / -1)
        N, nx = self.K - 1, self.nx
        i0 = blk.coo.start + sum(self._dyn_sizes)
        self._coo_vals[i0:i0 + N * nx] = 1.0
        self._coo_vals[i0 + N * nx:i0 + 2 * N * nx] = -np.tile(self.s_x, N)
        if self.settings.trust_region == "norm":
            # the trust region acts on the scaled variables: physical coefficient 1 / scale
            self.soc_values(self.h_tr, M=np.eye(self._tr_cols.shape[1])[None] / cs[self._tr_cols][:, None, :])
        self._dirty_A = self._dirty_q = True

    def set_dynamics(self, d: Discretization) -> None:
        """Write A_k, B_k^-, B_k^+, Sigma_k, e_k (eqs. 43-48) into the dynamics block."""
        blk = self.blocks[self.h_dyn]
        nA, nB, _ = self._dyn_sizes
        i0 = blk.coo.start
        N, nx = self.K - 1, self.nx
        v = self._coo_vals
        v[i0:i0 + nA] = -d.A[:, self._Ai, self._Aj].ravel()
        v[i0 + nA:i0 + nA + nB] = -d.B_minus[:, self._Bi, self._Bj].ravel()
        v[i0 + nA + nB:i0 + nA + 2 * nB] = -d.B_plus[:, self._Bi, self._Bj].ravel()
        if self.free_final_time:
            j0 = i0 + nA + 2 * nB + 2 * N * nx
            v[j0:j0 + N * nx] = -d.Sigma.ravel()
        self._b_phys[blk.row0:blk.row0 + blk.nrows] = d.e.ravel()
        self._dirty_A = True

    def set_trust_center(self, x_ref, u_ref, tf_ref) -> None:
        zc = [x_ref / self.s_x, u_ref / self.s_u]
        if self.free_final_time:
            zc.append(np.full((self.K, 1), tf_ref / self.s_tf))
        self._z_ref_hat = np.concatenate(zc, axis=1)                   # (K, d) scaled centre
        if self.settings.trust_region == "norm":
            self.soc_rhs(self.h_tr, c=self._z_ref_hat)
        self._dirty_q = True

    def _q(self) -> np.ndarray:
        cols = np.concatenate([c for c, _ in self._costs] + [self.nu_cols.ravel()])
        coefs = np.concatenate([a for _, a in self._costs] + [np.zeros(self.nu_cols.size)])
        q = np.bincount(cols, weights=coefs, minlength=self.n) * self.colscale
        q[self.nu_cols.ravel()] += self.settings.w_vc                           # eq. 51 (scaled v)
        if self.settings.trust_region == "norm":
            q[self.eta_cols] += self.settings.w_tr                              # eq. 52
        else:
            w = self.settings.w_tr
            zc = self._z_ref_hat
            np.add.at(q, self._tr_cols.ravel(), -2.0 * w * zc.ravel())
        return q

    def problem_cost(self, z_phys: np.ndarray) -> float:
        return float(sum(np.dot(a, z_phys[c]) for c, a in self._costs))

    def solve(self):
        import clarabel
        data = (self._coo_vals * self._factor)[self._perm]
        b = self._b_phys * self.rowscale
        q = self._q()
        if self._solver is None:
            A = sp.csc_matrix((data, self._csc_indices, self._csc_indptr), shape=(self.m, self.n))
            st = clarabel.DefaultSettings()
            st.verbose = self.settings.verbose
            st.presolve_enable = False
            st.input_sparse_dropzeros = False
            st.tol_gap_abs = st.tol_gap_rel = st.tol_feas = self.settings.tol
            st.max_iter = self.settings.max_solver_iter
            st.direct_solve_method = self.settings.direct_solve_method
            st.max_threads = self.settings.max_threads
            for name, value in self.settings.solver_options:
                setattr(st, name, value)
            cones = [_cone(kind, n) for kind, n in self._cone_spec if n > 0]
            self._solver = clarabel.DefaultSolver(self._P, q, A, b, cones, st)
        else:
            self._solver.update(q=q, b=b, A=data)
        sol = self._solver.solve()
        z_hat = np.asarray(sol.x)
        return z_hat * self.colscale, z_hat, str(sol.status), int(sol.iterations)

    def unpack(self, z_phys):
        x = z_phys[self.x_cols()]
        u = z_phys[self.u_cols()]
        tf = z_phys[self.tf_col] if self.free_final_time else None
        return x, u, tf


def _cone(kind: str, n: int):
    import clarabel
    return {ZERO: clarabel.ZeroConeT, NONNEG: clarabel.NonnegativeConeT, SOC: clarabel.SecondOrderConeT}[kind](n)


# ----------------------------------------------------------------------------------------------------
# Algorithm 1
# ----------------------------------------------------------------------------------------------------
def compile_problem(problem: PTRProblem, settings: PTRSettings) -> ConvexSubproblem:
    A_mask, B_mask = problem.jacobian_sparsity()
    sub = ConvexSubproblem(problem.K, problem.nx, problem.nu, problem.free_final_time, settings,
                           np.asarray(A_mask, bool), np.asarray(B_mask, bool))
    problem.define(sub)
    sub.compile()
    return sub


def ptr_solve(problem: PTRProblem, settings: PTRSettings | None = None, guess=None,
              sub: ConvexSubproblem | None = None, callback=None) -> PTRResult:
    """Run Algorithm 1 from the guess S^0 (eq. 70), default ``problem.initial_guess()``.

    ``sub`` is a compiled subproblem of the same structure to re-use (skips construction).
    ``callback(record)`` is called with each iteration's :class:`IterationRecord` (progress reporting)."""
    settings = settings or PTRSettings()
    t_start = time.perf_counter()
    if sub is None:
        sub = compile_problem(problem, settings)
    s_x, s_u, s_tf = problem.scales()
    sub.set_scales(s_x, s_u, s_tf)
    problem.set_data(sub)
    x_ref, u_ref, tf_ref = guess if guess is not None else problem.initial_guess()
    x_ref, u_ref = np.array(x_ref, float), np.array(u_ref, float)
    tf_ref = float(tf_ref if problem.free_final_time else problem.tf)
    setup = time.perf_counter() - t_start
    history: list[IterationRecord] = []
    converged = False
    status = ""
    J_vc = J_tr = cost = float("nan")
    z = None
    for i in range(1, settings.N_max + 1):
        t0 = time.perf_counter()
        d = foh_discretize(problem.f_and_jacobians, x_ref, u_ref, tf_ref,
                           problem.free_final_time, settings.n_substeps)          # eqs. 41-49
        t1 = time.perf_counter()
        sub.set_dynamics(d)
        sub.set_trust_center(x_ref, u_ref, tf_ref)
        problem.update(sub, x_ref, u_ref, tf_ref)
        t2 = time.perf_counter()
        z, z_hat, status, n_it = sub.solve()
        t3 = time.perf_counter()
        x, u, tf = sub.unpack(z)
        if tf is None:
            tf = tf_ref
        J_vc = settings.w_vc * float(np.abs(z_hat[sub.v_cols]).sum())              # eq. 51
        dz = np.concatenate([x / sub.s_x, u / sub.s_u] + ([np.full((sub.K, 1), tf / sub.s_tf)]
                                                          if problem.free_final_time else []), 1) \
            - sub._z_ref_hat
        nrm = np.linalg.norm(dz, axis=1)
        J_tr = settings.w_tr * float(nrm.sum() if settings.trust_region == "norm" else (nrm ** 2).sum())
        cost = sub.problem_cost(z)
        rec = IterationRecord(i, J_vc, J_tr, cost, float(np.abs(d.defects(x_ref)).max()), float(tf),
                              status, n_it, t1 - t0, t2 - t1, t3 - t2)
        history.append(rec)
        if callback is not None:
            callback(rec)
        log.debug("PTR %2d: J_vc=%.3e J_tr=%.3e cost=%.6g tf=%.5g defect=%.2e %s | disc %.1f ms, "
                  "update %.1f ms, solve %.1f ms", i, J_vc, J_tr, cost, tf, rec.defect, status,
                  1e3 * rec.t_discretize, 1e3 * rec.t_update, 1e3 * rec.t_solve)
        if not np.all(np.isfinite(z)) or status not in ("Solved", "AlmostSolved"):
            log.warning("PTR %d: convex subproblem status %s", i, status)
            if not np.all(np.isfinite(z)):
                break
        x_ref, u_ref, tf_ref = x, u, float(tf)
        if J_vc <= settings.eps_vc and J_tr <= settings.eps_tr:                    # eq. 71
            converged = True
            break
    total = time.perf_counter() - t_start
    extras = {"z": z, "sub": sub}
    log.info("PTR %s after %d iterations in %.3f s (cost %.6g, J_vc %.2e, J_tr %.2e)",
             "converged" if converged else "stopped", len(history), total, cost, J_vc, J_tr)
    return PTRResult(x=x_ref, u=u_ref, tf=float(tf_ref), converged=converged, iterations=len(history),
                     J_vc=J_vc, J_tr=J_tr, cost=cost, status=status, solve_time_s=total,
                     setup_time_s=setup, history=history, extras=extras)
