"""Sweeps over (R, S): the optimal-costate locus (Fig. 4) and the iteration map (Fig. 6), canonical units.

Each grid point is R (final radius, DU) and S = sqrt((R - 1)/A), eq. (9), so A = (R - 1) / S^2 (thrust
acceleration at m0 = 1, DU/TU^2). The paper's Fig. 6 curves are at constant A and reach S = 100 only at
R = 100, A ~ 0.01; points with A < ``a_min`` (default 0.01: transfers of hundreds of revolutions) are
reported as ``skipped``.

:func:`run_sweep` takes how to map and how to report: ``map_unordered(fn, items)`` (the builtin ``map``
by default; a process pool or a Dask client from the CLI, ``gnc transfer-sweep``) and ``progress(n)``.
"""
from __future__ import annotations

import math
import time
from typing import Callable, Iterable

import numpy as np

from .solve import solve_transfer
from .transfer import TransferRequest

R_RANGE = (1.1, 100.0)
S_RANGE = (0.1, 100.0)


def grid(n_radius: int = 20, n_s: int = 20, r_range=R_RANGE, s_range=S_RANGE) -> list[tuple[float, float]]:
    """Log-spaced (R, S) points covering the paper's range."""
    radii = np.geomspace(*r_range, n_radius)
    s_values = np.geomspace(*s_range, n_s)
    return [(float(r), float(s)) for r in radii for s in s_values]


def grid3d(n_radius: int = 8, n_s: int = 8, inclinations=(15.0, 30.0, 60.0, 90.0, 120.0), r_range=R_RANGE,
           s_range=S_RANGE) -> list[tuple[float, float, float]]:
    """Log-spaced (R, S) points at each target inclination [deg]: the 3D map."""
    return [(r, s, float(i)) for i in inclinations for r, s in grid(n_radius, n_s, r_range, s_range)]


def random_points(n: int, seed: int = 0, a_min: float = 0.01, r_range=R_RANGE,
                  s_range=S_RANGE) -> list[tuple[float, float]]:
    """n (R, S) points log-uniform over the range with A = (R - 1) / S^2 >= a_min (an independent check
    of anything tuned on the regular grid)."""
    rng = np.random.default_rng(seed)
    log_r, log_s = np.log(r_range), np.log(s_range)
    points: list[tuple[float, float]] = []
    while len(points) < n:
        radius, s = math.exp(rng.uniform(*log_r)), math.exp(rng.uniform(*log_s))
        if (radius - 1.0) / (s * s) >= a_min:
            points.append((radius, s))
    return points


def solve_point(task: dict) -> dict:
    """One grid point (top level so that process pools and Dask can pickle it)."""
    radius, s = task["radius"], task["s"]
    accel = (radius - 1.0) / (s * s)
    inclination = float(task.get("inclination_deg", 0.0))
    row = {"radius": radius, "s": s, "accel": accel, "inclination_deg": inclination}
    if accel < task.get("a_min", 0.0):
        return {**row, "status": "skipped"}
    t0 = time.perf_counter()
    try:
        sol = solve_transfer(TransferRequest(radius=radius, thrust=accel, mdot=task.get("mdot", 0.0),
                                             inclination_deg=inclination,
                                             formulation=task.get("formulation", "optimal"),
                                             max_iterations=task.get("max_iterations", 30),
                                             fallback=task.get("fallback", False),
                                             spiral_tf=task.get("spiral_tf", "max"),
                                             method=task.get("method", "auto")))
    except ValueError as exc:
        return {**row, "status": "error", "message": str(exc), "seconds": time.perf_counter() - t0}
    return {**row, "status": "converged" if sol.converged else "failed", "iterations": sol.iterations,
            "tf": sol.tf, "lambda_u": sol.costates.get("lambda_u"), "lambda_v": sol.costates.get("lambda_v"),
            "costates": dict(sol.costates), "formulation": sol.formulation,
            "region": sol.region, "method": sol.method, "fallback": sol.fallback, "message": sol.message,
            "guess_tf": sol.initial_guess["tf"], "seconds": time.perf_counter() - t0}


def run_sweep(points: Iterable[tuple], *, mdot: float = 0.0, a_min: float = 0.01,
              max_iterations: int = 30, fallback: bool = False, spiral_tf: str = "max",
              method: str = "auto", formulation: str = "optimal", map_unordered: Callable = map,
              progress: Callable[[int], object] | None = None) -> list[dict]:
    """Solve every (R, S) or (R, S, inclination [deg]) point from the costate models; rows sorted by
    (inclination, R, S).

    ``map_unordered(fn, items)`` yields ``fn(item)`` for every item in any order (each row names its
    point); ``progress(n)`` is called with the number of points just finished.
    ``fallback`` False measures one method alone: ``method="single"`` is the paper's Fig. 6 (models +
    limiter (18)), ``"auto"`` (2D: multiple shooting, see :mod:`.multiple_shooting`) is the product's.
    """
    tasks = [{"radius": p[0], "s": p[1], "inclination_deg": p[2] if len(p) > 2 else 0.0, "mdot": mdot,
              "a_min": a_min, "max_iterations": max_iterations, "fallback": fallback, "spiral_tf": spiral_tf,
              "method": method, "formulation": formulation} for p in points]
    rows = []
    for row in map_unordered(solve_point, tasks):
        rows.append(row)
        if progress is not None:
            progress(1)
    return sorted(rows, key=lambda row: (row.get("inclination_deg", 0.0), row["radius"], row["s"]))


def summarize(rows: list[dict]) -> dict:
    """Fraction converged among attempted points, iteration statistics and the worst case."""
    attempted = [r for r in rows if r["status"] != "skipped"]
    converged = [r for r in attempted if r["status"] == "converged"]
    worst = max(converged, key=lambda r: r["iterations"]) if converged else None
    failed = [{k: r.get(k) for k in ("radius", "s", "accel", "inclination_deg", "status", "message")}
              for r in attempted if r["status"] != "converged"]
    its = [r["iterations"] for r in converged]
    return {"points": len(rows), "attempted": len(attempted), "skipped": len(rows) - len(attempted),
            "converged": len(converged),
            "fraction_converged": len(converged) / len(attempted) if attempted else math.nan,
            "max_iterations": max(its) if its else None, "median_iterations": float(np.median(its)) if its else None,
            "worst": {k: worst[k] for k in ("radius", "s", "accel", "iterations", "tf")} if worst else None,
            "failed": failed}
