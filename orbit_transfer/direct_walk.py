"""The direct method from nothing but the coplanar optimum: a walk of the collocation NLP (:mod:`.direct`)
in the target, then the hand-over to the indirect method (multiple shooting from the direct solution's
states and costates). Canonical units (mu = 1, r0 = 1 DU, m0 = 1), angles in degrees at the request.

The walk moves the target as the indirect homotopy does (:class:`.homotopy.Scaling`): inclination s i,
final velocity (s u_f, v_circ + s (v_f - v_circ)), s from 0 (the coplanar circle, whose optimum the 2D
solve gives) to 1. Each step starts IPOPT warm (the previous unknowns and multipliers) from the previous
solution turned about the target's line of nodes by the step's inclination (the turn grows along the
transfer with the integral of r: plane changes are cheap far out); the first step tries the whole way.
A step that IPOPT does not finish within STEP_ITER iterations is halved; one finished within EASY
iterations doubles the next. The NLP's minimum at s = 1 is then re-solved on a finer mesh
(FINE_PER_REV segments a revolution, degree FINE_DEGREE; its tf difference estimates the discretization
error) and handed to multiple shooting; :func:`resolve` refines the mesh where its error is large until
tf settles (:mod:`.mesh_refinement`; the direct check's comparisons to 1e-6).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from . import direct_guess, mesh_refinement, problems
from .direct import DirectGuess, DirectSolution, Transcription, target_parameters
from .trajectory import Trajectory

STEP_ITER = 80          # IPOPT iterations of one step before it is halved
EASY = 25               # ... and at most this many double the next step
MIN_STEP_DEG = 0.5      # the walk gives up below this step
FINE_PER_REV = 24       # segments per revolution of the final, finer mesh (the walk's: direct.SEGMENTS_PER_REV) ...
FINE_DEGREE = 8         # ... and its Radau degree
FINE_ITER = 300         # IPOPT iterations of the fine solve
NEAR = 1e-2             # a coarse solve that stopped within this constraint violation still seeds the fine one


@dataclass
class WalkResult:
    """The direct minimum (None if the walk did not reach s = 1), the coarse one, and the steps taken."""
    solution: DirectSolution | None
    coarse: DirectSolution | None
    steps: list = field(default_factory=list)       # (s, success, IPOPT iterations, tf, seconds)
    message: str = ""
    ipopt_iterations: int = 0
    seconds: float = 0.0

    @property
    def discretization_error(self) -> float:
        """|tf(fine mesh) - tf(walk's mesh)| / tf: an upper estimate of the fine solution's error."""
        if self.solution is None or self.coarse is None:
            return math.nan
        return abs(self.solution.tf - self.coarse.tf) / self.solution.tf


class Target:
    """The walk's target at s (see module doc), as the 3D NLP's parameters."""

    def __init__(self, req):
        self.req = req
        self.v_circ = math.sqrt(1.0 / req.radius)
        self.v_f = req.tangential_velocity or self.v_circ

    def parameters(self, s: float) -> np.ndarray:
        req = self.req
        normal = problems.orbit_normal(math.radians(s * req.inclination_deg), math.radians(req.raan_deg))
        return target_parameters("3d", req.radius, s * req.radial_velocity,
                                 self.v_circ + s * (self.v_f - self.v_circ), normal)


def turned(solution: DirectSolution, inclination: float, raan: float) -> DirectGuess:
    """The 3D direct solution turned about the line of nodes by ``inclination`` [rad] times the fraction
    of the integral of r over the transfer (0 at t = 0, 1 at tf): a predictor for the next target."""
    pos, vel, thrust = solution.x[0:3].T, solution.x[3:6].T, solution.u.T
    traj = Trajectory(solution.t, pos, vel, thrust, np.ones_like(solution.t), np.zeros((len(pos), 0)), (), {})
    return direct_guess.turned_into_plane(traj, inclination, raan)


def _warm(transcription: Transcription, guess: DirectGuess, previous: DirectSolution) -> DirectSolution:
    """A warm start: the guess's unknowns with the previous solution's multipliers."""
    w = transcription.unknowns_from_guess(guess)
    return DirectSolution(True, "predicted", guess.tf, previous.tau, previous.x, previous.u, previous.lambda_nodes,
                          0, 0.0, previous.mesh, previous.dimension, guess.source,
                          info={"w": w, "lam_g": previous.info["lam_g"], "lam_x": previous.info["lam_x"]})


def coplanar_guess(planar) -> DirectGuess:
    """The coplanar optimum (a converged 2D TransferSolution) as a 3D NLP start, densely sampled."""
    rough = planar.trajectory(200)
    revolutions = direct_guess.swept_angle(rough)[-1] / (2.0 * math.pi)
    traj = planar.trajectory(int(200 + 200 * revolutions))
    return direct_guess.from_trajectory(traj, "3d", "coplanar optimum")


def walk(req, start: DirectGuess, deadline: float = math.inf, max_ipopt: int = 3000) -> WalkResult:
    """The walk of the module doc from ``start`` (the coplanar optimum, at s = 0), within ``deadline``
    (time.monotonic()) and ``max_ipopt`` IPOPT iterations in all."""
    t0 = time.perf_counter()
    target = Target(req)
    tf_max = -1.0 / req.mdot if req.mdot < 0.0 else math.inf
    mesh = direct_guess.guess_mesh(start, "3d")
    transcription = Transcription("3d", req.thrust, req.mdot, mesh, tf_max)
    result = WalkResult(None, None)

    def attempt(s, start_point, max_iter):
        solution = transcription.solve(target.parameters(s), start_point, max_iter=max_iter)
        result.ipopt_iterations += solution.iterations
        result.steps.append((s, solution.success, solution.iterations, solution.tf, solution.seconds))
        return solution

    current = attempt(0.0, start, STEP_ITER)
    if not current.success:
        return _ended(result, t0, f"direct walk: the coplanar start did not solve ({current.status})")
    s_done, step = 0.0, 1.0
    inclination, raan = math.radians(req.inclination_deg), math.radians(req.raan_deg)
    while s_done < 1.0:
        if time.monotonic() > deadline or result.ipopt_iterations >= max_ipopt:
            return _ended(result, t0, f"direct walk: budget spent at {s_done * req.inclination_deg:.4g} deg")
        s = min(1.0, s_done + step)
        guess = turned(current, (s - s_done) * inclination, raan)
        trial = attempt(s, _warm(transcription, guess, current), min(STEP_ITER, max_ipopt - result.ipopt_iterations))
        if trial.success:
            current, s_done = trial, s
            if trial.iterations <= EASY:
                step *= 2.0
            if outgrown(current):           # the transfer got longer (more revolutions) than its mesh
                transcription = Transcription("3d", req.thrust, req.mdot, direct_guess.guess_mesh(as_guess(current), "3d"),
                                              tf_max)
                again = attempt(s, as_guess(current), STEP_ITER)
                if not again.success:
                    return _ended(result, t0, f"direct walk: the new mesh at {s * req.inclination_deg:.4g} deg "
                                              f"did not solve ({again.status})")
                current = again
        else:
            step *= 0.5
            if step * max(req.inclination_deg, 1.0) < MIN_STEP_DEG:
                return _ended(result, t0, f"direct walk: stopped at {s_done * req.inclination_deg:.4g} deg "
                                          f"({trial.status})")
    result.coarse = current
    result.solution = refine(req, current, tf_max, result)
    if result.solution is None:
        return _ended(result, t0, "direct walk: the fine mesh did not solve")
    return _ended(result, t0, f"direct walk: reached in {len(result.steps) - 1} steps, "
                              f"{result.ipopt_iterations} IPOPT iterations")


def as_guess(solution: DirectSolution) -> DirectGuess:
    return DirectGuess(solution.tf, solution.t, solution.x, solution.u, solution.source)


def outgrown(solution: DirectSolution, slack: float = 1.3) -> bool:
    """The solution sweeps more revolutions than its mesh was made for (by ``slack``)."""
    need = direct_guess.guess_mesh(as_guess(solution), "3d").segments
    return need > slack * solution.mesh.segments


def refine(req, coarse: DirectSolution, tf_max: float, result: WalkResult | None = None) -> DirectSolution | None:
    """The same NLP on a finer mesh (FINE_PER_REV by the solution's own swept angle, at least as many
    segments, degree FINE_DEGREE), from the coarse solution; None if IPOPT does not finish."""
    guess = as_guess(coarse)
    mesh = direct_guess.guess_mesh(guess, "3d", per_rev=FINE_PER_REV, min_segments=coarse.mesh.segments,
                                   degree=FINE_DEGREE)
    fine = Transcription("3d", req.thrust, req.mdot, mesh, tf_max).solve(Target(req).parameters(1.0), guess,
                                                                       max_iter=FINE_ITER)
    if result is not None:
        result.ipopt_iterations += fine.iterations
        result.steps.append((1.0, fine.success, fine.iterations, fine.tf, fine.seconds))
    return fine if fine.success else None


def resolve(req, solution: DirectSolution, tf_max: float, deadline: float) -> tuple[DirectSolution, float]:
    """(the solution on the refined mesh, its discretization error estimate): :func:`.mesh_refinement.refine`
    splits the segments whose integrated error is large and solves again from the last solution, before
    ``deadline``. The estimate is the relative tf change of the last round (nan if none finished)."""
    refined, change, _ = mesh_refinement.refine(solution, req.thrust, req.mdot, Target(req).parameters(1.0), tf_max,
                                                deadline)
    return refined, change


def _ended(result: WalkResult, t0: float, message: str) -> WalkResult:
    result.message, result.seconds = message, time.perf_counter() - t0
    return result
