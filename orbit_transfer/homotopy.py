"""3D targets straight from the costate models: a homotopy in inclination inside one solve (ours).

The models are 2D; lifted to 3D (lambda_z = lambda_zdot = 0, eqs. of the paper's 3D initialization) they
reach targets up to about 45 deg directly (the paper's i = 45 example), not polar or retrograde ones.
The homotopy walks the target from there, s in [0, 1]: inclination s i and final velocity
(s u_f, v_circ + s (v_f - v_circ)) (:func:`case_at`), on the multiple-shooting unknowns
X = (p, tf, nodes) of :mod:`.multiple_shooting`:

1. start: s0 = min(1, 45 deg / i) from the models (at most START_CAP iterates); if that does not
   converge, s0 = 0 from the coplanar solution (the 2D solve, lifted);
2. steps of STEP_DEG (grown 2x after a step of <= 3 iterates, halved after a failed one), each from the
   tangent predictor X + ds dX/ds, dX/ds = -J^-1 dF/ds (only the final conditions and the
   transversality row move with s, so dF/ds needs no integration), corrected by the affine damping to
   |F| <= MID_TOL (at most STEP_CAP iterates);
3. at s = 1 to |F| <= 1e-9, then single shooting polishes to the request's tol.

Every evaluation is an iterate of the one solve, counted against its budget (the request's
max_iterations); a failure is reported when the budget is spent. Canonical units, angles in degrees.
"""
from __future__ import annotations

import math

import numpy as np

from .cases import CartesianCase
from .multiple_shooting import MultipleShooting, _affine_damped
from .shooting import Iterate, NewtonResult, ShotFailed, limited_newton
from .stages import SEGMENTS, history_rows
from .transfer import TransferRequest

START_DEG = 45.0    # the lifted models' reach: the first target of the walk
STEP_DEG = 30.0     # first step of the walk
START_CAP = 12      # iterates for the start from the models before starting from the coplanar solution
STEP_CAP = 6        # iterates for an intermediate step before it is halved
MID_TOL = 1e-3      # |F| of an intermediate step
FINAL_TOL = 1e-9    # multiple shooting at s = 1, before the single-shooting polish


def case_at(req: TransferRequest, s: float) -> CartesianCase:
    """The request's 3D case with its target moved a fraction s of the way from the coplanar circle."""
    v_circ = math.sqrt(1.0 / req.radius)
    v_f = req.tangential_velocity or v_circ
    return CartesianCase(req.replace(inclination_deg=s * req.inclination_deg, radial_velocity=s * req.radial_velocity,
                                     tangential_velocity=v_circ + s * (v_f - v_circ), dimension="3d"))


def d_residual_ds(req: TransferRequest, ms: MultipleShooting, s: float, ds: float = 1e-6) -> np.ndarray:
    """dF/ds at the last point ``ms`` evaluated: the final conditions at its end state and the extra
    (transversality) rows at its p, by central differences in s; the continuity rows do not move."""
    X, F, _, z_end = ms.last
    lay = ms.layout
    ahead, behind = case_at(req, s + ds).problem(), case_at(req, s - ds).problem()
    out = np.zeros_like(F)
    start = (lay.segments - 1) * lay.n
    terminal = (np.asarray(ahead.terminal(z_end)) - np.asarray(behind.terminal(z_end))) / (2.0 * ds)
    out[start:start + terminal.size] = terminal
    if ahead.extra is not None:
        out[start + terminal.size:] = (ahead.extra(X[:lay.k])[0] - behind.extra(X[:lay.k])[0]) / (2.0 * ds)
    return out


def _correct(ms, X_guess, tol, cap, stage, case, rows):
    """Affine-damped Newton from X_guess (ShotFailed if the guess cannot be integrated); rows appended."""
    F, J = ms.evaluate(X_guess)
    result = _affine_damped(ms, X_guess, F, J, tol, cap, case.tf_max(), None)
    rows += history_rows(case, result, stage, 0)
    return result


