"""Single shooting for the minimum-time transfer: propagation with variational equations and Newton's
method with the dynamic step limiter, eq. (18). Canonical units (mu = 1, r0 = 1, m0 = 1).

The unknown vector is P = (p, tf), where p are the free initial costates. The initial state/costate
vector is affine in p, z0 = base + B p, so the sensitivity matrix starts as Phi(0) = B and obeys
Phi' = (df/dz) Phi. The tf column of the Jacobian is exact: dz(tf)/dtf = f(z(tf), tf), plus the effect of
tf on the acceleration profile when the starting mass depends on tf (the reversed orbit-lowering problem).
"""
from __future__ import annotations

import contextlib
import math
import os
import warnings
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from scipy.integrate import ode

from . import progress
from .dynamics import Thrust

RTOL = 1e-12
ATOL = 1e-12
R_MIN = 0.02        # a trial shot that dives below this radius is abandoned (collision; stiff, slow)
MAX_STEPS = 1_000_000
# "compiled": shots through :mod:`.compiled` (numba) when the problem names its kernel and numba imports;
# "scipy": every shot through scipy's DOP853 with Python right-hand sides (the method before the
# compiled kernels; the bench runs both side by side). Same integrator and step control either way.
ENGINE = os.environ.get("GNC_TRANSFER_ENGINE", "compiled")
_compiled = None


def compiled_kernels():
    """The :mod:`.compiled` module when ENGINE is "compiled" and numba imports, else None (lazy: ~1 s)."""
    global _compiled
    if ENGINE != "compiled":
        return None
    if _compiled is None:
        try:
            from . import compiled as module
        except ImportError:     # numba missing: the scipy path (same results to integration accuracy)
            module = False
        _compiled = module
    return _compiled or None


@contextlib.contextmanager
def using_engine(name: str):
    """Run the block with ENGINE = ``name`` ("compiled" | "scipy"), in this process."""
    global ENGINE
    if name not in ("compiled", "scipy"):
        raise ValueError(f"engine: expected 'compiled' or 'scipy', got {name!r}")
    before, ENGINE = ENGINE, name
    try:
        yield
    finally:
        ENGINE = before


def propagate(problem: "ShootingProblem", thrust: Thrust, y0, t0: float, t1: float, cols: int,
              with_mass: bool = False, rtol: float | None = None, atol: float | None = None) -> np.ndarray:
    """y(t1) for y = [z, Phi (n x cols)] (cols = 0: the state/costate vector alone), by the compiled
    kernel of the problem when there is one, else through scipy (:func:`integrate`)."""
    rtol = problem.rtol if rtol is None else rtol
    atol = problem.atol if atol is None else atol
    kernels = compiled_kernels() if problem.kernel is not None else None
    if kernels is not None:
        par = np.array([thrust.thrust, thrust.m_start, thrust.mdot, float(cols), 1.0 if with_mass else 0.0])
        y, status, t, _ = kernels.dop853(problem.kernel, np.ascontiguousarray(y0, dtype=float), float(t0),
                                         float(t1), par, rtol, atol, R_MIN, MAX_STEPS)
        if status == kernels.COLLISION:
            raise ShotFailed(f"trajectory reached r < {R_MIN} at t = {t:.6g}")
        if status != kernels.OK or not np.all(np.isfinite(y)):
            raise ShotFailed(f"integration failed (DOP853 return code {status})")
        return y
    n = problem.base.size
    if cols:
        fun = augmented_rhs(problem, thrust, n, cols, with_mass)
    else:
        scalar = problem.scalar_state

        def fun(t, z):
            return problem.rhs(z.tolist() if scalar else z, thrust.acceleration(t))
    return integrate(fun, np.asarray(y0, dtype=float), t0, t1, rtol, atol, problem.scalar_state)


