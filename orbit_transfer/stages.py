"""The stages a solve is made of, each one run of a solution method on a case, with its history rows.

* :func:`newton`: single shooting (:mod:`.shooting`, Newton with the limiter, eq. 18);
* :func:`newton_in_form`: 3D single shooting in one written form of the final conditions, checked in the
  full h-vector form;
* :func:`multiple_then_polish`: multiple shooting (:mod:`.multiple_shooting`) to MULTIPLE_TOL, then a
  single-shooting polish to the request's tol.

Each returns the method's NewtonResult (P = (p, tf') on plain arrays) and one history row per iterate:
iteration, stage, tf [TU], unknowns, residual_norm, scale (eq. 18), rejected (a trial that was counted
and not kept).
"""
from __future__ import annotations

from . import progress
from .multiple_shooting import multiple_shooting_newton
from .shooting import NewtonResult, limited_newton

SEGMENTS = 8            # multiple-shooting segments (equal fractions of tf)
MULTIPLE_TOL = 1e-9     # multiple-shooting |F| at which single shooting takes over for the polish
STALL_WINDOW = 25       # iterates without a 10% drop of |F| that count as a stall (when a fallback exists)
CONTINUATION_TOL = 1e-8


def history_rows(case, result: NewtonResult, stage: str, start: int) -> list[dict]:
    """One row per iterate of ``result``, numbered from start + 1; tf in TU (``case.tf_scale``)."""
    rows = []
    for i, it in enumerate(result.history):
        rows.append({"iteration": start + i + 1, "stage": stage, "tf": float(it.P[-1]) * case.tf_scale,
                     "unknowns": [float(x) for x in it.P[:-1]], "residual_norm": it.residual_norm,
                     "scale": it.scale, **({"rejected": True} if it.rejected else {})})
    return rows


def newton(case, P0, req, form="momentum", max_iterations=None, tol=None, stall_window=None, detail="newton",
           stage=progress.SINGLE_SHOOTING):
    """Single shooting on ``case`` from P0 (limits and tol from ``req`` unless given); its iterates are
    reported as ``stage`` (:mod:`.progress`; ``detail`` names the step)."""
    with progress.stage(stage, detail, case.tf_scale):
        return limited_newton(case.problem(form), P0, tol=tol or req.tol,
                              max_iterations=max_iterations or req.max_iterations, tf_max=case.tf_max(),
                              stall_window=stall_window)


def newton_in_form(case, P0, req, form, stall_window=None):
    """3D Newton in one written form of the final conditions; a ``radius``-form solution is then
    checked against the full ``momentum`` form (h vector, which also fixes the sign of h_z) and
    polished in it if needed (those iterates are counted)."""
    result = newton(case, P0, req, form=form, stall_window=stall_window, detail=f"newton-{form}-form")
    rows = history_rows(case, result, f"newton-{form}-form", 0)
    if not result.converged or form == "momentum":
        return result, rows
    with progress.stage(progress.SINGLE_SHOOTING, mute=True):        # a check, not counted
        check = limited_newton(case.problem("momentum"), result.P, tol=max(10.0 * req.tol, 1e-9), max_iterations=1)
    if check.converged:
        return result, rows
    polish = newton(case, result.P, req, form="momentum", max_iterations=10, detail="polish-momentum-form",
                    stage=progress.POLISH)
    return polish, rows + history_rows(case, polish, "polish-momentum-form", 0)


def multiple_then_polish(case, P0, req, max_iterations: int | None = None):
    """Multiple shooting to MULTIPLE_TOL, then single shooting from its (p, tf) to req.tol, all within
    ``max_iterations`` (default req.max_iterations) iterates. The polish starts at the point multiple
    shooting ended on, so that point is counted once. 3D: the full h-vector ("momentum") form."""
    problem = case.problem()
    budget = max_iterations or req.max_iterations
    with progress.stage(progress.MULTIPLE_SHOOTING, "multiple-shooting", case.tf_scale):
        ms = multiple_shooting_newton(problem, P0, segments=SEGMENTS, tol=max(req.tol, MULTIPLE_TOL),
                                      max_iterations=budget, tf_max=case.tf_max())
    rows = history_rows(case, ms, "multiple-shooting", 0)
    if not ms.converged:
        return ms, rows
    with progress.stage(progress.POLISH, "single-shooting-polish", case.tf_scale, skip_first=True):
        polish = limited_newton(problem, ms.P, tol=req.tol, tf_max=case.tf_max(),
                                max_iterations=max(1, budget - ms.iterations + 1))
    more = history_rows(case, polish, "single-shooting-polish", ms.iterations - 1)[1:]
    polish.message = f"{ms.message}; single shooting: {polish.message}"
    polish.history = ms.history + polish.history[1:]
    return polish, rows + more
