"""gnc plot RUN: figures of a recorded run (like the paper's Figs. 11-19)."""
from __future__ import annotations


def register(sub) -> None:
    p = sub.add_parser("plot", help="plot a recorded run (attitude, rates, momenta, torques, tracking error)")
    p.add_argument("run", help="run folder (from gnc demo) or bag directory")
    p.add_argument("--plot", "--out", dest="out", default=None, help="output folder (default RUN/plots)")
    p.add_argument("--dt", type=float, default=0.1, help="tracker control step of the run [s] (default 0.1)")
    p.set_defaults(func=run)


def run(args) -> int:
    from spacecraft_gnc.cli.run_plots import plot_run
    for path in plot_run(args.run, args.out, dt=args.dt):
        print(path)
    return 0
