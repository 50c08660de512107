"""gnc demo: the main job. The six nodes as separate processes in an isolated domain, the default 600-s
multi-target scenario closed loop in lock-step, recorded as a rosbag2 (MCAP) bag; then summary.json
(Table 5 metrics from the recorded messages, counts, wall time, real-time factor) and plots."""
from __future__ import annotations

import sys
import time


def register(sub) -> None:
    p = sub.add_parser("demo", help="run the closed loop through ROS (6 nodes), record it, summarize, plot")
    p.add_argument("--run-dir", default=None, help="output folder (default runs/demo-YYYYmmdd-HHMMSS)")
    p.add_argument("--dt", type=float, default=0.1, help="tracker control step [s] (default 0.1, 10 Hz)")
    p.add_argument("--scheduler", choices=("heuristic", "greedy", "milp"), default="heuristic",
                   help="schedule of the default scenario (default: the paper's heuristic)")
    p.add_argument("--schedule", default="", help="a schedule file instead of the default scenario")
    p.add_argument("--domain-id", type=int, default=None,
                   help="ROS_DOMAIN_ID (default: a free one reserved with domain_coordinator)")
    p.add_argument("--timeout", type=float, default=1800.0, help="give up after this many seconds")
    p.add_argument("--no-plots", action="store_true", help="skip the figures")
    p.add_argument("--accept-unconverged", action="store_true",
                   help="run the loop even on a reference whose PTR solve did not converge (debugging)")
    p.add_argument("--onboard", action="store_true",
                   help="the onboard loop: plant sensors, estimator_node, the tracker fed the estimate "
                        "(docs/onboard.md); Table 5 printed beside truth feedback, with the estimation error")
    p.add_argument("--sensor-seed", type=int, default=0, help="--onboard: the sensors' and the estimator's seed")
    p.add_argument("--dispersion-seed", type=int, default=None, metavar="S",
                   help="fly Monte Carlo run S of --dispersions through ROS (the plant's dispersion_seed, the "
                        "tracker fed its measured_state); Table 5 equals gnc track --dispersion-seed S")
    p.add_argument("--dispersions", default="", metavar="FILE",
                   help="--dispersion-seed: the dispersions YAML (default config/dispersions.yaml)")
    p.add_argument("--realtime", action="store_true",
                   help="the onboard loop at wall-clock rate (plant mode:=realtime, sensors, estimator, tracker on "
                        "the estimate) while the planner solves the default scenario and a busy process runs: "
                        "sample-to-torque latency p50/p99/max and steps without a fresh torque (docs/onboard.md)")
    p.add_argument("--rate", type=float, default=10.0, help="--realtime: control rate [Hz] (default 10)")
    p.add_argument("--seconds", type=float, default=120.0, help="--realtime: length of the run [s] (default 120)")
    p.add_argument("--loop-priority", default="",
                   help="--realtime: plant, estimator and tracker at nice:N or fifo:N (SCHED_FIFO), ahead of the "
                        "planner and the busy process (raising either needs CAP_SYS_NICE); default: as started")
    p.add_argument("--no-load", action="store_true",
                   help="--realtime: the loop alone (no planner solve, no busy process): the floor")
    p.add_argument("--json", action="store_true", help="print the summary as the last line (JSON)")
    p.set_defaults(func=run)


def _domain(args):
    """--domain-id, or a free one reserved with domain_coordinator."""
    if args.domain_id is not None:
        import contextlib
        return contextlib.nullcontext(args.domain_id)
    import domain_coordinator
    return domain_coordinator.domain_id()


def run(args) -> int:
    from pathlib import Path

    from spacecraft_gnc.cli.demo_runner import DemoConfig, run_demo
    run_dir = Path(args.run_dir or time.strftime("runs/demo-%Y%m%d-%H%M%S"))
    if args.realtime:
        return _run_realtime(args, run_dir)
    config = DemoConfig(run_dir=run_dir, dt=args.dt, scheduler=args.scheduler, schedule_file=args.schedule,
                        timeout=args.timeout, plots=not args.no_plots,
                        accept_unconverged=args.accept_unconverged, onboard=args.onboard,
                        sensor_seed=args.sensor_seed, dispersion_seed=args.dispersion_seed,
                        dispersions_file=args.dispersions)
    if args.dispersion_seed is not None and (args.onboard or args.dispersion_seed < 0):
        print("gnc demo: --dispersion-seed: a seed >= 0, without --onboard (a dispersed run has its own "
              "sensor)", file=sys.stderr)
        return 2
    return _run_and_report(run_demo, config, args, "gnc demo", (RuntimeError, TimeoutError, FileExistsError))


def _run_and_report(runner, config, args, label: str, errors: tuple) -> int:
    """``runner(config, domain)`` in its domain; the summary's JSON line with --json; 0 when it is ok."""
    with _domain(args) as domain:
        try:
            summary = runner(config, int(domain))
        except errors as exc:
            print(f"{label}: failed: {exc}", file=sys.stderr)
            return 1
    if args.json:
        from .common import emit_json
        emit_json(summary)
    return 0 if summary.get("ok") else 1


def _run_realtime(args, run_dir) -> int:
    from spacecraft_gnc.cli.demo_realtime import RealtimeConfig, run_realtime
    if not (args.rate > 0 and args.seconds > 0):
        print("gnc demo: --rate and --seconds must be > 0", file=sys.stderr)
        return 2
    config = RealtimeConfig(run_dir=run_dir, rate=args.rate, seconds=args.seconds, timeout=args.timeout,
                            busy=not args.no_load, planner=not args.no_load, loop_priority=args.loop_priority)
    return _run_and_report(run_realtime, config, args, "gnc demo --realtime", (RuntimeError, OSError, ValueError))
