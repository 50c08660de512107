"""Bryson-Ho Earth-Mars transfer (Thorne & Hall Table 2: R = 1.525, T = 0.1405, mdot = -0.07488, canonical
units mu = 1, r0 = 1, m0 = 1): our limited Newton (eq. 18) against scipy.optimize.root on the same
shooting function from the same model guess, in the same run.

    .venv/bin/python bench/bench_transfer.py [--repeats N] [--json]

Times are medians over N repeats of a whole solve (the model guess, every shot, and the solution).
"""
from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from orbit_transfer import TransferRequest, models, problems, solve_transfer  # noqa: E402
from orbit_transfer.dynamics import Thrust  # noqa: E402
from orbit_transfer.shooting import shoot  # noqa: E402

R, T, MDOT = 1.525, 0.1405, -0.07488


def _median_time(fn, repeats):
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def ours():
    sol = solve_transfer(TransferRequest(radius=R, thrust=T, mdot=MDOT))
    return {"converged": sol.converged, "tf": sol.tf, "iterations": sol.iterations, "shots": sol.iterations,
            "lambda_u": sol.costates["lambda_u"], "lambda_v": sol.costates["lambda_v"]}


def peer(with_jacobian: bool):
    from scipy.optimize import root
    pr = problems.polar_problem(R, 0.0, math.sqrt(1.0 / R), problems.fixed_thrust(Thrust(T, MDOT)))
    g = models.model_guess(R, T)
    P0 = np.array([g.lambda_u, g.lambda_v, g.tf])
    calls = [0]

    def fun(P):
        calls[0] += 1
        shot = shoot(pr, P)
        return (shot.residual, shot.jacobian) if with_jacobian else shot.residual

    res = root(fun, P0, jac=with_jacobian, method="hybr", options={"xtol": 1e-12})
    residual = np.linalg.norm(shoot(pr, res.x).residual)
    return {"converged": bool(res.success and residual < 1e-8), "tf": float(res.x[2]), "iterations": None,
            "shots": calls[0], "lambda_u": float(res.x[0]), "lambda_v": float(res.x[1]),
            "residual_norm": float(residual)}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    ours()  # warm-up (imports, caches)
    rows = {}
    for name, fn in (("limited_newton", ours), ("scipy_root_hybr_jac", lambda: peer(True)),
                     ("scipy_root_hybr_fd", lambda: peer(False))):
        seconds, out = _median_time(fn, args.repeats)
        rows[name] = {"median_ms": seconds * 1e3, **out}
    base = rows["limited_newton"]["median_ms"]
    for name, row in rows.items():
        row["ratio_to_ours"] = row["median_ms"] / base
        print(f"{name:22s} {row['median_ms']:8.1f} ms  shots {row['shots']:3d}  "
              f"iterations {row['iterations'] if row['iterations'] is not None else '-':>3}  "
              f"tf {row['tf']:.8f}  converged {row['converged']}  x{row['ratio_to_ours']:.2f}")
    print(f"target <= 100 ms: {'met' if base <= 100.0 else 'NOT met'} ({base:.1f} ms, median of {args.repeats})")
    if args.json:
        print(json.dumps({"case": "bryson-ho", "repeats": args.repeats, "results": rows}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
