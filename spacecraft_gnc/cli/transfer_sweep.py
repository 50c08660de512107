"""``gnc transfer-sweep``: the Fig. 4 costate locus and Fig. 6 iteration map over (R, S), canonical units.

    gnc transfer-sweep [--n-radius 20] [--n-s 20 | --random N --seed K] [--method auto|single]
                       [--inclination DEG [DEG ...] [--formulation optimal|paper]]
                       [--workers N | --dask ADDR] [--plot DIR] [--out FILE.json]

Each point is R (DU) and S = sqrt((R - 1) / A) (eq. 9), solved from the costate models with no
fallback and at most --max-iterations iterates; points with A < --a-min are skipped. The points run in
a process pool (--workers N, default one per core; 0 = in this process) or on a Dask cluster (--dask
ADDR), with a progress bar on stderr. The last line of stdout is one JSON summary (fraction converged,
median and worst iterations, the failed points).
"""
from __future__ import annotations

import argparse
import json
import time


def register(subparsers) -> None:
    p = subparsers.add_parser("transfer-sweep", help="Fig. 4 / Fig. 6 sweep of the transfer solver over (R, S)",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_arguments(p)
    p.set_defaults(func=run)


def add_arguments(parser: argparse.ArgumentParser) -> None:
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
    parser.add_argument("--inclination", type=float, nargs="+", default=None, metavar="DEG",
                        help="3D map: the (R, S) grid at each of these target inclinations [deg] (from the models)")
    parser.add_argument("--formulation", choices=("optimal", "paper"), default="optimal",
                        help="3D: optimal transversality (default) or the paper's lambda_y(0) = lambda_xdot(0)")
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--dask", default=None, metavar="ADDR")
    parser.add_argument("--plot", default=None, metavar="DIR")
    parser.add_argument("--out", default=None, metavar="FILE")


def run(args) -> int:
    """Sweep, summarize (one JSON line on stdout), optionally write rows and plots."""
    from orbit_transfer import sweeps

    from .parallel import mapper, progress_bar
    t0 = time.perf_counter()
    if args.inclination:
        points = sweeps.grid3d(args.n_radius, args.n_s, args.inclination)
    else:
        points = (sweeps.random_points(args.random, args.seed, args.a_min) if args.random
                  else sweeps.grid(args.n_radius, args.n_s))
    with mapper(args.workers, args.dask) as map_unordered, \
            progress_bar(len(points), "transfer sweep") as progress:
        rows = sweeps.run_sweep(points, mdot=args.mdot, a_min=args.a_min, max_iterations=args.max_iterations,
                                fallback=args.fallback, spiral_tf=args.spiral_tf, method=args.method,
                                formulation=args.formulation, map_unordered=map_unordered, progress=progress)
    summary = sweeps.summarize(rows)
    summary["seconds"] = time.perf_counter() - t0
    if args.out:
        with open(args.out, "w") as fh:
            json.dump({"summary": summary, "rows": rows}, fh, indent=1)
    if args.plot and args.inclination:
        from orbit_transfer.plots import plot_iteration_map_3d
        plot_iteration_map_3d(rows, f"{args.plot}/iteration_map_3d_{args.formulation}.png")
    elif args.plot:
        from orbit_transfer.plots import plot_iteration_map, plot_locus
        plot_locus(rows, f"{args.plot}/fig4_costate_locus.png")
        plot_iteration_map(rows, f"{args.plot}/fig6_iteration_map.png")
    print(json.dumps(summary))
    return 0