def integrate(fun, y0, t0: float, t1: float, rtol: float, atol: float, scalar_radius: bool) -> np.ndarray:
    """y(t1) of y' = fun(t, y) by DOP853: Hairer's Fortran code through ``scipy.integrate.ode``, the same
    method as ``solve_ivp(method="DOP853")`` with about half its cost per step on these small systems.

    y[0] is r (``scalar_radius``) or y[0:3] the position: a trajectory that comes within R_MIN of the
    centre is stopped after the step that got there (ShotFailed), as is any integration failure."""
    limit = R_MIN if scalar_radius else R_MIN * R_MIN
    too_close = []

    def solout(t, y):
        if (y[0] if scalar_radius else y[0] * y[0] + y[1] * y[1] + y[2] * y[2]) < limit:
            too_close.append(t)
            return -1
        return 0
    solver = ode(fun).set_integrator("dop853", rtol=rtol, atol=atol, nsteps=MAX_STEPS)
    solver.set_solout(solout)
    solver.set_initial_value(y0, t0)
    try:
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore")     # ode warns on failure; the return code says it below
            y = solver.integrate(t1)
    except (ZeroDivisionError, OverflowError, ValueError) as exc:
        raise ShotFailed(f"integration failed: {exc}") from None
    if too_close:
        raise ShotFailed(f"trajectory reached r < {R_MIN} at t = {too_close[0]:.6g}")
    if not solver.successful() or not np.all(np.isfinite(y)):
        raise ShotFailed(f"integration failed (DOP853 return code {solver.get_return_code()})")
    return np.asarray(y, dtype=float)


class ShotFailed(RuntimeError):
    """A trial shot could not be integrated (collision with the centre, non-finite values)."""


@dataclass
class ShootingProblem:
    """Everything a shot needs: dynamics, the affine map p -> z0, terminal conditions, extra equations.

    rhs(z, a) / jacobian(z, a) / thrust_direction(z): right-hand side, its z-Jacobian and d(rhs)/da.
    terminal(zf) -> residual vector (the final boundary conditions).
    extra(p) -> (values, jacobian rows in p) for conditions imposed on the unknown costates directly
    (e.g. the transversality condition of the optimal 3D formulation), or None.
    thrust_for(tf) -> Thrust for a given tf; dm_start_dtf is d(m_start)/d(tf) of that profile.
    """
    rhs: Callable
    jacobian: Callable
    thrust_direction: Callable
    base: np.ndarray
    directions: np.ndarray          # B, shape (n, k)
    terminal: Callable
    thrust_for: Callable
    dm_start_dtf: float = 0.0
    extra: Callable | None = None
    rtol: float = RTOL
    atol: float = ATOL
    scalar_state: bool = False      # rhs/jacobian take a list of floats (fast for the small 2D system)
    fused: Callable | None = None   # optional fused rhs + variational equations, see polar_variational
    kernel: int | None = None       # the compiled right-hand side of this system (:mod:`.compiled`)

    @property
    def n_costates(self) -> int:
        return self.directions.shape[1]

    def initial_state(self, p) -> np.ndarray:
        return self.base + self.directions @ np.asarray(p, dtype=float)


def augmented_rhs(problem: ShootingProblem, thrust: Thrust, n: int, cols: int, with_mass: bool = False):
    """y = [z, Phi row-major (n x cols)]; with_mass: the last column is psi = dz/d(m_start), forced by
    (d rhs/da)(da/dm_start) with da/dm_start = -a/m."""
    rhs, jacobian, direction = problem.rhs, problem.jacobian, problem.thrust_direction
    thrust_T, m_start, mdot = thrust.thrust, thrust.m_start, thrust.mdot
    if problem.fused is not None:   # one call computes f and J Phi in plain floats
        fused = problem.fused

        def fused_fun(t, y):
            mass = m_start + mdot * t
            a = thrust_T / mass
            return fused(y.tolist(), a, cols, -a / mass if with_mass else 0.0)
        return fused_fun
    scalar = problem.scalar_state

    def fun(t, y):
        z = y[:n].tolist() if scalar else y[:n]
        mass = m_start + mdot * t
        a = thrust_T / mass
        out = np.empty_like(y)
        out[:n] = rhs(z, a)
        d_phi = jacobian(z, a) @ y[n:].reshape(n, cols)
        if with_mass:
            d_phi[:, -1] -= (a / mass) * direction(z)
        out[n:] = d_phi.ravel()
        return out
    return fun


