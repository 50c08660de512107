"""Sweeps over (R, S): the optimal-costate locus (Fig. 4) and the iteration map (Fig. 6), canonical units.

Each grid point is R (final radius, DU) and S = sqrt((R - 1)/A), eq. (9), so A = (R - 1) / S^2. The
paper's Fig. 6 curves are at constant A and reach S = 100 only at R = 100, A ~ 0.01; points with
A < ``a_min`` (default 0.01: transfers of hundreds of revolutions) are reported as ``skipped``.

Runs in-process (workers=0), in a ``concurrent.futures`` process pool (default), or on a Dask cluster
(``dask_address``; needs ``dask.distributed``), with a progress bar on stderr.

    .venv/bin/python -m orbit_transfer.sweeps [--n-radius 20] [--n-s 20 | --random N --seed K] [--method auto|single]
                                               [--workers N] [--dask ADDR] [--plot DIR] [--out FILE.json]
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from typing import Iterable

import numpy as np

R_RANGE = (1.1, 100.0)
S_RANGE = (0.1, 100.0)


def grid(n_radius: int = 20, n_s: int = 20, r_range=R_RANGE, s_range=S_RANGE) -> list[tuple[float, float]]:
    """Log-spaced (R, S) points covering the paper's range."""
    radii = np.geomspace(*r_range, n_radius)
    s_values = np.geomspace(*s_range, n_s)
    return [(float(r), float(s)) for r in radii for s in s_values]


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
    from .transfer import TransferRequest, solve_transfer
    radius, s = task["radius"], task["s"]
    accel = (radius - 1.0) / (s * s)
    row = {"radius": radius, "s": s, "accel": accel}
    if accel < task.get("a_min", 0.0):
        return {**row, "status": "skipped"}
    t0 = time.perf_counter()
    try:
        sol = solve_transfer(TransferRequest(radius=radius, thrust=accel, mdot=task.get("mdot", 0.0),
                                             max_iterations=task.get("max_iterations", 30),
                                             fallback=task.get("fallback", False),
                                             spiral_tf=task.get("spiral_tf", "max"),
                                             method=task.get("method", "auto")))
    except ValueError as exc:
        return {**row, "status": "error", "message": str(exc), "seconds": time.perf_counter() - t0}
    return {**row, "status": "converged" if sol.converged else "failed", "iterations": sol.iterations,
            "tf": sol.tf, "lambda_u": sol.costates["lambda_u"], "lambda_v": sol.costates["lambda_v"],
            "region": sol.region, "method": sol.method, "fallback": sol.fallback, "message": sol.message,
            "guess_tf": sol.initial_guess["tf"], "seconds": time.perf_counter() - t0}


def _iter_pool(tasks, workers):
    from concurrent.futures import ProcessPoolExecutor, as_completed
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures = [pool.submit(solve_point, t) for t in tasks]
        for future in as_completed(futures):
            yield future.result()


def _iter_dask(tasks, address):
    try:
        from dask.distributed import Client, as_completed
    except ImportError:
        raise RuntimeError("dask_address needs dask.distributed, which is not installed: "
                           "pip install 'dask[distributed]', or run without a Dask address") from None
    with Client(address) as client:
        for future in as_completed(client.map(solve_point, tasks, pure=False)):
            yield future.result()


def run_sweep(points: Iterable[tuple[float, float]], *, mdot: float = 0.0, a_min: float = 0.01,
              max_iterations: int = 30, fallback: bool = False, spiral_tf: str = "max",
              method: str = "auto", workers: int | None = None,
              dask_address: str | None = None, show_progress: bool = True) -> list[dict]:
    """Solve every (R, S) point from the costate models; rows sorted by (R, S).

    ``workers``: None = one process per core, 0 = in this process. ``dask_address`` overrides both.
    ``fallback`` False measures one method alone: ``method="single"`` is the paper's Fig. 6 (models +
    limiter (18)), ``"auto"`` (2D: multiple shooting, see :mod:`.multiple_shooting`) is the product's.
    """
    from spacecraft_gnc.cli.common import progress
    tasks = [{"radius": r, "s": s, "mdot": mdot, "a_min": a_min, "max_iterations": max_iterations,
              "fallback": fallback, "spiral_tf": spiral_tf, "method": method} for r, s in points]
    if dask_address:
        it = _iter_dask(tasks, dask_address)
    elif workers == 0:
        it = (solve_point(t) for t in tasks)
    else:
        it = _iter_pool(tasks, workers)
    rows = list(progress(it, total=len(tasks), desc="transfer sweep", disable=None if show_progress else True))
    return sorted(rows, key=lambda row: (row["radius"], row["s"]))


