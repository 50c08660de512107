"""Benchmark: deadlines of the onboard loop at wall-clock rate (``gnc demo --realtime`` at each rate).

For each control rate (default 10 Hz and 50 Hz), one run of ``--seconds`` (default 120): the plant in
``mode:=realtime`` with its sensors, estimator_node, the tracker on the estimate; the planner solves the
default scenario's 601-node problem from the loop's start (schedule_node builds the schedule, the planner
solves it), and one CPU-bound process runs beside it
(spacecraft_gnc.cli.demo_realtime). Prints per rate the sample-to-torque latency (p50, p99, max), the control
steps with no fresh torque and the late torques, where the time goes (the plant's step work, the estimator's
marker-to-estimate wall time and its filter's wall and CPU time, the tracker's state-to-torque wall and CPU
time), the planner's solve, and the load average at the end. One more run at each rate puts the loop's
processes ahead of the planner and the busy process (SCHED_FIFO priority 10, where permitted): the share
of the latency that is waiting for a core.

Targets (issue list, docs/onboard.md): at 10 Hz, 0 steps without a fresh torque and p99 <= 20 ms; 50 Hz
reported. The node processes import this tree (its root is put first on PYTHONPATH).

usage: python bench/bench_realtime.py [--rate HZ ...] [--seconds S] [--priority fifo:N|nice:N] [--runs-dir DIR] [--json]

Each run's folder (node logs, summary.json) stays under ``--runs-dir`` (default runs/bench_realtime/).

With ``--json`` the last line is one JSON object: {"seconds", "load_before", "load_after",
"rates": {"10": {"latency": {...}, "missing", "steps", "late", "stages", "planner", "load_average"}, ...}}.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))


def measure(rate: float, seconds: float, run_dir: Path, priority: str = "") -> dict:
    """One real-time run at ``rate`` [Hz] for ``seconds`` (the loop's processes at ``priority``): its figures."""
    import domain_coordinator
    from spacecraft_gnc.cli.demo_realtime import RealtimeConfig, run_realtime
    config = RealtimeConfig(run_dir=run_dir, rate=rate, seconds=seconds, loop_priority=priority)
    with domain_coordinator.domain_id() as domain:
        s = run_realtime(config, int(domain))
    plant = s["plant"]
    return {"latency": s["stages"]["latency"], "missing": plant.get("missing"), "steps": plant.get("steps"),
            "late": plant.get("rejected_step"), "unmatched": plant.get("latency_unmatched"), "stages": s["stages"], "planner": s["planner"],
            "load_average": s["load_average"], "ok": s["ok"], "rate_hz": rate, "loop_priority": priority}


def can_raise_priority() -> bool:
    """Whether this process may lower nice values (root, or CAP_SYS_NICE)."""
    try:
        caps = int(next(line for line in Path("/proc/self/status").read_text().splitlines()
                        if line.startswith("CapEff:")).split()[1], 16)
    except (OSError, StopIteration, ValueError):
        return os.geteuid() == 0
    return bool(caps & (1 << 23))               # CAP_SYS_NICE


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rate", type=float, nargs="+", default=[10.0, 50.0], help="control rates [Hz]")
    ap.add_argument("--seconds", type=float, default=120.0, help="length of each run [s]")
    ap.add_argument("--priority", default="fifo:10",
                    help="one more run at each rate with plant, estimator and tracker at this priority (nice:N "
                         "or fifo:N; ahead of the planner and the busy process: how much of the latency is waiting "
                         "for a core); empty, or without CAP_SYS_NICE: not run")
    ap.add_argument("--runs-dir", type=Path, default=REPO / "runs" / "bench_realtime",
                    help="where each run's folder (node logs, summary.json) goes")
    ap.add_argument("--json", action="store_true", help="last line: one JSON object")
    args = ap.parse_args(argv)
    os.environ["PYTHONPATH"] = os.pathsep.join([str(REPO), *filter(None, [os.environ.get("PYTHONPATH")])])
    load_before = os.getloadavg()[0]
    rates, runs = {}, args.runs_dir / time.strftime("%Y%m%d-%H%M%S")
    plan = [(rate, "") for rate in args.rate]
    if args.priority and can_raise_priority():
        plan += [(rate, args.priority) for rate in args.rate]
    for rate, priority in plan:
        key = f"{rate:g}" + (f" {priority}" if priority else "")
        for attempt in (1, 2):       # a bring-up can time out on a loaded machine: once more, said so
            try:
                rates[key] = {**measure(rate, args.seconds, runs / f"{key.replace(' ', '-').replace(':', '')}-{attempt}", priority),
                              "attempts": attempt}
                break
            except (RuntimeError, TimeoutError) as exc:
                print(f"{rate:g} Hz, attempt {attempt}: {exc}", flush=True)
                if attempt == 2:
                    raise
    for name, r in rates.items():
        lat = r["latency"]
        print(f"{name}: latency p50 {lat['p50_ms']:.2f} / p99 {lat['p99_ms']:.2f} / max {lat['max_ms']:.2f} ms "
              f"over {lat['count']:.0f} steps; no fresh torque {r['missing']} of {r['steps']} (late {r['late']}); "
              f"planner {r['planner']['state'] or 'no result'}; load {r['load_average'][0]:.2f}", flush=True)
    out = {"seconds": args.seconds, "load_before": load_before, "load_after": os.getloadavg()[0], "rates": rates}
    if args.json:
        from spacecraft_gnc.cli.common import emit_json
        emit_json(out)
    return 0 if all(r["ok"] for r in rates.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