@dataclass
class ShotResult:
    zf: np.ndarray
    residual: np.ndarray
    jacobian: np.ndarray


def shoot(problem: ShootingProblem, P) -> ShotResult:
    """Residual F(P) and its Jacobian dF/dP for P = (p, tf)."""
    P = np.asarray(P, dtype=float)
    p, tf = P[:-1], float(P[-1])
    if not (tf > 0.0 and math.isfinite(tf)):
        raise ShotFailed(f"non-positive flight time {tf}")
    thrust = problem.thrust_for(tf)
    if not (thrust.mass(tf) > 0.0 and thrust.m_start > 0.0):
        raise ShotFailed(f"mass exhausted before tf = {tf}")
    z0 = problem.initial_state(p)
    n, k = z0.size, problem.n_costates
    with_mass = problem.dm_start_dtf != 0.0
    cols = k + 1 if with_mass else k
    phi0 = np.hstack([problem.directions, np.zeros((n, 1))]) if with_mass else problem.directions
    y0 = np.concatenate([z0, phi0.ravel()])
    yf = propagate(problem, thrust, y0, 0.0, tf, cols, with_mass)
    zf = yf[:n]
    phi_all = yf[n:].reshape(n, cols)
    phi = phi_all[:, :k]
    dz_dtf = np.asarray(problem.rhs(zf, thrust.acceleration(tf)), dtype=float)
    if with_mass:
        dz_dtf = dz_dtf + phi_all[:, k] * problem.dm_start_dtf
    d_terminal = terminal_jacobian(problem.terminal, zf)
    residual = np.asarray(problem.terminal(zf), dtype=float)
    jac = np.hstack([d_terminal @ phi, (d_terminal @ dz_dtf)[:, None]])
    if problem.extra is not None:
        values, rows = problem.extra(p)
        residual = np.concatenate([residual, values])
        jac = np.vstack([jac, np.hstack([rows, np.zeros((rows.shape[0], 1))])])
    return ShotResult(zf, residual, jac)


def terminal_jacobian(terminal: Callable, zf: np.ndarray, step: float = 1e-6) -> np.ndarray:
    """Central differences of the (cheap, closed-form) terminal conditions; no integration involved."""
    cols = []
    for i in range(zf.size):
        dz = np.zeros_like(zf)
        dz[i] = step
        cols.append((np.asarray(terminal(zf + dz)) - np.asarray(terminal(zf - dz))) / (2.0 * step))
    return np.column_stack(cols)


# ---------------------------------------------------------------- Newton with the limiter (18)

@dataclass
class Iterate:
    """One point of the search history. ``scale`` is 1/(1 + |dP|) of eq. (18) for the step taken from it."""
    P: np.ndarray
    residual_norm: float
    step: np.ndarray | None = None
    scale: float | None = None
    rejected: bool = False      # a trial point that was evaluated (and counted) but not moved to


@dataclass
class NewtonResult:
    P: np.ndarray
    converged: bool
    history: list[Iterate] = field(default_factory=list)
    message: str = ""
    shot: ShotResult | None = None
    unknowns: np.ndarray | None = None      # multiple shooting: the whole X (p, tf, nodes) it ended on

    @property
    def iterations(self) -> int:
        """Iterates evaluated, counted as in the paper: the initial guess is iteration 1."""
        return len(self.history)


