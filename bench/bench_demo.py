"""Benchmark: the demo's closed loop through ROS (lock-step, 10 Hz control, the default 600-s scenario).

Prints the real-time factor of each run (sim time / wall time of the loop, from the first command to the
last state) and their median, next to the in-process cost of the same loop (plant step + tracker command,
no ROS), so the ROS transport's share is visible. Target: RTF >= 50x on this 2-core machine.

usage: python bench/bench_demo.py [--repeats N] [--dt S]
"""
from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def in_process_loop_cost(dt: float) -> tuple[float, int]:
    from adcs_planner.pointing import solve_pointing
    from adcs_planner.scenario import load_scenario
    from adcs_planner.scheduling import make_schedule
    from adcs_planner.spacecraft import default_spacecraft
    from adcs_tracker.lqr import design_tracker
    from adcs_tracker.simulate import simulate
    sc = default_spacecraft()
    schedule = make_schedule(load_scenario(), "heuristic")[0]    # what schedule_node publishes by default
    ref = solve_pointing(schedule).to_reference()
    gains = design_tracker(ref, sc, dt=dt)
    t0 = time.perf_counter()
    simulate(gains, closed_loop=True, plant_spacecraft=sc.perturbed())
    return time.perf_counter() - t0, gains.N


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--dt", type=float, default=0.1)
    args = ap.parse_args()
    import domain_coordinator
    from spacecraft_gnc.cli.demo_runner import DemoConfig, run_demo

    wall, steps = in_process_loop_cost(args.dt)
    print(f"in-process loop (no ROS): {steps} steps in {wall:.2f} s = {1e3 * wall / steps:.3f} ms/step, "
          f"RTF {steps * args.dt / wall:.0f}x")
    rtf, loop_wall = [], []
    with domain_coordinator.domain_id() as domain, tempfile.TemporaryDirectory() as tmp:
        for i in range(args.repeats):
            s = run_demo(DemoConfig(run_dir=Path(tmp) / f"run{i}", dt=args.dt, plots=False), int(domain))
            rtf.append(s["real_time_factor"])
            loop_wall.append(s["loop_wall_time_s"])
            print(f"run {i}: RTF {rtf[-1]:.1f}x, loop {loop_wall[-1]:.2f} s, "
                  f"{1e3 * loop_wall[-1] / s['steps']:.3f} ms/step, ok={s['ok']}")
    med = statistics.median(rtf)
    print(f"demo real-time factor at {1 / args.dt:.0f} Hz: median {med:.1f}x over {len(rtf)} runs "
          f"(min {min(rtf):.1f}x, max {max(rtf):.1f}x); target >= 50x: {'met' if med >= 50 else 'NOT met'}")
    print(f"ROS share of a step: {1e3 * (statistics.median(loop_wall) - wall) / steps:.3f} ms "
          f"of {1e3 * statistics.median(loop_wall) / steps:.3f} ms")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
