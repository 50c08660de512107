"""``gnc montecarlo``: N dispersed closed loops of one reference (docs/montecarlo.md).

    gnc montecarlo [--schedule FILE | --reference FILE] [--runs N] [--first-seed S] [--dispersions FILE]
                   [--dt S] [--out DIR] [--workers N] [--dask [ADDR]] [--chunk N] [--backend builtin|basilisk]
                   [--plot DIR] [--worst N] [--json] [--onboard [--sensors FILE]]

The tracker is designed once on the nominal spacecraft (Table 1, or --spacecraft FILE); run S samples its
plant, sensors, actuators, initial errors and disturbances from the dispersions file with seed S
(adcs_tracker.dispersions). Runs go in chunks of --chunk seeds, each chunk stepped as one numpy batch:
in this process by default (--workers 0, the fast path), on a process pool (--workers N), or on Dask
(--dask: a LocalCluster of --workers processes on 127.0.0.1; --dask tcp://HOST:PORT: that scheduler).
Every finished chunk is written to --out (runs.jsonl, one row per run: seed, sampled values, metrics; and
reference.npz, the reference flown), so the same command resumes a stopped campaign (without --schedule /
--reference it flies the stored reference rather than planning again). ``gnc track --reference
DIR/reference.npz --dt 0.1 --dispersion-seed S`` replays run S exactly.

--onboard flies the estimator in the loop (adcs_tracker.onboard_campaign, docs/onboard.md): the sensors of
--sensors FILE (default config/sensors.yaml) replace the white measurement noise, each run's gyro and
star-tracker noise dispersed by the file's onboard_sensors section, the MEKF (datasheet values) feeding the
tracker. It prints Table 5's metrics with the estimate fed back, the estimation error, and the filter's
consistency: NEES (6 dof) and NIS (3 dof) averaged over the runs against their 95% chi-square bands
(--plot adds montecarlo_consistency.png). Chunks default to 10 runs (the filter's log per run is large).
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

DEFAULT_SCHEDULE = "schedule_default.yaml"
ONBOARD_CHUNK = 10


def register(subparsers) -> None:
    p = subparsers.add_parser("montecarlo", help="Monte Carlo campaign of dispersed closed loops",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    src = p.add_mutually_exclusive_group()
    src.add_argument("--schedule", metavar="FILE", help="pointing schedule to plan first (default: "
                                                        "config/schedule_default.yaml, the 600-s scenario)")
    src.add_argument("--reference", metavar="FILE", help="reference trajectory (.npz or .json)")
    p.add_argument("--runs", type=int, default=100, help="number of runs (seeds first-seed ...)")
    p.add_argument("--first-seed", type=int, default=0)
    p.add_argument("--dispersions", metavar="FILE", help="dispersions YAML (default config/dispersions.yaml)")
    p.add_argument("--spacecraft", metavar="FILE", help="nominal (design) spacecraft YAML (default Table 1)")
    p.add_argument("--dt", type=float, default=0.1, help="control step [s] (default 0.1, 10 Hz)")
    p.add_argument("--out", metavar="DIR", default="runs/montecarlo", help="results store (resumable)")
    p.add_argument("--workers", type=int, default=0, help="0: in this process (default); N: N processes")
    p.add_argument("--dask", nargs="?", const="local", metavar="ADDR",
                   help="run on Dask: a LocalCluster of --workers (default 2) processes, or ADDR")
    p.add_argument("--chunk", type=int, default=None, help="runs per vectorized batch (default 250; "
                                                          "10 with --onboard)")
    p.add_argument("--backend", choices=("builtin", "basilisk"), default="builtin",
                   help="plant: the built-in gyrostat (batched) or Basilisk (serial runs, needs bsk)")
    p.add_argument("--plot", metavar="DIR", help="write the histograms, CDF and error envelopes here")
    p.add_argument("--worst", type=int, default=5, help="list the seeds of the N worst runs")
    p.add_argument("--worst-by", default="q_e_max_obs", help="metric that ranks the worst runs "
                   "(default q_e_max_obs: pointing at the observation nodes; q_e_max includes node 0)")
    p.add_argument("--json", action="store_true", help="last line: the summary as one JSON object")
    p.add_argument("--onboard", action="store_true", help="sensors and the MEKF in the loop; report the "
                                                          "filter's consistency (NEES, NIS)")
    p.add_argument("--sensors", metavar="FILE", help="sensor suite YAML with --onboard (default "
                                                     "config/sensors.yaml)")
    p.set_defaults(func=_run)


def reference_for(args, sc):
    """The reference of --reference, or the plan of --schedule (default: the default schedule)."""
    from adcs_planner.reference import ReferenceTrajectory
    if getattr(args, "reference", None):
        return ReferenceTrajectory.load(args.reference)
    from adcs_planner.config_paths import find_config
    from adcs_planner.pointing import solve_pointing
    from adcs_planner.pointing_schedule import load_schedule
    from adcs_planner.pointing_schedule.validation import validate_schedule
    schedule = load_schedule(args.schedule or find_config(DEFAULT_SCHEDULE))
    validate_schedule(schedule, sc)
    print("solving the multi-target pointing OPT ...", file=sys.stderr, flush=True)
    res = solve_pointing(schedule, sc)
    return res.to_reference()


def _run(args) -> int:
    from adcs_planner.spacecraft import default_spacecraft, load_spacecraft
    from adcs_tracker.campaign import ResultsStore, make_setup, run_campaign, summarize
    from adcs_tracker.dispersions import Dispersions
    from .common import emit_json
    from .parallel import dask_map, mapper, progress_bar

    args.chunk = args.chunk if args.chunk is not None else (ONBOARD_CHUNK if args.onboard else 250)
    problem = _check_args(args, _metrics(args.onboard))
    if problem:
        print(f"gnc montecarlo: {problem}", file=sys.stderr)
        return 2
    sc = load_spacecraft(args.spacecraft) if args.spacecraft else default_spacecraft()
    disp = Dispersions.load(args.dispersions)
    stored = Path(args.out) / "reference.npz"
    if stored.exists() and not (args.reference or args.schedule):
        from adcs_planner.reference import ReferenceTrajectory
        print(f"using the campaign's reference {stored}", file=sys.stderr)
        reference = ReferenceTrajectory.load(stored)      # a re-plan may differ in the last digits
    else:
        reference = reference_for(args, sc)
    t0 = time.perf_counter()
    if args.onboard:
        from adcs_tracker.onboard_campaign import make_onboard_setup, run_onboard_seeds
        from adcs_tracker.sensors import SensorSuite
        setup, gains = make_onboard_setup(reference, sc, disp, SensorSuite.load(args.sensors), dt=args.dt)
    else:
        setup, gains = make_setup(reference, sc, disp, dt=args.dt, backend=args.backend)
    t_design = time.perf_counter() - t0
    seeds = range(args.first_seed, args.first_seed + args.runs)
    try:
        store = ResultsStore(args.out, setup.fingerprint,
                             {"dispersions": disp.source, "dt": gains.dt, "steps": gains.N, "backend": args.backend,
                              "schedule_id": reference.schedule_id, "spacecraft": sc.name,
                              "onboard": bool(args.onboard), "sensors": setup.suite.source if args.onboard else None})
    except ValueError as exc:
        print(f"gnc montecarlo: {exc}", file=sys.stderr)
        return 2
    if not stored.exists():
        reference.save(stored)
    todo = args.runs - len(store.done() & set(seeds))
    if args.dask:
        where = "dask LocalCluster" if args.dask == "local" else f"dask {args.dask}"
        ctx = dask_map(None if args.dask == "local" else args.dask, args.workers or 2)
    else:
        where = "in process" if args.workers == 0 else f"{args.workers} processes"
        ctx = mapper(args.workers)
    print(f"{args.runs} runs ({todo} to do) of {gains.N} steps at dt = {gains.dt:.4g} s, {where}, "
          f"chunks of {args.chunk}; tracker designed in {t_design:.1f} s; store {args.out}", file=sys.stderr)
    t0 = time.perf_counter()
    runner = run_onboard_seeds if args.onboard else None
    with ctx as map_unordered, progress_bar(todo, "montecarlo" + (" --onboard" if args.onboard else "")) as update:
        rows = run_campaign(setup, seeds, store, map_unordered=map_unordered, progress=update, chunk=args.chunk,
                            runner=runner)
    wall = time.perf_counter() - t0
    summary = summarize(rows, worst=args.worst, by=args.worst_by, metrics=_metrics(args.onboard))
    summary.update(wall_s=wall, runs_per_s=(todo / wall if todo else None), new_runs=todo, dt=gains.dt,
                   steps=gains.N, r_max=sc.r_max, u_max=sc.u_max, backend=args.backend, store=str(args.out))
    if args.onboard:
        from adcs_tracker.onboard_campaign import stored_consistency
        summary["consistency"] = stored_consistency(store, seeds)
    _print(summary)
    if args.plot:
        from adcs_tracker.campaign_plots import plot_campaign
        _, q_e, w_e = store.series(seeds)
        paths = plot_campaign(rows, reference.t, q_e, w_e, args.plot, sc.r_max)
        if args.onboard:
            from adcs_tracker.onboard_plots import plot_stored_consistency
            paths.append(plot_stored_consistency(store, seeds, Path(args.plot) / "montecarlo_consistency.png"))
        for path in paths:
            print(f"wrote {path}")
    if args.json:
        emit_json(summary)
    return 0


def _check_args(args, metrics) -> str | None:
    """What is wrong with the options, or None."""
    if args.worst_by not in metrics:
        return f"--worst-by: expected one of {', '.join(metrics)}"
    if args.runs < 1 or args.chunk < 1 or args.workers < 0:
        return "--runs and --chunk must be >= 1, --workers >= 0"
    if args.onboard and args.backend != "builtin":
        return "--onboard flies the builtin plant (--backend builtin)"
    if args.sensors and not args.onboard:
        return "--sensors needs --onboard"
    return None


def _metrics(onboard: bool) -> tuple:
    from adcs_tracker.batch import METRICS
    if not onboard:
        return METRICS
    from adcs_tracker.onboard_campaign import summary_metrics
    return summary_metrics()


def _print(s: dict) -> None:
    rate = f", {s['runs_per_s']:.1f} runs/s" if s.get("runs_per_s") else ""
    print(f"{s['runs']} runs ({s['new_runs']} new in {s['wall_s']:.1f} s{rate}); r_max = {s['r_max']:g} N m s")
    print(f"{'metric':22s} {'mean':>10s} {'median':>10s} {'p95':>10s} {'p99':>10s} {'max':>10s}")
    for name, m in s["metrics"].items():
        print(f"{name:22s} " + " ".join(f"{m[k]:10.4g}" for k in ("mean", "median", "p95", "p99", "max")))
    by = s.get("worst_by", "q_e_max")
    print(f"worst seeds ({by}): " + ", ".join(f"{w['seed']} ({w[by]:.4g})" for w in s.get("worst", [])))
    if "consistency" in s:
        _print_consistency(s["consistency"])


def _print_consistency(c: dict) -> None:
    for name, label in (("nees", "tick"), ("nis", "star-tracker update")):
        m = c[name]
        lo, hi = m["band"]
        print(f"{name.upper()} ({m['dof']} dof) averaged over {c['runs']} runs at each {label}: {m['mean']:.3f} over the run, "
              f"95% band {lo:.3f}-{hi:.3f} ({'inside' if m['mean_inside'] else 'OUTSIDE'}); "
              f"{100 * m['share_inside']:.1f}% of the points inside")
    print(f"star-tracker updates: {c['updates_used']} used, {c['updates_rejected']} rejected by the gate")