def limited_newton(problem: ShootingProblem, P0, *, tol: float = 1e-10, max_iterations: int = 50,
                   tf_max: float = math.inf, limiter: bool = True, noise_floor: float = 1e-7,
                   stall_window: int | None = None, step_search: bool = False,
                   callback: Callable | None = None) -> NewtonResult:
    """Newton's method with the dynamic step limiter P+ = P + dP / (1 + |dP|), eq. (18).

    The tf component is kept in (0, tf_max) (tf_max: mass burnout); a step whose shot cannot be
    integrated is halved. Stops when |F| <= tol (converged), when |F| <= noise_floor has stopped
    decreasing (converged to the integration noise of long shots), after ``max_iterations`` iterates, or
    (with ``stall_window``) when |F| has not dropped by 10% over that many iterates (stalled).

    ``step_search`` (a fallback, not the paper's method): when (18) scales the step down, also try
    2x, 4x, ... that scale along the same Newton direction (up to the full step) and keep the shot with
    the smallest |F|; it keeps (18)'s direction and safety but does not crawl when |dP| is dominated by
    a large tf correction.
    """
    P = np.asarray(P0, dtype=float).copy()
    history: list[Iterate] = []
    try:
        shot = shoot(problem, P)
    except ShotFailed as exc:
        progress.iterate(math.inf, P[-1])
        return NewtonResult(P, False, [Iterate(P.copy(), math.inf)], f"initial guess cannot be propagated: {exc}")
    while True:
        norm = float(np.linalg.norm(shot.residual))
        history.append(Iterate(P.copy(), norm))
        progress.iterate(norm, P[-1], history[-2].scale if len(history) > 1 else None)
        if callback is not None:
            callback(history[-1])
        if norm <= tol:
            return NewtonResult(P, True, history, f"converged, |F| = {norm:.2e}", shot)
        if norm <= noise_floor and len(history) > 1 and norm > 0.1 * history[-2].residual_norm:
            return NewtonResult(P, True, history, f"converged to the integration noise, |F| = {norm:.2e}", shot)
        if stall_window and len(history) > stall_window \
                and norm > 0.9 * history[-1 - stall_window].residual_norm:
            return NewtonResult(P, False, history, f"stalled: |F| = {norm:.2e} after {len(history)} iterates", shot)
        if len(history) >= max_iterations:
            return NewtonResult(P, False, history, f"iteration limit {max_iterations} reached, |F| = {norm:.2e}", shot)
        try:
            step = -np.linalg.solve(shot.jacobian, shot.residual)
        except np.linalg.LinAlgError:
            step = -np.linalg.lstsq(shot.jacobian, shot.residual, rcond=None)[0]
        scale = 1.0 / (1.0 + float(np.linalg.norm(step))) if limiter else 1.0     # (18)
        history[-1].step, history[-1].scale = step, scale
        trial, shot = _take_step(problem, P, step * scale, tf_max)
        if step_search and shot is not None:
            trial, shot = _search_along(problem, P, step, scale, tf_max, trial, shot)
        if shot is None:
            return NewtonResult(P, False, history, "no step could be propagated (shots fail along the Newton direction)")
        P = trial


def _search_along(problem, P, step, scale, tf_max, trial, shot):
    """Try scales 2s, 4s, ... (<= 1) along the Newton step while |F| keeps decreasing."""
    best_norm = float(np.linalg.norm(shot.residual))
    while scale < 1.0:
        scale = min(1.0, 2.0 * scale)
        candidate = P + step * scale
        if candidate[-1] <= 0.0 or candidate[-1] >= tf_max:
            break
        try:
            other = shoot(problem, candidate)
        except ShotFailed:
            break
        norm = float(np.linalg.norm(other.residual))
        if norm >= best_norm:
            break
        trial, shot, best_norm = candidate, other, norm
    return trial, shot


def _take_step(problem, P, step, tf_max, max_halvings: int = 30):
    """Apply a step, keeping tf in (0, tf_max) and halving it while the shot fails."""
    for _ in range(max_halvings):
        trial = P + step
        if trial[-1] <= 0.0:
            trial[-1] = 0.5 * P[-1]
        if trial[-1] >= tf_max:
            trial[-1] = 0.5 * (P[-1] + tf_max)
        try:
            return trial, shoot(problem, trial)
        except ShotFailed:
            step = 0.5 * step
    return P, None
