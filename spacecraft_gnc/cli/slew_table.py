"""``gnc slew-table``: the 8,800-slew grid of section V.A, its Table 3 fits, the estimator and Fig. 10.

    gnc slew-table run [--out FILE] [--axes N | --principal] [--angles DEG ...] [--workers N] [--dask ADDR]
    gnc slew-table fit FILE [--out FITS.csv] [--json]
    gnc slew-table estimate --from QX QY QZ QW --to QX QY QZ QW [--table FILE] [--method table|fit]
                            [--exact] [--json]
    gnc slew-table plot FILE --plot DIR [--principal-table FILE]
"""
from __future__ import annotations

import argparse


def register(subparsers) -> None:
    p = subparsers.add_parser("slew-table", help="slew-time/energy tables (V.A), fits (Table 3), estimator",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="slew_table_command", metavar="ACTION")
    p.set_defaults(func=lambda args: (p.print_help(), 0)[1])

    r = sub.add_parser("run", help="solve the grid (resumable: rows already in --out are skipped)")
    r.add_argument("--out", default="slew_table.csv", help="output CSV (appended to; default %(default)s)")
    g = r.add_mutually_exclusive_group()
    g.add_argument("--axes", type=int, default=100, help="number of equidistributed axes (default 100)")
    g.add_argument("--principal", action="store_true", help="the body x, y, z axes only (Table 3)")
    r.add_argument("--angles", type=float, nargs="+", metavar="DEG",
                   help="rotation angles [deg] (default: the paper's 88)")
    r.add_argument("--workers", type=int, default=None, help="processes (default: one per core; 0 = inline)")
    r.add_argument("--dask", metavar="ADDR", help="Dask scheduler address, e.g. tcp://host:8786")
    r.add_argument("--nodes", type=int, default=30, help="K (default 30)")
    r.add_argument("--spacecraft", metavar="FILE", help="spacecraft YAML (default: Table 1)")
    r.add_argument("--limit", type=int, help="solve at most this many of the pending jobs")
    r.add_argument("--retry-unconverged", action="store_true",
                   help="also re-solve rows of --out that did not converge (they are replaced)")
    r.add_argument("--verify", action="store_true",
                   help="also re-simulate every solution with solve_ivp (slower; not stored in the table)")
    r.add_argument("--json", action="store_true", help="last line: one JSON object")
    r.set_defaults(func=_run)

    f = sub.add_parser("fit", help="per-axis fits T = a theta^b, E = c theta + d (theta in rad)")
    f.add_argument("table")
    f.add_argument("--out", metavar="CSV", help="write the per-axis fits here")
    f.add_argument("--min-angle", type=float, default=1.0, help="fit |theta| > this [deg] (default 1)")
    f.add_argument("--json", action="store_true")
    f.set_defaults(func=_fit)

    e = sub.add_parser("estimate", help="minimum slew time and energy between two orientations")
    e.add_argument("--from", dest="q_from", type=float, nargs=4, required=True, metavar=("QX", "QY", "QZ", "QW"))
    e.add_argument("--to", dest="q_to", type=float, nargs=4, required=True, metavar=("QX", "QY", "QZ", "QW"))
    e.add_argument("--table", help="slew table CSV (default: the packaged config/slew_table.csv)")
    e.add_argument("--method", choices=("table", "fit"), default="table")
    e.add_argument("--exact", action="store_true", help="solve the Minimum-Time Slew instead of the table")
    e.add_argument("--json", action="store_true")
    e.set_defaults(func=_estimate)

    pl = sub.add_parser("plot", help="Fig. 10 (time and energy vs angle) and the axes")
    pl.add_argument("table")
    pl.add_argument("--plot", required=True, metavar="DIR")
    pl.add_argument("--principal-table", metavar="FILE", help="overlay the body-axis rows of this table")
    pl.set_defaults(func=_plot)


def _run(args) -> int:
    import os
    import sys
    from adcs_planner import slew_table as st
    from .common import emit_json
    from .parallel import mapper, progress_bar
    spacecraft = None
    if args.spacecraft:
        from adcs_planner.spacecraft import load_spacecraft
        spacecraft = load_spacecraft(args.spacecraft)
    jobs = st.grid_jobs(st.PRINCIPAL_AXES if args.principal else args.axes, args.angles)
    todo, _ = st.pending_jobs(jobs, args.out, args.retry_unconverged)
    if args.limit is not None:
        jobs = todo = todo[:args.limit]
    workers = args.workers if args.workers is not None else os.cpu_count() or 1
    if workers <= 0 or not todo:
        workers = 0                                                  # in this process
    who = f"dask {args.dask}" if args.dask else workers
    try:
        with mapper(min(workers, len(todo)), args.dask) as map_unordered, \
                progress_bar(len(todo), "slew table") as update:
            s = st.run_grid(args.out, jobs, spacecraft=spacecraft, K=args.nodes, map_unordered=map_unordered,
                            progress=update, options={"verify": bool(args.verify)},
                            retry_unconverged=args.retry_unconverged)
    except (RuntimeError, OSError) as exc:             # no dask, an unreachable scheduler, a broken pool
        print(f"gnc slew-table run: {exc}", file=sys.stderr)
        return 2
    print(f"{s.computed} solved ({s.converged} converged), {s.skipped} already in {s.path}; "
          f"{s.wall_s:.1f} s wall on {who} workers")
    if args.json:
        emit_json({**s.as_dict(), "workers": who})
    return 0


def _fit(args) -> int:
    from adcs_planner import slew_table as st
    from .common import emit_json
    table = st.SlewTable.from_csv(args.table)
    fits = st.fit_table(table, args.min_angle)
    summary = st.summarize_fits(fits)
    if args.out:
        st.write_fits(fits, args.out)
    print(f"{len(table)} rows, {int(table.converged.sum())} converged, {len(fits)} axes; "
          f"fits over |theta| > {args.min_angle:g} deg, theta in rad")
    for k, what in (("a", "T = a theta^b"), ("b", ""), ("c", "E = c theta + d"), ("d", "")):
        v = summary[k]
        if v:
            print(f"  {k}: mean {v['mean']:.4f}  min {v['min']:.4f}  max {v['max']:.4f}  std {v['std']:.4f}  {what}")
    if len(fits) <= 6:
        for f in fits:
            print(f"  axis {f.axis_id} {f.axis.round(4)}: a={f.a:.4f} b={f.b:.4f} c={f.c:.4f} d={f.d:.4f}")
    if args.json:
        emit_json({"rows": len(table), "converged": int(table.converged.sum()), "summary": summary,
                   "fits": [f.as_dict() for f in fits]})
    return 0


def _estimate(args) -> int:
    from adcs_planner import slew_table as st
    from .common import emit_json
    if args.exact:
        r = st.estimate_slew(args.q_from, args.q_to, exact=True)
    else:
        est = st.SlewEstimator.from_file(args.table) if args.table else st.default_estimator()
        r = est.estimate_detailed(args.q_from, args.q_to, method=args.method)
    print(f"rotation {r.angle_rad * 57.29577951308232:.3f} deg about {r.axis.round(4)}: "
          f"t_min {r.t_min_s:.3f} s, energy {r.energy_J:.2f} J ({r.method})")
    if args.json:
        emit_json(r.as_dict())
    return 0


def _plot(args) -> int:
    from adcs_planner import slew_table as st
    table = st.SlewTable.from_csv(args.table)
    principal = st.SlewTable.from_csv(args.principal_table) if args.principal_table else None
    for path in st.plot_table(table, args.plot, fits=st.fit_table(table), principal=principal):
        print(path)
    return 0
