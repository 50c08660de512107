"""Algorithm 1 of the attitude paper: Penalized Trust Region sequential convex programming.

From the guess S^0 (eq. 70): discretize about the nominal (FOH, eqs. 41-49), write the discretization, the
trust-region centre and the problem's per-iteration data into the compiled convex subproblem, solve it,
and take its solution as the next nominal, until J_vc <= eps_vc and J_tr <= eps_tr (eq. 71) or N_max.
"""
from __future__ import annotations

import logging
import time

import numpy as np

from .problem import PTRProblem
from .settings import IterationRecord, PTRResult, PTRSettings
from .subproblem import ConvexSubproblem

log = logging.getLogger("adcs_planner.ptr")


def compile_problem(problem: PTRProblem, settings: PTRSettings) -> ConvexSubproblem:
    """The problem's convex subproblem with its sparsity pattern fixed (re-usable across solves of the
    same ``problem.structure_key()``)."""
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
        d = problem.discretize(x_ref, u_ref, tf_ref, settings)                    # eqs. 41-49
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
        J_vc = sub.virtual_control_penalty(z_hat)                                 # eq. 51
        J_tr = sub.trust_region_penalty(x, u, tf)                                 # eq. 52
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
