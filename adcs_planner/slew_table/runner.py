"""Solving the grid: one job -> one table row (:func:`run_job`), and the resumable runner (:func:`run_grid`).

The runner owns no processes. It takes ``map_unordered(fn, items)`` (the builtin ``map`` is the serial
one; the CLI passes a process pool or a Dask client, :mod:`spacecraft_gnc.cli.parallel`) and appends each
row as it arrives, in whatever order; a row says which grid point it is (axis and angle), so order does not
matter. ``progress(n)`` is told how many jobs just finished.
"""
from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable, Iterator, Sequence

import numpy as np

from .grid import SlewJob, grid_jobs
from .store import TableWriter, compact_table, pending_jobs

MapUnordered = Callable[[Callable, Iterable], Iterator]


def default_solve(q_initial, q_final, spacecraft=None, K=30, **options):
    """The real solver: :func:`adcs_planner.min_time_slew.solve_min_time_slew` (imported in the worker)."""
    from ..min_time_slew import solve_min_time_slew
    return solve_min_time_slew(q_initial, q_final, spacecraft=spacecraft, K=K, **options)


def _get(result, name, default=float("nan")):
    if isinstance(result, dict):
        return result.get(name, default)
    return getattr(result, name, default)


def run_job(job: SlewJob, solve_fn: Callable | None = None, spacecraft=None, K: int = 30,
            options: dict | None = None) -> dict:
    """Solve one grid point from the identity (eq. 15: q_0 = q^I) and return its table row."""
    solve_fn = solve_fn or default_solve
    q0 = np.array([0.0, 0.0, 0.0, 1.0])
    t0 = time.perf_counter()
    try:
        res = solve_fn(q0, job.q_final(), spacecraft=spacecraft, K=K, **(options or {}))
        err = None
    except Exception as exc:                     # a failed solve is a row, not a crashed grid
        res, err = {}, exc
    wall = time.perf_counter() - t0
    row = {"axis_id": job.axis_id, "axis_x": job.axis[0], "axis_y": job.axis[1], "axis_z": job.axis[2],
           "angle_deg": job.angle_deg,
           "tf": float(_get(res, "tf")), "energy": float(_get(res, "energy")),
           "peak_power": float(_get(res, "peak_power")),
           "converged": bool(_get(res, "converged", False)) and err is None,
           "iterations": int(_get(res, "iterations", 0) or 0),
           "solve_time_s": float(_get(res, "solve_time_s", wall))}
    if not math.isfinite(row["solve_time_s"]):
        row["solve_time_s"] = wall
    return row


@dataclass
class RunSummary:
    path: str
    total: int
    skipped: int                   # already in the file
    computed: int
    converged: int                 # of the computed rows
    wall_s: float

    def as_dict(self) -> dict:
        return dict(self.__dict__)


def run_grid(out: str | Path, jobs: Sequence[SlewJob] | None = None, *, solve_fn: Callable | None = None,
             spacecraft=None, K: int = 30, options: dict | None = None, map_unordered: MapUnordered = map,
             progress: Callable[[int], object] | None = None, retry_unconverged: bool = False) -> RunSummary:
    """Solve every job not yet in ``out`` and append its row as it arrives.

    ``map_unordered(fn, jobs)`` runs the jobs (default: the builtin ``map``, in this process); for a pool or
    a cluster, ``solve_fn`` must be picklable (a module-level function). Default ``solve_fn``: the real
    Minimum-Time Slew solver. ``progress(n)`` is called as rows arrive. ``retry_unconverged`` also
    re-solves rows that did not converge (e.g. after a solver fix); the retried rows supersede the old ones."""
    jobs = grid_jobs() if jobs is None else list(jobs)
    todo, skipped = pending_jobs(jobs, out, retry_unconverged)
    t0 = time.perf_counter()
    n_conv = n_done = 0
    with TableWriter(out) as writer:
        rows = map_unordered(functools.partial(run_job, solve_fn=solve_fn, spacecraft=spacecraft, K=K,
                                               options=options), todo) if todo else iter(())
        try:
            for row in rows:
                writer.write(row)
                n_done += 1
                n_conv += bool(row["converged"])
                if progress is not None:
                    progress(1)
        finally:
            close = getattr(rows, "close", None)
            if close is not None:
                close()
    if retry_unconverged and n_done:
        compact_table(out)
    return RunSummary(str(out), len(jobs), skipped, n_done, n_conv, time.perf_counter() - t0)
