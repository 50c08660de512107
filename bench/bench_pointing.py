"""Benchmark: the 601-node Minimum-Effort Multi-Target Pointing solve (target: <= 5 s including problem
construction on 2 cores; the paper took 144.6 s in MATLAB/CVX).

    python bench/bench_pointing.py [--repeats N] [--schedule FILE] [--scheduler heuristic|greedy] [--cached]

Each timed repeat is a full ``solve_pointing`` call: problem construction (the sparse Clarabel structure
is built from scratch, no cache), the initial guess, and the PTR iterations. The schedule (default: the
committed 165-target heuristic schedule) is made once outside the timed region. Prints median / min / max
wall time, iterations, and the per-iteration split between FOH discretization, data update and the
convex solve. ``--cached`` also times solves that re-use the compiled structure (what planner_node does
for a re-plan of the same schedule layout).
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


def _schedule(args):
    from adcs_planner.schedule import load_schedule
    if args.schedule:
        return load_schedule(args.schedule)
    if args.scheduler == "heuristic":
        p = ROOT / "config" / "schedule_default.yaml"
        if p.exists():
            return load_schedule(p)
    from adcs_planner.scenario import load_scenario
    from adcs_planner.scheduling import make_schedule
    return make_schedule(load_scenario(), args.scheduler)[0]


def bench(schedule, repeats: int, use_cache: bool = False) -> dict:
    from adcs_planner.pointing import solve_pointing
    times, res = [], None
    if use_cache:
        solve_pointing(schedule, use_cache=True)                  # build the cache (untimed)
    for _ in range(repeats):
        t0 = time.perf_counter()
        res = solve_pointing(schedule, use_cache=use_cache)
        times.append(time.perf_counter() - t0)
    h = res.history
    n = len(h)
    return {"median_s": statistics.median(times), "min_s": min(times), "max_s": max(times), "times": times,
            "iterations": res.iterations, "converged": res.converged, "setup_s": res.setup_time_s,
            "disc_ms_per_iter": 1e3 * sum(r.t_discretize for r in h) / n,
            "update_ms_per_iter": 1e3 * sum(r.t_update for r in h) / n,
            "solve_ms_per_iter": 1e3 * sum(r.t_solve for r in h) / n,
            "clarabel_iters_per_iter": sum(r.solver_iterations for r in h) / n,
            "q_e_max": res.metrics["q_e_max"], "q_e_avg": res.metrics["q_e_avg"], "targets": res.targets}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--schedule", metavar="FILE")
    ap.add_argument("--scheduler", choices=("heuristic", "greedy"), default="heuristic")
    ap.add_argument("--cached", action="store_true", help="also time solves re-using the compiled structure")
    args = ap.parse_args(argv)
    sched = _schedule(args)
    print(f"pointing bench: {len(sched.targets)} targets, K = {sched.K}, horizon {sched.horizon:g} s, "
          f"{args.repeats} repeats (each builds the problem from scratch)")
    r = bench(sched, args.repeats)
    print(f"  wall time incl. construction: median {r['median_s']:.3f} s  (min {r['min_s']:.3f}, "
          f"max {r['max_s']:.3f}); target <= 5 s; paper 144.6 s")
    print(f"  {r['iterations']} PTR iterations, converged {r['converged']}; construction {r['setup_s']*1e3:.0f} ms")
    print(f"  per iteration: discretization {r['disc_ms_per_iter']:.1f} ms, update {r['update_ms_per_iter']:.1f} ms, "
          f"convex solve {r['solve_ms_per_iter']:.1f} ms ({r['clarabel_iters_per_iter']:.1f} Clarabel iterations)")
    print(f"  q_e max {r['q_e_max']:.5f}, avg {r['q_e_avg']:.5f}")
    if args.cached:
        c = bench(sched, args.repeats, use_cache=True)
        print(f"  re-using the compiled structure: median {c['median_s']:.3f} s (min {c['min_s']:.3f})")
    return 0 if r["converged"] else 1


if __name__ == "__main__":
    sys.exit(main())