def summarize(rows: list[dict]) -> dict:
    """Fraction converged among attempted points, iteration statistics and the worst case."""
    attempted = [r for r in rows if r["status"] != "skipped"]
    converged = [r for r in attempted if r["status"] == "converged"]
    worst = max(converged, key=lambda r: r["iterations"]) if converged else None
    failed = [{k: r.get(k) for k in ("radius", "s", "accel", "status", "message")}
              for r in attempted if r["status"] != "converged"]
    its = [r["iterations"] for r in converged]
    return {"points": len(rows), "attempted": len(attempted), "skipped": len(rows) - len(attempted),
            "converged": len(converged),
            "fraction_converged": len(converged) / len(attempted) if attempted else math.nan,
            "max_iterations": max(its) if its else None, "median_iterations": float(np.median(its)) if its else None,
            "worst": {k: worst[k] for k in ("radius", "s", "accel", "iterations", "tf")} if worst else None,
            "failed": failed}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The sweep's options (shared by ``python -m orbit_transfer.sweeps`` and ``gnc transfer-sweep``)."""
    parser.add_argument("--n-radius", type=int, default=20)
    parser.add_argument("--n-s", type=int, default=20)
    parser.add_argument("--a-min", type=float, default=0.01)
    parser.add_argument("--random", type=int, default=0, metavar="N",
                        help="N random (R, S) points (log-uniform, A >= a-min) instead of the grid")
    parser.add_argument("--seed", type=int, default=0, help="seed of --random")
    parser.add_argument("--mdot", type=float, default=0.0)
    parser.add_argument("--max-iterations", type=int, default=30)
    parser.add_argument("--fallback", action="store_true", help="allow the fallbacks (default: models + limiter only)")
    parser.add_argument("--spiral-tf", choices=("max", "paper"), default="max",
                        help="spiral-region tf guess: max(eq. 17, 2S) (default) or the paper's eq. 17")
    parser.add_argument("--method", choices=("auto", "single", "multiple"), default="auto",
                        help="auto/multiple: multiple shooting (default); single: the paper's single shooting")
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--dask", default=None, metavar="ADDR")
    parser.add_argument("--plot", default=None, metavar="DIR")
    parser.add_argument("--out", default=None, metavar="FILE")


def run(args) -> int:
    """Sweep, summarize (one JSON line on stdout), optionally write rows and plots."""
    t0 = time.perf_counter()
    points = random_points(args.random, args.seed, args.a_min) if args.random else grid(args.n_radius, args.n_s)
    rows = run_sweep(points, mdot=args.mdot, a_min=args.a_min,
                     max_iterations=args.max_iterations, fallback=args.fallback, spiral_tf=args.spiral_tf,
                     method=args.method, workers=args.workers,
                     dask_address=args.dask)
    summary = summarize(rows)
    summary["seconds"] = time.perf_counter() - t0
    if args.out:
        with open(args.out, "w") as fh:
            json.dump({"summary": summary, "rows": rows}, fh, indent=1)
    if args.plot:
        from .plots import plot_iteration_map, plot_locus
        plot_locus(rows, f"{args.plot}/fig4_costate_locus.png")
        plot_iteration_map(rows, f"{args.plot}/fig6_iteration_map.png")
    print(json.dumps(summary))
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description="Fig. 4 / Fig. 6 sweep over (R, S)")
    add_arguments(parser)
    return run(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
