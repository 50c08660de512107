"""Multiple shooting for the same boundary-value problems as :mod:`.shooting` (canonical units).

Single shooting propagates the guessed initial costates over the whole flight; for long, many-revolution
transfers the final state is so sensitive to them that the linearization behind Newton's method only
holds in a tiny neighbourhood of the answer. Multiple shooting splits [0, tf] at the fixed fractions
tau_k = k / K of tf and adds the state/costate vector z_k at each interior node as unknowns, so each
segment is short and its linearization good over a much larger region:

    X = (p, tf, z_1, ..., z_{K-1}),   z_0 = base + B p (as in single shooting)
    F = (phi_0(z_0) - z_1, ..., phi_{K-2}(z_{K-2}) - z_{K-1}, terminal(phi_{K-1}(z_{K-1})))

where phi_k propagates segment k from t_k = tau_k tf to t_{k+1}. Each segment carries its own state
transition matrix Phi_k (variational equations); the tf column is exact because the segment end points
move with tf: d phi_k / d tf = Phi_k (-f(z_k, t_k)) tau_k + f(phi_k, t_{k+1}) tau_{k+1}.

The interior nodes start on the trajectory of the initial guess. Newton's step on X is eq. (18) applied to
its (p, tf) part, times a growth factor that doubles while the linear model predicts |F| well and shrinks
when it does not; a trial that raises |F| is rejected (and counted). Each iterate integrates the same
total flight as one single shot, with n x n instead of n x k sensitivities. The converged (p, tf) is
handed back to single shooting for the final polish, so the reported solution is the ordinary
single-shooting one.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from . import progress
from .shooting import Iterate, NewtonResult, ShootingProblem, ShotFailed, propagate, terminal_jacobian


MIN_GROWTH = 1.0 / 8.0

@dataclass
class _Layout:
    n: int          # size of z
    k: int          # free initial costates
    segments: int   # K

    @property
    def size(self) -> int:
        return self.k + 1 + self.n * (self.segments - 1)

    def split(self, X):
        p, tf = X[:self.k], float(X[self.k])
        nodes = X[self.k + 1:].reshape(self.segments - 1, self.n)
        return p, tf, nodes


def _propagate(problem, thrust, z, t0, t1, n):
    """End of one segment and its state transition matrix."""
    yf = propagate(problem, thrust, np.concatenate([z, np.eye(n).ravel()]), t0, t1, n)
    return yf[:n], yf[n:].reshape(n, n)


class MultipleShooting:
    """Residual and Jacobian of the multiple-shooting system of a :class:`ShootingProblem`.

    Only for problems whose thrust profile does not depend on tf (``dm_start_dtf == 0``): not the
    reversed orbit-lowering problem. ``extra`` equations (conditions on p) are appended as they are.
    """

    def __init__(self, problem: ShootingProblem, segments: int):
        if problem.dm_start_dtf != 0.0:
            raise ValueError("multiple shooting: thrust profiles that depend on tf are not supported")
        if segments < 2:
            raise ValueError(f"segments: need at least 2, got {segments}")
        self.problem = problem
        self.layout = _Layout(problem.base.size, problem.n_costates, segments)
        self.tau = np.linspace(0.0, 1.0, segments + 1)

    def initial_unknowns(self, P) -> np.ndarray:
        """X from a single-shooting point P = (p, tf): interior nodes on the trajectory of P.

        Raises ShotFailed if that trajectory cannot be integrated to tf."""
        P = np.asarray(P, dtype=float)
        p, tf = P[:-1], float(P[-1])
        prob = self.problem
        thrust = prob.thrust_for(tf)
        z, times, nodes = prob.initial_state(p), self.tau * tf, []
        for t0, t1 in zip(times[:-2], times[1:-1]):
            z = propagate(prob, thrust, z, t0, t1, 0, rtol=1e-10, atol=1e-10)
            nodes.append(z)
        propagate(prob, thrust, z, times[-2], tf, 0, rtol=1e-10, atol=1e-10)    # the guess must reach tf
        return np.concatenate([P, np.ravel(nodes)])

    def evaluate(self, X):
        """(F, dF/dX) at X."""
        lay, prob = self.layout, self.problem
        p, tf, nodes = lay.split(np.asarray(X, dtype=float))
        if not (tf > 0.0 and math.isfinite(tf)):
            raise ShotFailed(f"non-positive flight time {tf}")
        thrust = prob.thrust_for(tf)
        if not thrust.mass(tf) > 0.0:
            raise ShotFailed(f"mass exhausted before tf = {tf}")
        n, k, K = lay.n, lay.k, lay.segments
        starts = [prob.initial_state(p)] + list(nodes)
        F = np.zeros(lay.size)
        J = np.zeros((lay.size, lay.size))
        tf_col = k
        for seg in range(K):
            t0, t1 = self.tau[seg] * tf, self.tau[seg + 1] * tf
            z_start = starts[seg]
            z_end, stm = _propagate(prob, thrust, z_start, t0, t1, n)
            f0 = np.asarray(prob.rhs(z_start.tolist() if prob.scalar_state else z_start,
                                     thrust.acceleration(t0)), dtype=float)
            f1 = np.asarray(prob.rhs(z_end.tolist() if prob.scalar_state else z_end,
                                     thrust.acceleration(t1)), dtype=float)
            d_tf = -stm @ f0 * self.tau[seg] + f1 * self.tau[seg + 1]
            # d z_end / d (unknowns that set z_start)
            if seg == 0:
                d_start = (stm @ prob.directions, slice(0, k))
            else:
                col0 = k + 1 + (seg - 1) * n
                d_start = (stm, slice(col0, col0 + n))
            if seg < K - 1:
                rows = slice(seg * n, (seg + 1) * n)
                F[rows] = z_end - nodes[seg]
                J[rows, d_start[1]] = d_start[0]
                J[rows, tf_col] = d_tf
                col_next = k + 1 + seg * n
                J[rows, col_next:col_next + n] = -np.eye(n)
            else:
                dg = terminal_jacobian(prob.terminal, z_end)
                rows = slice((K - 1) * n, (K - 1) * n + dg.shape[0])
                F[rows] = prob.terminal(z_end)
                J[rows, d_start[1]] = dg @ d_start[0]
                J[rows, tf_col] = dg @ d_tf
        if prob.extra is not None:          # conditions on the initial costates themselves
            values, extra_rows = prob.extra(p)
            F[rows.stop:] = values
            J[rows.stop:, :k] = extra_rows
        self.last = (np.asarray(X, dtype=float).copy(), F, J, z_end)    # for continuation: the tangent
        return F, J


def multiple_shooting_newton(problem: ShootingProblem, P0, *, segments: int, tol: float = 1e-10,
                             max_iterations: int = 30, tf_max: float = math.inf, callback=None,
                             damping: str = "affine") -> NewtonResult:
    """Newton on the multiple-shooting system from the single-shooting guess P0 = (p, tf).

    ``damping``: ``affine`` (default), the affine-covariant damping of :func:`_affine_damped`, restarted
    from P0 with ``growth`` when its damping factor collapses (within the same iterate budget); ``growth``:
    (18) on (p, tf) times a growth factor (:func:`_growth_damped`). The history holds the (p, tf) part of
    each iterate and |F| of the whole system; the result's P is the (p, tf) part. Convergence here means
    the node defects and final conditions are all <= tol.
    """
    if damping not in ("affine", "growth"):
        raise ValueError(f"damping: expected 'affine' or 'growth', got {damping!r}")
    ms = MultipleShooting(problem, segments)
    try:
        X = ms.initial_unknowns(P0)
        F, J = ms.evaluate(X)
    except ShotFailed as exc:
        P0 = np.asarray(P0, dtype=float)
        return NewtonResult(P0.copy(), False, [Iterate(P0.copy(), math.inf)],
                            f"multiple shooting: initial guess cannot be propagated: {exc}")
    args = (ms, X, F, J, tol, max_iterations, tf_max, callback)
    if damping == "growth":
        return _growth_damped(*args)
    result = _affine_damped(*args)
    left = max_iterations - result.iterations
    if result.converged or not result.message.endswith(COLLAPSED) or left < 1:
        return result
    again = _growth_damped(ms, X, F, J, tol, left, tf_max, callback)
    again.history = result.history + again.history      # the restart's first iterate is P0 again: counted
    again.message = f"{again.message} (restarted with the growth damping after {result.iterations} iterates)"
    return again


def _trial(ms: MultipleShooting, X, step, tf_max):
    """X + step with tf kept in (0, tf_max), halving the step while a segment cannot be integrated.
    Returns (trial, F, J, step taken) or None."""
    k = ms.layout.k
    for _ in range(30):
        trial = X + step
        if trial[k] <= 0.0:
            trial[k] = 0.5 * X[k]
        if trial[k] >= tf_max:
            trial[k] = 0.5 * (X[k] + tf_max)
        try:
            F_trial, J_trial = ms.evaluate(trial)
            return trial, F_trial, J_trial, step
        except ShotFailed:
            step = 0.5 * step
    return None


def _stop(X, k, history, norm, tol, max_iterations):
    """The NewtonResult when the search ends at X (converged or at the iterate limit), else None."""
    if norm <= tol:
        return NewtonResult(X[:k + 1].copy(), True, history, f"multiple shooting converged, |F| = {norm:.2e}",
                            unknowns=X.copy())
    if len(history) >= max_iterations:
        return NewtonResult(X[:k + 1].copy(), False, history,
                            f"multiple shooting: iteration limit {max_iterations} reached, |F| = {norm:.2e}",
                            unknowns=X.copy())
    return None


LAMBDA_MIN = 1e-3       # affine damping: below this damping factor the search has collapsed
LAMBDA_GROWTH = 4.0     # ... and its predicted factor grows at most this much from one step to the next
COLLAPSED = "damping collapsed"


def _affine_damped(ms, X, F, J, tol, max_iterations, tf_max, callback, first_factor=None) -> NewtonResult:
    """Affine-covariant damped Newton (Deuflhard's NLEQ-ERR strategy) in the weighted norm
    |x|_w = |x / max(|X|, 1)|: the first damping factor is (18)'s on (p, tf); later ones are predicted
    from the contraction of the previous step, lambda = min(1, mu, 4 lambda_prev),
    mu = |dx_prev| |dxbar| / (|dxbar - dx| |dx|) lambda_prev with dxbar = -J_prev^-1 F. A trial is kept
    when its simplified Newton correction -J^-1 F(trial) is shorter than dx (theta < 1) or |F| fell by
    10 %; otherwise it is counted as rejected and retried with min(mu', lambda / 2),
    mu' = |dx| lambda^2 / (2 |dxbar - (1 - lambda) dx|). ``first_factor`` replaces (18) for the first step
    (a continuation step starts next to its answer)."""
    k = ms.layout.k
    norm = float(np.linalg.norm(F))
    current = Iterate(X[:k + 1].copy(), norm)
    history = [current]
    previous = None                      # (dx, lambda, LU) of the step that led here
    while True:
        progress.iterate(norm, X[k], previous[1] if previous is not None else None)
        if callback is not None:
            callback(history[-1])
        done = _stop(X, k, history, norm, tol, max_iterations)
        if done is not None:
            return done
        weight = np.maximum(np.abs(X), 1.0)
        try:
            lu = scipy.linalg.lu_factor(J, check_finite=False)
        except (ValueError, np.linalg.LinAlgError):
            return NewtonResult(X[:k + 1].copy(), False, history, f"multiple shooting: singular Jacobian; {COLLAPSED}")
        dx = -scipy.linalg.lu_solve(lu, F)
        n_dx = float(np.linalg.norm(dx / weight))
        if previous is None:
            lam = first_factor or 1.0 / (1.0 + float(np.linalg.norm(dx[:k + 1])))          # (18)
        else:
            dx_prev, lam_prev, lu_prev = previous
            dxbar = -scipy.linalg.lu_solve(lu_prev, F)
            denominator = float(np.linalg.norm((dxbar - dx) / weight)) * n_dx
            mu = (float(np.linalg.norm(dx_prev / weight)) * float(np.linalg.norm(dxbar / weight)) / denominator
                  * lam_prev) if denominator > 0.0 else 1.0
            lam = min(1.0, mu, LAMBDA_GROWTH * lam_prev)
        while True:
            if lam < LAMBDA_MIN:
                return NewtonResult(X[:k + 1].copy(), False, history, f"multiple shooting: {COLLAPSED}")
            taken = _trial(ms, X, lam * dx, tf_max)
            if taken is None:
                return NewtonResult(X[:k + 1].copy(), False, history, "multiple shooting: no step could be propagated")
            trial, F_trial, J_trial, step = taken
            lam = float(np.linalg.norm(step)) / float(np.linalg.norm(dx))    # halved if shots failed
            trial_norm = float(np.linalg.norm(F_trial))
            dxbar = -scipy.linalg.lu_solve(lu, F_trial)
            theta = float(np.linalg.norm(dxbar / weight)) / n_dx
            if theta < 1.0 or trial_norm < 0.9 * norm or trial_norm <= tol:
                break
            history.append(Iterate(trial[:k + 1].copy(), trial_norm, rejected=True))
            progress.iterate(trial_norm, trial[k], lam, rejected=True)
            if len(history) >= max_iterations:
                return NewtonResult(X[:k + 1].copy(), False, history,
                                    f"multiple shooting: iteration limit {max_iterations} reached, |F| = {norm:.2e}")
            mu_trial = 0.5 * n_dx * lam * lam / max(float(np.linalg.norm((dxbar - (1.0 - lam) * dx) / weight)), 1e-300)
            lam = min(mu_trial, 0.5 * lam)
        current.step, current.scale = step[:k + 1], lam
        previous = (dx, lam, lu)
        X, F, J, norm = trial, F_trial, J_trial, trial_norm
        current = Iterate(X[:k + 1].copy(), norm)
        history.append(current)


def _growth_damped(ms, X, F, J, tol, max_iterations, tf_max, callback) -> NewtonResult:
    """(18) applied to the (p, tf) part of the step, times a growth factor g: g doubles when the linear
    model's prediction |F| -> (1 - s)|F| holds (agreement >= 0.75), drops 4x below 0.25, and a trial with
    |F| up is rejected (counted) with g halved, down to MIN_GROWTH."""
    k = ms.layout.k
    growth = 1.0
    norm = float(np.linalg.norm(F))
    current = Iterate(X[:k + 1].copy(), norm)       # the point the search stands on (never a rejected trial)
    history = [current]
    factor = None                                   # the scale of the step that led here
    while True:
        progress.iterate(norm, X[k], factor)
        if callback is not None:
            callback(history[-1])
        done = _stop(X, k, history, norm, tol, max_iterations)
        if done is not None:
            return done
        try:
            step = -np.linalg.solve(J, F)
        except np.linalg.LinAlgError:
            step = -np.linalg.lstsq(J, F, rcond=None)[0]
        scale = min(1.0, growth / (1.0 + float(np.linalg.norm(step[:k + 1]))))   # (18) on (p, tf), x growth
        taken = _trial(ms, X, step * scale, tf_max)
        if taken is None:
            return NewtonResult(X[:k + 1].copy(), False, history, "multiple shooting: no step could be propagated")
        trial, F_trial, J_trial, step = taken
        trial_norm = float(np.linalg.norm(F_trial))
        current.step, current.scale = step[:k + 1], scale
        # the linear model predicts |F| -> (1 - scale) |F|: where it holds, let the step grow beyond
        # (18); where a step made |F| worse, retry from the same point with half of (18)'s step (at most)
        agreement = (norm - trial_norm) / (scale * norm)
        if agreement < 0.0 and growth > MIN_GROWTH:
            growth = min(growth, 1.0) * 0.5
            history.append(Iterate(trial[:k + 1].copy(), trial_norm, rejected=True))
            progress.iterate(trial_norm, trial[k], scale, rejected=True)
            continue
        if agreement >= 0.75:
            growth *= 2.0
        elif agreement < 0.25:
            growth = max(min(growth, 1.0), growth / 4.0)
        X, F, J, norm, factor = trial, F_trial, J_trial, trial_norm, scale
        current = Iterate(X[:k + 1].copy(), norm)
        history.append(current)
