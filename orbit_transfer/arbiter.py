"""The direct method as the arbiter of 3D solves (``fallback="direct"``), ours. Canonical units (mu = 1,
r0 = 1 DU, m0 = 1).

A 3D target can have several extremals (many-revolution problems especially): the homotopy in
inclination may find one that is not the minimum, or none. With ``fallback="direct"`` the solve
(:func:`arbitrate`) gathers candidates of the requested formulation and keeps the one of least tf:

1. the homotopy's extremal (:mod:`.homotopy`), if it converged;
2. the other formulation's extremal by its own homotopy, walked to this formulation's transversality
   condition (:mod:`.transversality`). The paper's extremal is a feasible transfer to the same target,
   so the optimal formulation's minimum cannot be longer: an optimal candidate longer than it is not the
   minimum;
3. the direct method (:mod:`.direct`, CasADi + IPOPT) when no candidate converged, when the optimal
   candidate is longer than the paper's transfer, or when ``certify`` asks: its minimum from the
   coplanar optimum (:mod:`.direct_walk`) or, where that walk does not get there, from Lyapunov
   feedback transfers (:mod:`.feedback_guess`); handed to multiple shooting, which converges on the
   optimal extremal there (and for the paper formulation walked on to the paper's condition).

The direct check (``TransferSolution.direct_check``) compares the answer's tf with the direct minimum:
agreed when equal to AGREEMENT (relative); a direct tf that differs by more than RESOLVE_ABOVE (but
at most RESOLVE_BELOW) is first re-solved on a refined mesh (:mod:`.mesh_refinement`), so that equality
is claimed only where the direct tf's own error is well below AGREEMENT. Where the direct minimum is
longer, the direct method is started on the answer's own trajectory (a local minimum of the NLP there
is the check). For the paper formulation the check is that its transfer is not shorter than the
minimum. Every NLP solve is one row of the history (stage ``direct ...``, with its IPOPT iterations);
the whole direct stage stops at ``budget_s`` seconds.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from . import direct_guess, direct_walk, progress
from .cases import CartesianCase
from .direct import DirectSolution, Transcription
from .feedback_guess import lyapunov_guess
from .homotopy import SEGMENTS, inclination_homotopy
from .multiple_shooting import MultipleShooting, _affine_damped
from .shooting import NewtonResult, ShotFailed, limited_newton
from .stages import history_rows
from .transversality import to_optimal, to_paper

AGREEMENT = 1e-6            # |tf - tf_direct| / tf of a certified answer
BOUND_SLACK = 1e-9          # an optimal candidate longer than the paper's transfer by more is not the minimum
DIRECT_SECONDS = 300.0      # default wall-clock budget of the direct stage (``budget_s``)
LYAPUNOV_WEIGHTS = (1.0, 0.3)
HANDOVER_ITERATIONS = 60    # multiple shooting from the direct solution
MINIMUM, LOCAL_MINIMUM, STATIONARY, PAPER = "minimum", "local minimum", "stationary", "paper condition"
RESOLVE_BELOW = 1e-4        # a direct tf this close (relative) but not within RESOLVE_ABOVE is re-solved on a refined mesh
RESOLVE_ABOVE = 0.1 * AGREEMENT     # (equal within AGREEMENT only where the direct tf's own error is well below it)
CACHE_SIZE = 32             # direct minima kept per process (both formulations of a target share one)
_minima: dict = {}


@dataclass
class Candidate:
    result: NewtonResult
    case: CartesianCase
    stage: str

    @property
    def tf(self) -> float:
        return float(self.result.P[-1]) * self.case.tf_scale


def _least(candidates, formulation):
    done = [c for c in candidates if c.result.converged and c.case.formulation == formulation]
    return min(done, key=lambda c: c.tf) if done else None


def _append(rows, more, prefix):
    for row in more:
        rows.append(dict(row, stage=f"{prefix}{row['stage']}"))


def arbitrate(case: CartesianCase, req, first: NewtonResult, rows: list, solve):
    """(result, case, stage, extremal, direct_check) for the request (module doc); ``rows`` (the
    homotopy's) get every further iterate. ``solve``: the solve driver (coplanar starts)."""
    deadline = time.monotonic() + (req.budget_s if req.budget_s is not None else DIRECT_SECONDS)
    formulation = case.formulation
    candidates = [Candidate(first, case, "homotopy")] if first.converged else []
    other_name = "paper" if formulation == "optimal" else "optimal"
    other_case = CartesianCase(req.replace(formulation=other_name))
    paper_tf, other = None, None
    if formulation == "optimal" or not first.converged or req.certify:
        with progress.stage(progress.FALLBACK, f"homotopy, {other_name} formulation"):
            other, more = inclination_homotopy(req.replace(formulation=other_name), solve, req.total_budget,
                                               other_case)
        _append(rows, more, f"{other_name} formulation: ")
    if other is not None and other.converged:
        paper_tf = float(other.P[-1]) if other_name == "paper" else None
        walk = to_optimal if formulation == "optimal" else to_paper
        walked, goal, more = walk(other_case, other.P, req, req.total_budget)
        rows += more
        if walked.converged:
            candidates.append(Candidate(walked, goal, f"transversality walk from the {other_name} extremal"))
    if formulation == "paper" and first.converged:
        paper_tf = float(first.P[-1])
    chosen = _least(candidates, formulation)
    longer = (formulation == "optimal" and chosen is not None and paper_tf is not None
              and chosen.tf > paper_tf * (1.0 + BOUND_SLACK))
    if req.fallback != "direct" or not (chosen is None or longer or req.certify):
        return _answer(chosen, first, case, STATIONARY if formulation == "optimal" else PAPER, None)
    minimum, info = direct_minimum(req, solve, deadline, rows)
    if minimum is not None:
        handed = handover(minimum, req, rows)
        if handed is not None and formulation == "paper":
            walked, goal, more = to_paper(handed.case, handed.result.P, req, req.total_budget)
            rows += more
            handed = Candidate(walked, goal, "direct method, walked to the paper formulation") \
                if walked.converged else None
        if handed is not None:
            candidates.append(handed)
    chosen = _least(candidates, formulation)
    check = direct_check(chosen, minimum, info, req, deadline, rows)
    if formulation == "paper":
        extremal = PAPER
    else:
        extremal = (MINIMUM if check.get("agreed") and check.get("from") == "independent start"
                    else LOCAL_MINIMUM if check.get("agreed") else STATIONARY)
    return _answer(chosen, first, case, extremal, check)


def _answer(chosen, first, case, extremal, check):
    if chosen is None:
        return first, case, "homotopy", STATIONARY, check
    return chosen.result, chosen.case, chosen.stage, extremal, check


# ---------------------------------------------------------------- the direct minimum

def _row(rows, row: dict) -> None:
    """One row of the direct stage, and its one progress report (the solution's iterations count rows,
    and an observer gets one report per counted row: orbit_transfer.progress)."""
    rows.append(row)
    with progress.stage(progress.FALLBACK, f"direct method: {row['stage'].removeprefix('direct ')}"):
        progress.iterate(row["residual_norm"], row["tf"])


def _record(rows, solution: DirectSolution, label: str):
    _row(rows, {"iteration": 0, "stage": f"direct {label}", "tf": float(solution.tf), "unknowns": [],
                "residual_norm": float(solution.constraint_violation), "scale": None,
                "ipopt_iterations": int(solution.iterations), "ipopt_status": solution.status,
                "seconds": float(solution.seconds)})


def coplanar_start(req, solve, rows: list | None = None):
    """The coplanar optimum (circular target of the request's radius) the walk starts from; its own
    iterates are not the 3D solve's (muted), it is one row of ``rows``."""
    with progress.stage(progress.FALLBACK, "direct method: the coplanar start", mute=True):
        planar = solve(req.replace(inclination_deg=0.0, dimension="2d", initial_guess=None, radial_velocity=0.0,
                                   tangential_velocity=0.0, fallback=True, certify=False))
    if rows is not None:
        _row(rows, {"iteration": 0, "stage": f"direct coplanar start ({planar.iterations} iterations of its own)",
                    "tf": float(planar.tf), "unknowns": [], "residual_norm": float(planar.residual_norm),
                    "scale": None})
    return planar


def _tf_max(req) -> float:
    return -1.0 / req.mdot if req.mdot < 0.0 else math.inf


def _target_key(req) -> tuple:
    return tuple(float(getattr(req, name)) for name in ("radius", "thrust", "mdot", "inclination_deg", "raan_deg",
                                                        "radial_velocity", "tangential_velocity"))


def direct_minimum(req, solve, deadline: float, rows: list):
    """(the least direct minimum found, info): the walk from the coplanar optimum, then the Lyapunov
    starts (each solved, then refined on the finer mesh), within ``deadline``. The problem is the same
    for both formulations: the last CACHE_SIZE minima of this process are kept (a hit is one row)."""
    key = _target_key(req)
    if key in _minima:
        minimum, info = _minima[key]
        _row(rows, {"iteration": 0, "stage": "direct minimum (this process solved it already)",
                    "tf": minimum.tf if minimum else math.nan, "unknowns": [], "residual_norm": math.nan,
                    "scale": None})
        return minimum, dict(info, cached=True)
    minimum, info = _direct_minimum(req, solve, deadline, rows)
    _remember(req, minimum, info)
    return minimum, info


def _remember(req, minimum, info):
    if minimum is not None:
        _minima.pop(_target_key(req), None)
        while len(_minima) >= CACHE_SIZE:
            _minima.pop(next(iter(_minima)))
        _minima[_target_key(req)] = (minimum, info)


def _direct_minimum(req, solve, deadline: float, rows: list):
    info = {"ipopt_iterations": 0, "seconds": 0.0, "starts": []}
    t0 = time.perf_counter()
    found: list[DirectSolution] = []
    planar = coplanar_start(req, solve, rows)
    if planar.converged:
        walked = direct_walk.walk(req, direct_walk.coplanar_guess(planar), deadline)
        for s, ok, iterations, tf, seconds in walked.steps:
            _row(rows, {"iteration": 0, "stage": f"direct walk s = {s:.4g}", "tf": tf, "unknowns": [],
                        "residual_norm": math.nan, "scale": None, "ipopt_iterations": iterations,
                        "ipopt_success": ok, "seconds": seconds})
        info["ipopt_iterations"] += walked.ipopt_iterations
        info["starts"].append({"start": "coplanar optimum", "message": walked.message,
                               "tf": walked.solution.tf if walked.solution else None,
                               "discretization_error": walked.discretization_error})
        if walked.solution is not None:
            found.append(walked.solution)
    tf_max = _tf_max(req)
    for weight in LYAPUNOV_WEIGHTS if not found else ():
        if time.monotonic() > deadline:
            break
        guess = lyapunov_guess(req, weight)
        if guess is None:
            info["starts"].append({"start": f"Lyapunov w = {weight:g}", "message": "the feedback law stalled"})
            continue
        transcription = Transcription("3d", req.thrust, req.mdot, direct_guess.guess_mesh(guess, "3d"), tf_max)
        coarse = transcription.solve(direct_walk.Target(req).parameters(1.0), guess,
                                     max_iter=direct_walk.FINE_ITER)
        _record(rows, coarse, f"from {guess.source}")
        info["ipopt_iterations"] += coarse.iterations
        near = coarse.success or coarse.constraint_violation < direct_walk.NEAR
        fine = direct_walk.refine(req, coarse, tf_max) if near and time.monotonic() < deadline else None
        if fine is not None:
            _record(rows, fine, "finer mesh")
            info["ipopt_iterations"] += fine.iterations
            found.append(fine)
        info["starts"].append({"start": guess.source, "tf": fine.tf if fine else None,
                               "message": fine.status if fine else coarse.status,
                               "discretization_error": abs(fine.tf - coarse.tf) / fine.tf if fine else None})
    info["seconds"] = time.perf_counter() - t0
    return (min(found, key=lambda d: d.tf) if found else None), info


def handover(solution: DirectSolution, req, rows: list) -> Candidate | None:
    """Multiple shooting on the optimal formulation from the direct solution's states and costates,
    then the single-shooting polish; None if it does not converge."""
    case = CartesianCase(req.replace(formulation="optimal"))
    try:
        X = direct_guess.shooting_unknowns(solution, case, SEGMENTS)
        ms = MultipleShooting(case.problem(), SEGMENTS)
        F, J = ms.evaluate(X)
    except ShotFailed:
        return None
    with progress.stage(progress.FALLBACK, "multiple shooting from the direct solution", case.tf_scale):
        result = _affine_damped(ms, X, F, J, 1e-9, HANDOVER_ITERATIONS, case.tf_max(), None)
    rows += history_rows(case, result, "multiple shooting from the direct solution", 0)
    if not result.converged:
        return None
    with progress.stage(progress.POLISH, "single-shooting-polish", case.tf_scale, skip_first=True):
        polish = limited_newton(case.problem(), result.P, tol=req.tol, tf_max=case.tf_max(), max_iterations=10)
    rows += history_rows(case, polish, "single-shooting-polish", 0)[1:]
    polish.message = f"multiple shooting from the direct solution ({result.iterations} iterates); {polish.message}"
    return Candidate(polish, case, "direct method") if polish.converged else None


def direct_check(chosen: Candidate | None, minimum: DirectSolution | None, info: dict, req, deadline, rows) -> dict:
    """The check of module doc, as a dict (``agreed``, ``tf_direct``, ``relative_difference``, ...)."""
    check = {"ran": True, "agreed": False, "tf_direct": minimum.tf if minimum else None, **info}
    if chosen is None or minimum is None:
        check["message"] = "no converged extremal" if chosen is None else "the direct method found no minimum"
        if chosen is not None and time.monotonic() < deadline:
            _local(check, chosen, req, deadline, rows)
        return check
    relative = (chosen.tf - minimum.tf) / minimum.tf
    paper = chosen.case.formulation == "paper"
    if RESOLVE_ABOVE < abs(relative) <= RESOLVE_BELOW and (relative < 0.0 or not paper) \
            and time.monotonic() < deadline:
        minimum, check["discretization_error"] = direct_walk.resolve(req, minimum, _tf_max(req), deadline)
        _record(rows, minimum, "the direct minimum on a refined mesh")
        _remember(req, minimum, info)
        relative = (chosen.tf - minimum.tf) / minimum.tf
        check["tf_direct"] = minimum.tf
    check.update(relative_difference=relative, **{"from": "independent start"})
    if paper:
        check["agreed"] = relative >= -AGREEMENT
        check["message"] = "the paper's transfer is not shorter than the direct minimum" if check["agreed"] \
            else "the paper's transfer is shorter than the direct minimum (the NLP missed it)"
        return check
    if abs(relative) <= AGREEMENT:
        check.update(agreed=True, message="tf equal to the direct minimum")
    elif relative < 0.0 and time.monotonic() < deadline:
        _local(check, chosen, req, deadline, rows)
    else:
        check["message"] = "the direct minimum is shorter and the indirect method did not converge there"
    return check


def _local(check, chosen: Candidate, req, deadline: float, rows):
    """The direct method started on the extremal's own trajectory (its fine mesh): a local minimum of
    the NLP at the same tf."""
    traj = chosen.case.trajectory(chosen.result.P, 400)
    guess = direct_guess.from_trajectory(traj, "3d", "the extremal's own transfer")
    mesh = direct_guess.guess_mesh(guess, "3d", per_rev=direct_walk.FINE_PER_REV, min_segments=32,
                                   degree=direct_walk.FINE_DEGREE)
    local = Transcription("3d", req.thrust, req.mdot, mesh, _tf_max(req)).solve(
        direct_walk.Target(req).parameters(1.0), guess, max_iter=direct_walk.FINE_ITER)
    _record(rows, local, "from the extremal's own transfer")
    relative = (chosen.tf - local.tf) / local.tf if local.success else math.nan
    if RESOLVE_ABOVE < abs(relative) <= RESOLVE_BELOW and time.monotonic() < deadline:
        local, check["discretization_error_local"] = direct_walk.resolve(req, local, _tf_max(req), deadline)
        _record(rows, local, "the extremal's own transfer on a refined mesh")
        relative = (chosen.tf - local.tf) / local.tf
    check.update({"from": "the extremal's own transfer", "tf_direct_local": local.tf if local.success else None,
                  "relative_difference_local": relative, "agreed": bool(abs(relative) <= AGREEMENT)})
    check["message"] = ("a local minimum of the direct transcription at the same tf (the independent start "
                        "found a longer one or none)" if check["agreed"] else
                        f"the direct method from the extremal's own transfer: {local.status}, tf {local.tf:.9g}")
