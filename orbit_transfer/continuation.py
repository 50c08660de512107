"""Continuation: walk a scalar parameter of the problem from an easy case to the requested one, each
step warm-started from the last solution (ours, a fallback when shooting from the models fails).

* :func:`thrust_continuation` (2D): in x = log T from S = 6 (eq. 9: T = (R - 1) / 36, elliptic region),
  with a secant predictor;
* :func:`inclination_continuation` (3D): from the coplanar 2D solution in s in [0, 1], inclination
  s i and final velocity (s u_f, v_circ + s (v_f - v_circ)), by multiple-shooting steps unless the
  request asks for the paper's single shooting.

Canonical units (mu = 1, r0 = 1 DU, m0 = 1); thrust T in DU/TU^2 at m0, inclination in degrees.
"""
from __future__ import annotations

import math

from .cases import CartesianCase, PolarCase
from .shooting import Iterate, NewtonResult
from .stages import CONTINUATION_TOL, history_rows, multiple_then_polish, newton
from .transfer import TransferRequest


def walk(make_case, p_start, p_end, P_start, req, stage, first_step, extrapolate=None,
         max_steps: int = 200, multiple: bool = False, budget: int | None = None):
    """Walk the scalar parameter from p_start to p_end, warm-starting Newton from the last solution
    (``multiple``: multiple shooting + polish, which takes far longer steps in inclination).
    The step grows by 1.5x after an easy step (<= 6 iterates; 10 for multiple shooting) and halves
    after a failure. Intermediate solves stop at CONTINUATION_TOL, the last one at req.tol. ``budget``:
    the walk ends (not converged) once its steps have taken that many iterates."""
    easy = 10 if multiple else 6
    rows, P, p_done, previous = [], P_start, p_start, None
    step = first_step
    direction = 1.0 if p_end > p_start else -1.0
    result = None
    for _ in range(max_steps):
        cap = 30 if budget is None else min(30, budget - len(rows))
        if cap < 1:
            break
        p_next = p_done + direction * min(abs(step), abs(p_end - p_done))
        last = abs(p_next - p_end) <= 1e-12 * max(1.0, abs(p_end))
        case = make_case(p_end if last else p_next)
        P_guess = extrapolate(P, previous, p_done, p_next) if extrapolate else P
        tol = req.tol if last else CONTINUATION_TOL
        if multiple:
            result, more = multiple_then_polish(case, P_guess, req.replace(tol=tol), max_iterations=cap)
            for row in more:
                row["stage"] = f"{stage} {p_next:.6g} ({row['stage']})"
            rows += more
        else:
            result = newton(case, P_guess, req, max_iterations=cap, tol=tol)
            rows += history_rows(case, result, f"{stage} {p_next:.6g}", 0)
        if result.converged:
            if last:
                return result, rows
            previous, P, p_done = (P, p_done), result.P, p_next
            if result.iterations <= easy:
                step *= 1.5
        else:
            step *= 0.5
            if abs(step) < 1e-6 * max(1.0, abs(p_end - p_start)):
                break
    if result is None:          # the budget was spent before the first step
        result = NewtonResult(P, False, [Iterate(P, math.inf)], f"{stage}: budget spent before the first step")
    return result, rows


def thrust_continuation(case: PolarCase, req: TransferRequest, budget: int | None = None):
    """Continuation in log(thrust) from an easy case (S = 6, elliptic region) to the requested T, in at
    most ``budget`` iterates."""
    R, T = case.radius, case.thrust.thrust
    T_easy = (R - 1.0) / 6.0 ** 2
    easy = PolarCase(req.replace(thrust=T_easy))
    P_easy, _ = easy.guess_from_model()
    budget = req.total_budget if budget is None else budget
    first = newton(easy, P_easy, req, tol=CONTINUATION_TOL, max_iterations=min(req.max_iterations, budget))
    rows = history_rows(easy, first, f"thrust-continuation {T_easy:.6g}", 0)
    if not first.converged:
        return first, rows

    def extrapolate(P, previous, x_done, x_next):
        """Secant predictor in x = log T: costates linearly, tf in log (tf ~ 1/A to start with)."""
        P = P.copy()
        if previous is None:
            P[-1] *= math.exp(x_done - x_next)
            return P
        P_prev, x_prev = previous
        w = (x_next - x_done) / (x_done - x_prev)
        P[:-1] += w * (P[:-1] - P_prev[:-1])
        P[-1] *= math.exp(w * (math.log(P[-1]) - math.log(P_prev[-1])))
        return P

    result, more = walk(lambda x: PolarCase(req.replace(thrust=math.exp(x))), math.log(T_easy),
                        math.log(T), first.P, req, "thrust-continuation", first_step=math.log(1 / 0.7),
                        extrapolate=extrapolate, budget=budget - len(rows))
    return result, rows + more


def inclination_continuation(case: CartesianCase, req: TransferRequest, solve, budget: int | None = None):
    """Continuation from the coplanar 2D solution (``solve``: the solve driver, applied to the planar
    request) in inclination and final velocity, in at most ``budget`` iterates."""
    budget = req.total_budget if budget is None else budget
    planar_req = req.replace(inclination_deg=0.0, dimension="2d", initial_guess=None, radial_velocity=0.0,
                             tangential_velocity=0.0, max_iterations=min(req.max_iterations, budget),
                             budget=budget)
    planar = solve(planar_req)
    rows = list(planar.history)
    if not planar.converged or len(rows) >= budget:
        P = case.guess_from_named({**planar.costates, "tf": planar.tf})
        first = NewtonResult(P, False, [Iterate(P, planar.residual_norm)],
                             f"inclination continuation: the coplanar start did not converge ({planar.message})"
                             if not planar.converged else "inclination continuation: budget spent")
        return first, rows
    v_circ = math.sqrt(1.0 / case.radius)

    def case_at(s):
        return CartesianCase(req.replace(inclination_deg=s * req.inclination_deg,
                                         radial_velocity=s * case.u_f,
                                         tangential_velocity=v_circ + s * (case.v_f - v_circ)))
    P0 = case_at(0.0).guess_from_named({**planar.costates, "tf": planar.tf})
    multiple = req.method != "single"
    step_deg = 30.0 if multiple else 10.0
    result, more = walk(case_at, 0.0, 1.0, P0, req, "inclination-continuation",
                        first_step=min(1.0, step_deg / max(req.inclination_deg, 1e-9)), multiple=multiple,
                        budget=budget - len(rows))
    return result, rows + more
