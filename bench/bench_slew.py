"""Benchmark: one compiled 60-degree minimum-time slew (target: <= 100 ms median on 2 cores; paper 20.3 s).

    python bench/bench_slew.py [--repeats N] [--axis X Y Z] [--angle DEG] [--no-peer]

Times ``solve_min_time_slew`` after compilation (the first call builds and caches the convex structure;
the timed calls re-use it, as a slew-table worker does), with the built-in solve_ivp verification
switched off inside the timed region and run once afterwards. Prints the median / min / max over the
repeats and the per-iteration split (discretization / problem update / convex solve). If
``bench/casadi_slew.py`` is present, the same problem is solved by the CasADi + IPOPT peer
(``solve_casadi_slew(q0, qf, spacecraft, K)``, its NLP also built once) and both times, the ratio and both
final times are printed.
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:                      # run as a script (make bench) or with -m
    sys.path.insert(0, str(ROOT))


def bench_ptr(q0, qf, sc, K: int, repeats: int) -> dict:
    from adcs_planner.min_time_slew import solve_min_time_slew
    t0 = time.perf_counter()
    first = solve_min_time_slew(q0, qf, sc, K, verify=False)
    compile_and_first = time.perf_counter() - t0
    times, cpu, results = [], [], []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        r = solve_min_time_slew(q0, qf, sc, K, verify=False)
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
        results.append(r)
    r = results[-1]
    check = solve_min_time_slew(q0, qf, sc, K)                  # with the solve_ivp re-simulation
    n = len(r.history)
    return {"median_s": statistics.median(times), "min_s": min(times), "max_s": max(times),
            "cpu_median_s": statistics.median(cpu), "first_call_s": compile_and_first, "tf": r.tf, "iterations": r.iterations,
            "converged": r.converged and first.converged, "compiled": r.compiled,
            "per_iter_ms": {k: 1e3 * sum(getattr(h, k) for h in r.history) / n
                            for k in ("t_discretize", "t_update", "t_solve")},
            "ipm_iterations": sum(h.solver_iterations for h in r.history),
            "final_attitude_error_rad": check.final_attitude_error_rad,
            "final_rate_rad_s": check.final_rate_rad_s, "energy": check.energy,
            "peak_power": check.peak_power}


def bench_peer(q0, qf, sc, K: int, repeats: int) -> dict | None:
    try:
        from bench.casadi_slew import solve_casadi_slew
    except ImportError as exc:
        print(f"(CasADi peer not available: {exc})")
        return None
    solve_casadi_slew(q0, qf, sc, K)                          # builds the NLP once
    runs, cpu = [], []
    for _ in range(repeats):
        c0 = time.process_time()
        runs.append(solve_casadi_slew(q0, qf, sc, K))
        cpu.append(time.process_time() - c0)
    times = [float(d.get("solve_time_s", float("nan"))) for d in runs]
    return {"median_s": statistics.median(times), "min_s": min(times), "tf": float(runs[-1]["tf"]),
            "cpu_median_s": statistics.median(cpu), "success": bool(runs[-1].get("success", True))}


def main(argv=None) -> int:
    import numpy as np

    from adcs_planner.quaternion import axis_angle_to_quat
    from adcs_planner.spacecraft import default_spacecraft

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--peer-repeats", type=int, default=5)
    ap.add_argument("--axis", nargs=3, type=float, default=(1.0, 2.0, 3.0))
    ap.add_argument("--angle", type=float, default=60.0)
    ap.add_argument("-K", "--nodes", type=int, default=30)
    ap.add_argument("--no-peer", action="store_true")
    args = ap.parse_args(argv)
    sc = default_spacecraft()
    q0 = np.array([0.0, 0.0, 0.0, 1.0])
    qf = axis_angle_to_quat(np.asarray(args.axis), np.deg2rad(args.angle))
    axis = np.round(np.asarray(args.axis) / np.linalg.norm(args.axis), 4).tolist()
    print(f"minimum-time slew {args.angle:g} deg about {axis}, K = {args.nodes}, {args.repeats} repeats")
    p = bench_ptr(q0, qf, sc, args.nodes, args.repeats)
    it = p["per_iter_ms"]
    print(f"PTR (ours, compiled): median {1e3 * p['median_s']:.1f} ms (min {1e3 * p['min_s']:.1f}, "
          f"max {1e3 * p['max_s']:.1f}; CPU median {1e3 * p['cpu_median_s']:.1f}); first call incl. "
          f"construction {1e3 * p['first_call_s']:.1f} ms")
    print(f"  tf {p['tf']:.4f} s, {p['iterations']} PTR iterations ({p['ipm_iterations']} Clarabel "
          f"iterations), converged {p['converged']}")
    print(f"  per PTR iteration: discretization {it['t_discretize']:.2f} ms, update {it['t_update']:.2f} ms, "
          f"convex solve {it['t_solve']:.2f} ms")
    print(f"  re-simulated: attitude error {p['final_attitude_error_rad']:.1e} rad, rate "
          f"{p['final_rate_rad_s']:.1e} rad/s; energy {p['energy']:.1f} J, peak power {p['peak_power']:.2f} W")
    print(f"  target <= 100 ms: {'met' if p['median_s'] <= 0.1 else 'NOT met'} (paper: 20.3 s); "
          f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores (wall times inflate under load)")
    if not args.no_peer:
        c = bench_peer(q0, qf, sc, args.nodes, args.peer_repeats)
        if c is not None:
            print(f"CasADi + IPOPT (peer): median {1e3 * c['median_s']:.1f} ms (min {1e3 * c['min_s']:.1f}; "
                  f"CPU median {1e3 * c['cpu_median_s']:.1f}), tf {c['tf']:.4f} s, success {c['success']}")
            print(f"ratio peer / PTR: {c['median_s'] / p['median_s']:.2f}x; tf PTR {p['tf']:.4f} s vs "
                  f"peer {c['tf']:.4f} s ({100 * (c['tf'] / p['tf'] - 1):+.2f} %)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
