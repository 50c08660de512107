"""Mesh refinement of the direct method (:mod:`.direct`) where its error is large, canonical units (mu = 1,
r0 = 1 DU, m0 = 1).

The error of a collocation solution is estimated segment by segment (:func:`segment_errors`): each
segment's dynamics, eqs. (2)-(4) or (19)-(21), integrated (DOP853, all segments at once as one system in
the segment's own time sigma in [0, 1]) from the segment's starting node under the thrust direction of
its Radau points (their Lagrange interpolant, normalized), and compared with the collocated state at
the segment's end: e_k = max over components of |x_integrated - x_collocated| / (1 + max |x| over the
segment). :func:`refine` splits every segment with e_k above the tolerance into
ceil((e_k / tol)^(1 / degree)) equal pieces (2 to MAX_SPLIT) and solves again from the previous solution
(its collocation polynomials sampled on the new nodes: the start is the same trajectory, exactly), until
every segment is within the tolerance, tf settles, or the rounds or the deadline are spent.
"""
from __future__ import annotations

import math
import time

import numpy as np
from scipy.integrate import solve_ivp

from .direct import DirectGuess, DirectSolution, Mesh, Transcription, radau_tables
from .direct_guess import sample

SEGMENT_TOL = 1e-8      # e_k a refined segment must reach
MAX_SPLIT = 4           # a segment is cut into at most this many
ROUNDS = 3              # re-solves of one refinement at most
SETTLED = 1e-8          # ... stopping early once tf changes by less (relative)
REFINE_ITER = 300       # IPOPT iterations of one re-solve


def _lagrange(nodes: np.ndarray, sigma: np.ndarray) -> np.ndarray:
    """L[j, i] = the Lagrange basis through ``nodes`` (j) at ``sigma`` (i)."""
    L = np.ones((len(nodes), len(sigma)))
    for j, node in enumerate(nodes):
        for r, other in enumerate(nodes):
            if r != j:
                L[j] *= (sigma - other) / (node - other)
    return L


def _segment_controls(solution: DirectSolution) -> np.ndarray:
    """The thrust directions at each segment's Radau points, (m, K, degree)."""
    d, K = solution.mesh.degree, solution.mesh.segments
    return solution.u[:, 1:].reshape(solution.u.shape[0], K, d)


def controls_at(solution: DirectSolution, tau_out) -> np.ndarray:
    """Unit thrust directions at ``tau_out`` (fractions of tf): each segment's interpolant through its
    Radau points, normalized (a breakpoint belongs to the segment it ends: its last Radau point)."""
    mesh, tau_out = solution.mesh, np.asarray(tau_out, dtype=float)
    radau = radau_tables(mesh.degree)[0][1:]
    k = np.clip(np.searchsorted(mesh.breaks, tau_out, side="left") - 1, 0, mesh.segments - 1)
    sigma = (tau_out - mesh.breaks[k]) / np.diff(mesh.breaks)[k]
    L = _lagrange(radau, sigma)                                   # (degree, len(tau_out))
    u = np.einsum("mkj,jk->mk", _segment_controls(solution)[:, k, :], L)
    return u / np.maximum(np.linalg.norm(u, axis=0), 1e-12)


def _rhs(dimension: str, x: np.ndarray, u: np.ndarray, a: np.ndarray) -> np.ndarray:
    """Eqs. (2)-(4) (2D polar) or (19)-(21) (3D Cartesian) column-wise; u a unit direction."""
    if dimension == "2d":
        r, ur, v = x
        return np.vstack([ur, v * v / r - 1.0 / (r * r) + a * u[0], -ur * v / r + a * u[1]])
    pos = x[0:3]
    r2 = np.sum(pos * pos, axis=0)
    return np.vstack([x[3:6], -pos / (r2 * np.sqrt(r2)) + a * u])


def segment_errors(solution: DirectSolution, thrust: float, mdot: float) -> np.ndarray:
    """e_k of every segment (module doc)."""
    mesh, n = solution.mesh, solution.x.shape[0]
    d, K = mesh.degree, mesh.segments
    radau = radau_tables(d)[0][1:]
    starts, widths = mesh.breaks[:-1], np.diff(mesh.breaks)
    controls = _segment_controls(solution)
    x_start, x_end = solution.x[:, 0:K * d:d], solution.x[:, d::d]

    def rhs(sigma, z):
        x = z.reshape(n, K)
        u = np.einsum("mkj,j->mk", controls, _lagrange(radau, np.array([sigma]))[:, 0])
        u = u / np.maximum(np.linalg.norm(u, axis=0), 1e-12)
        a = thrust / (1.0 + mdot * solution.tf * (starts + widths * sigma))
        return (solution.tf * widths * _rhs(solution.dimension, x, u, a)).ravel()

    out = solve_ivp(rhs, (0.0, 1.0), x_start.ravel(), method="DOP853", rtol=1e-12, atol=1e-13)
    integrated = out.y[:, -1].reshape(n, K)
    size = np.abs(solution.x[:, :K * d + 1])
    scale = 1.0 + np.maximum(size[:, 0:K * d:d], size[:, d::d]).max(axis=0)
    return np.max(np.abs(integrated - x_end), axis=0) / scale


def split(mesh: Mesh, errors: np.ndarray, tol: float = SEGMENT_TOL) -> Mesh:
    """Every segment with error above ``tol`` cut into equal pieces (module doc); the rest kept."""
    breaks = [mesh.breaks[:1]]
    for k, error in enumerate(errors):
        pieces = 1
        if error > tol:
            pieces = int(min(MAX_SPLIT, max(2, math.ceil((error / tol) ** (1.0 / mesh.degree)))))
        breaks.append(np.linspace(mesh.breaks[k], mesh.breaks[k + 1], pieces + 1)[1:])
    return Mesh(np.concatenate(breaks), mesh.degree)


def on_mesh(solution: DirectSolution, mesh: Mesh) -> DirectGuess:
    """The solution's trajectory sampled on the nodes of ``mesh`` (its polynomials and thrust directions)."""
    tau = mesh.points()
    x = sample(solution, tau)[:solution.x.shape[0]]
    return DirectGuess(solution.tf, tau * solution.tf, x, controls_at(solution, tau), solution.source)


def refine(solution: DirectSolution, thrust: float, mdot: float, target, tf_max: float = math.inf,
           deadline: float = math.inf, tol: float = SEGMENT_TOL, rounds: int = ROUNDS):
    """(the refined solution, its tf change of the last round relative to tf, the rounds' log): the
    module doc's loop from ``solution`` (an IPOPT solve of the NLP for ``target``'s parameters). The
    last solution that IPOPT finished is returned; the change is nan if no round finished."""
    current, change, log = solution, math.nan, []
    for _ in range(rounds):
        errors = segment_errors(current, thrust, mdot)
        entry = {"segments": current.mesh.segments, "max_error": float(errors.max()), "tf": current.tf}
        log.append(entry)
        if errors.max() <= tol or time.monotonic() > deadline:
            break
        mesh = split(current.mesh, errors, tol)
        finer = Transcription(current.dimension, thrust, mdot, mesh, tf_max).solve(
            target, on_mesh(current, mesh), max_iter=REFINE_ITER)
        entry.update(ipopt_iterations=finer.iterations, ipopt_success=finer.success, seconds=finer.seconds)
        if not finer.success:
            break
        change, current = abs(finer.tf - current.tf) / finer.tf, finer
        if change <= SETTLED:
            break
    return current, change, log
