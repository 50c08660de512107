"""PIQP (proximal interior point, sparse) as the solver of a :class:`~.conic.ConicProgram` without cones
beyond zero and nonnegative rows -- the minimum-time slew's subproblem (quadratic trust region).

``A z + s = b`` with ``s`` in the zero cone becomes PIQP's ``A_eq z = b``; nonnegative rows become
``G z <= h_u``, except rows with a single entry, which are box bounds ``x_l <= z <= x_u`` (PIQP keeps them
out of its KKT matrix: the rotor-momentum, torque and t_f bounds). The patterns of ``A_eq`` and ``G`` are
fixed once, like Clarabel's; the two halves of a range block (``add_linear_range``) are one two-sided
row ``h_l <= G z <= h_u``; a re-solve overwrites their data with ``update``.

Measured on the slew's subproblem (issue 18): PIQP 5.6 ms against Clarabel's 7.3 ms on the same data;
solutions equal to the solvers' tolerances (a test holds objective to 1e-8 and variables to 1e-6).
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

STATUS = {"PIQP_SOLVED": "Solved"}


def available() -> bool:
    try:
        import piqp  # noqa: F401
    except ImportError:
        return False
    return True


class PiqpBackend:
    """The PIQP view of a compiled :class:`~.conic.ConicProgram` ``prog`` (its COO arrays, row order and
    cones), set up on the first :meth:`solve` and updated afterwards."""

    def __init__(self, prog):
        spec = dict((k, 0) for k in ("zero", "nonneg"))
        for kind, n in prog._cone_spec:
            if kind not in spec:
                raise ValueError("the PIQP backend solves QPs only (no second-order cones)")
            spec[kind] += n
        m_eq, m_in = spec["zero"], spec["nonneg"]
        rows, cols = prog._coo_rows, prog._coo_cols
        per_row = np.bincount(rows, minlength=prog.m)
        # range blocks (ConicProgram.add_linear_range): the upper half is a G row, the lower half only
        # supplies its h_l
        lower = np.zeros(prog.m, bool)
        self._range_up, self._range_lo = [], []
        for blk in prog.blocks:
            if blk.layout and blk.layout[0] == "range" and per_row[blk.row0] > 1:   # (1 entry: box bounds)
                mr = blk.layout[1]
                lower[blk.row0 + mr:blk.row0 + 2 * mr] = True
                self._range_up.append(np.arange(blk.row0, blk.row0 + mr))
                self._range_lo.append(np.arange(blk.row0 + mr, blk.row0 + 2 * mr))
        self._range_up = np.concatenate(self._range_up + [np.zeros(0, np.int64)])
        self._range_lo = np.concatenate(self._range_lo + [np.zeros(0, np.int64)])
        is_eq = rows < m_eq
        is_box = (rows >= m_eq) & (per_row[rows] == 1)
        is_g = (rows >= m_eq) & ~is_box & ~lower[rows]
        self.n, self.m_eq = prog.n, m_eq
        self._eq = self._pattern(np.nonzero(is_eq)[0], rows, cols, prog.n, np.arange(m_eq))
        g_rows = np.unique(rows[is_g])
        local = np.full(prog.m, -1)
        local[g_rows] = np.arange(g_rows.size)
        self._g_rows = g_rows
        self._range_g = local[self._range_up]                  # their G rows
        self._g = self._pattern(np.nonzero(is_g)[0], local[rows], cols, prog.n, g_rows)
        self._box_entries = np.nonzero(is_box)[0]              # COO entries that are box bounds
        self._box_rows = rows[self._box_entries]
        self._box_cols = cols[self._box_entries]
        self._solver = None

    @staticmethod
    def _pattern(entries, rows, cols, n, row_set):
        """CSC pattern of the COO entries ``entries`` with rows numbered ``rows[entries]``: (permutation
        of the entries into CSC order, indices, indptr, shape)."""
        nnz = entries.size
        tag = sp.coo_matrix((np.arange(1, nnz + 1, dtype=float), (rows[entries], cols[entries])),
                            shape=(len(row_set), n)).tocsc()
        return entries[tag.data.astype(np.int64) - 1], tag.indices.copy(), tag.indptr.copy(), tag.shape

    @staticmethod
    def _csc(pat, vals):
        perm, indices, indptr, shape = pat
        return sp.csc_matrix((vals[perm], indices, indptr), shape=shape)

    def solve(self, prog, P, q, vals, b, settings):
        """Solve with scaled data ``vals`` (COO order), ``b`` (row order), ``q``. Returns (z_hat, status,
        iterations)."""
        import piqp
        A_eq = self._csc(self._eq, vals)
        G = self._csc(self._g, vals)
        h_u = b[self._g_rows]
        a = vals[self._box_entries]
        if np.any(a == 0.0):
            raise ValueError("a box-bound row has a zero coefficient")
        bound = b[self._box_rows] / a
        x_l = np.full(self.n, -np.inf)
        x_u = np.full(self.n, np.inf)
        np.maximum.at(x_l, self._box_cols[a < 0], bound[a < 0])
        np.minimum.at(x_u, self._box_cols[a > 0], bound[a > 0])
        b_eq = b[:self.m_eq]
        h_l = np.full(h_u.size, -np.inf)
        h_l[self._range_g] = -b[self._range_lo]
        if self._solver is None:
            s = piqp.SparseSolver()
            s.settings.verbose = bool(settings.verbose)
            # absolute residuals and gap to tol, relative ones to min(tol, PIQP's 1e-9): with 1e-8 for both the
            # 20 bench slews take 6.7 PTR iterations on average instead of 5.5 (J_vc, J_tr <= 1e-5 need it)
            tol = getattr(settings, "piqp_tol", settings.tol)
            s.settings.eps_abs = s.settings.eps_duality_gap_abs = tol
            s.settings.eps_rel = s.settings.eps_duality_gap_rel = min(tol, s.settings.eps_rel)
            s.settings.max_iter = settings.max_solver_iter
            s.settings.num_threads = 1
            s.setup(P, q, A_eq, b_eq, G, h_l, h_u, x_l, x_u)
            self._solver = s
        else:
            self._solver.update(c=q, A=A_eq, b=b_eq, G=G, h_l=h_l, h_u=h_u, x_l=x_l, x_u=x_u)
        status = self._solver.solve()
        res = self._solver.result
        name = str(status).split(".")[-1]
        return np.asarray(res.x).copy(), STATUS.get(name, name), int(res.info.iter)
