"""The Fig. 6 map (Thorne & Hall: 20 x 20 log grid, R in [1.1, 100], S in [0.1, 100], mdot = 0, A >= 0.01,
canonical units) on 2 worker processes, side by side in one run:

* ``compiled``: the default solve (multiple shooting from the models), shots through the compiled kernels;
* ``scipy_engine``: the same solve with every shot through scipy's DOP853 and Python right-hand sides
  (the method before the kernels);
* ``scipy_solve_bvp``: scipy's collocation solver from the same guess (its mesh started on the guess
  trajectory, 40 nodes a revolution, tol 1e-8, at most 5,000 nodes), on every ``--bvp-every``-th point.

    .venv/bin/python bench/bench_transfer_map.py [--workers 2] [--bvp-every 4] [--json]

Wall times include the pool start-up (each worker imports numba and loads the kernels once).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from orbit_transfer import dynamics, models, shooting, sweeps  # noqa: E402
from orbit_transfer.dynamics import Thrust  # noqa: E402
from spacecraft_gnc.cli.parallel import process_map  # noqa: E402


def _scipy_engine():
    shooting.ENGINE = "scipy"


def bvp_point(task: dict) -> dict:
    """solve_bvp on one (R, S) point of the map from the multiple-shooting guess (top level: picklable)."""
    from scipy.integrate import solve_bvp, solve_ivp
    radius, s = task["radius"], task["s"]
    accel = (radius - 1.0) / (s * s)
    g = models.multiple_shooting_guess(radius, accel)
    thrust = Thrust(accel, 0.0)
    nodes = int(min(2000, max(41, 40 * g.tf / (2.0 * math.pi))))
    tau = np.linspace(0.0, 1.0, nodes)
    t0 = time.perf_counter()
    start = solve_ivp(lambda t, z: dynamics.polar_rhs(z, thrust.acceleration(t)), (0.0, g.tf),
                      [1.0, 0.0, 1.0, 1.0, g.lambda_u, g.lambda_v], t_eval=tau * g.tf, rtol=1e-10, atol=1e-10)
    row = {"radius": radius, "s": s}
    if start.y.shape[1] != nodes:
        return {**row, "status": "failed", "seconds": time.perf_counter() - t0}
    v_f = math.sqrt(1.0 / radius)

    def rhs(x, y, p):
        return p[0] * np.array(dynamics.polar_rhs(y, accel))

    def bc(ya, yb, p):
        return np.array([ya[0] - 1.0, ya[1], ya[2] - 1.0, ya[3] - 1.0, yb[0] - radius, yb[1], yb[2] - v_f])
    res = solve_bvp(rhs, bc, tau, start.y, p=[g.tf], tol=1e-8, max_nodes=5000)
    return {**row, "status": "converged" if res.success else "failed", "tf": float(res.p[0]),
            "seconds": time.perf_counter() - t0}


def run_map(points, workers, initializer=None):
    t0 = time.perf_counter()
    with process_map(workers, initializer=initializer) as map_unordered:
        rows = sweeps.run_sweep(points, map_unordered=map_unordered)
    return time.perf_counter() - t0, rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--bvp-every", type=int, default=4, help="solve_bvp on every N-th attempted point (0: none)")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    grid = sweeps.grid(20, 20)
    out = {}
    for name, init in (("compiled", None), ("scipy_engine", _scipy_engine)):
        wall, rows = run_map(grid, args.workers, init)
        summary = sweeps.summarize(rows)
        out[name] = {"wall_s": wall, "converged": summary["converged"], "attempted": summary["attempted"],
                     "median_iterations": summary["median_iterations"], "max_iterations": summary["max_iterations"],
                     "tf": {(r["radius"], r["s"]): r.get("tf") for r in rows}}
    diffs = [abs(a - out["scipy_engine"]["tf"][key]) for key, a in out["compiled"]["tf"].items()
             if a is not None and out["scipy_engine"]["tf"][key] is not None]
    attempted = [(r, s) for r, s in grid if (r - 1.0) / (s * s) >= 0.01]
    if args.bvp_every:
        sample = attempted[::args.bvp_every]
        t0 = time.perf_counter()
        with process_map(args.workers) as map_unordered:
            bvp_rows = list(map_unordered(bvp_point, [{"radius": r, "s": s} for r, s in sample]))
        by_key = {(r["radius"], r["s"]): r.get("tf") for r in bvp_rows if r["status"] == "converged"}
        same = sum(1 for key, tf in by_key.items() if abs(tf - out["compiled"]["tf"][key]) < 1e-6)
        out["scipy_solve_bvp"] = {"wall_s": time.perf_counter() - t0, "attempted": len(sample),
                                  "converged": len(by_key), "same_tf_as_shooting": same}
    print(f"Fig. 6 map, 20 x 20 grid, {args.workers} workers")
    for name in ("compiled", "scipy_engine"):
        row = out[name]
        print(f"  {name:16s} {row['wall_s']:7.2f} s  converged {row['converged']} / {row['attempted']}  "
              f"iterates median {row['median_iterations']:.0f} worst {row['max_iterations']}  "
              f"x{row['wall_s'] / out['compiled']['wall_s']:.1f}")
    if "scipy_solve_bvp" in out:
        row = out["scipy_solve_bvp"]
        print(f"  {'scipy_solve_bvp':16s} {row['wall_s']:7.2f} s  converged {row['converged']} / {row['attempted']} "
              f"(every {args.bvp_every}th point; {row['same_tf_as_shooting']} with the shooting tf to 1e-6)  "
              f"x{row['wall_s'] / out['compiled']['wall_s'] * args.bvp_every:.1f} per point")
    wall = out["compiled"]["wall_s"]
    print(f"target <= 5 s on {args.workers} workers: {'met' if wall <= 5.0 else 'NOT met'} ({wall:.2f} s); "
          f"max |tf(compiled) - tf(scipy engine)| = {max(diffs):.1e} over {len(diffs)} points")
    if args.json:
        for name in ("compiled", "scipy_engine"):
            out[name].pop("tf")
        print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