def inclination_homotopy(req: TransferRequest, solve, budget: int):
    """(NewtonResult on the request's case, history rows) within ``budget`` iterates (module doc).
    ``solve``: the solve driver, for the coplanar start."""
    inclination = req.inclination_deg
    rows: list[dict] = []
    s = min(1.0, START_DEG / inclination) if inclination > 0.0 else 1.0
    ms, X, s_done = None, None, None
    case = case_at(req, s)
    P0, _ = case.guess_from_model()
    try:
        trial = MultipleShooting(case.problem(), SEGMENTS)
        last = s >= 1.0
        result = _correct(trial, trial.initial_unknowns(P0), FINAL_TOL if last else MID_TOL,
                          min(budget, budget if last else START_CAP), f"homotopy {s * inclination:.4g} deg", case, rows)
        if result.converged:
            ms, X, s_done = trial, result.unknowns, s
    except ShotFailed:
        pass
    if X is None and len(rows) >= budget:
        return _failed(P0, None, rows, f"homotopy: the start at {s * inclination:.4g} deg did not converge "
                                       f"within the budget of {budget} iterates")
    if X is None:                  # from the coplanar solution instead
        planar = solve(req.replace(inclination_deg=0.0, dimension="2d", initial_guess=None, radial_velocity=0.0,
                                   tangential_velocity=0.0, max_iterations=max(1, budget - len(rows)),
                                   fallback=False))
        rows += [dict(row, stage=f"homotopy 0 deg ({row['stage']})") for row in planar.history]
        start = case_at(req, 0.0)
        if not planar.converged or len(rows) >= budget:
            P = start.guess_from_named({**planar.costates, "tf": planar.tf})
            return _numbered(NewtonResult(P, False, [Iterate(P, planar.residual_norm)],
                                          f"homotopy: the coplanar start did not converge ({planar.message})"), rows)
        ms = MultipleShooting(start.problem(), SEGMENTS)
        X = ms.initial_unknowns(start.guess_from_named({**planar.costates, "tf": planar.tf}))
        F, _ = ms.evaluate(X)          # the Jacobian of the tangent: one more evaluation, counted
        k = ms.layout.k
        rows.append({"iteration": 0, "stage": "homotopy 0 deg (lifted to 3D)", "tf": float(X[k]),
                     "unknowns": [float(x) for x in X[:k]], "residual_norm": float(np.linalg.norm(F)), "scale": None})
        s_done = 0.0
    step = None
    while True:
        if s_done >= 1.0:
            break
        if step is None:
            step = min(1.0 - s_done, STEP_DEG / inclination)
        s = min(1.0, s_done + step)
        last = s >= 1.0
        case = case_at(req, s)
        left = budget - len(rows)
        if left < 1:
            return _failed(X, ms, rows, f"homotopy: budget of {budget} iterates spent at "
                                        f"{s_done * inclination:.4g} deg of {inclination:.4g}")
        trial = MultipleShooting(case.problem(), SEGMENTS)
        predicted = X + (s - s_done) * -np.linalg.solve(ms.last[2], d_residual_ds(req, ms, s_done))
        try:
            result = _correct(trial, predicted, FINAL_TOL if last else MID_TOL, left if last else min(left, STEP_CAP),
                              f"homotopy {s * inclination:.4g} deg", case, rows)
        except ShotFailed:
            result = None
        if result is not None and result.converged:
            ms, X, s_done = trial, result.unknowns, s
            if result.iterations <= 3:
                step *= 2.0
        else:
            step *= 0.5
            if step * inclination < 0.5 or len(rows) >= budget:
                return _failed(X, ms, rows, f"homotopy: stopped at {s_done * inclination:.4g} deg of "
                                            f"{inclination:.4g} after {len(rows)} iterates "
                                            f"({result.message if result else 'shot failed'})")
    polish = limited_newton(case.problem(), X[:ms.layout.k + 1], tol=req.tol, tf_max=case.tf_max(),
                            max_iterations=max(1, budget - len(rows) + 1))
    rows += history_rows(case, polish, "single-shooting-polish", len(rows) - 1)[1:]
    polish.message = f"homotopy in inclination ({len(rows)} iterates); single shooting: {polish.message}"
    return _numbered(polish, rows)


def _numbered(result, rows):
    for i, row in enumerate(rows):
        row["iteration"] = i + 1
    return result, rows


def _failed(X, ms, rows, message):
    P = np.asarray(X if ms is None else X[:ms.layout.k + 1], dtype=float).copy()
    return _numbered(NewtonResult(P, False, [Iterate(P, rows[-1]["residual_norm"] if rows else math.inf)], message),
                     rows)
