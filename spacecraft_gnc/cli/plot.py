"""``gnc plot RUN``: figures of a recorded run (like the attitude paper's Figs. 11-19).

    gnc plot RUN [--namespace NS] [--plot DIR] [--dt S]

Every namespace of the bag that holds a run (a ``reference_trajectory`` recorded: ``/gnc``, or ``/sat1``,
``/sat2`` ... for several satellites) is plotted, into ``DIR`` (default ``RUN/plots``) when the bag holds
one run and into ``DIR/<namespace>`` when it holds several; ``--namespace`` picks one. A bag without a run
(or a namespace without one) is one line on stderr and exit code 2. The in-process loop beside the recorded
one is flown with the designs the tracker recorded (a live parameter change included, one line each on
stderr); a bag without them says so on stderr and its plots show the in-process loop of ``--dt`` and the
default weights, with no transport comparison.

A run with the estimator in the loop (``gnc demo --onboard``: ``state_estimate`` and ``attitude_estimate``
recorded) adds ``estimation_error.png`` (the attitude error per body axis, truth w.r.t. estimate, with the
filter's +-3 sigma from the covariance it published) and ``gyro_bias.png`` (the bias estimate per axis
with its +-3 sigma; the plant publishes no true bias, so there is none to draw).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path


def register(sub) -> None:
    p = sub.add_parser("plot", help="plot a recorded run (attitude, rates, momenta, torques, tracking error)",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("run", help="run folder (from gnc demo) or bag directory")
    p.add_argument("--namespace", default=None, metavar="NS",
                   help="plot only the run recorded under NS (default: every namespace holding a run)")
    p.add_argument("--plot", "--out", dest="out", default=None, help="output folder (default RUN/plots)")
    p.add_argument("--dt", type=float, default=0.1, help="tracker control step of the run [s] (default 0.1)")
    p.set_defaults(func=run)


def run(args) -> int:
    from ..bag import BagError, read_run
    from ..bag.analysis import evaluate_run, pick_namespace, run_namespaces
    from .run_plots import plot_run
    out = Path(args.out) if args.out else Path(args.run) / "plots"
    try:
        data = read_run(args.run)
        recorded = [t for t, msgs in data.items() if msgs]
        chosen = ([pick_namespace(args.run, recorded, args.namespace)] if args.namespace is not None
                  or len(run_namespaces(recorded)) <= 1 else run_namespaces(recorded))
        for ns in chosen:
            ev = evaluate_run(args.run, args.dt, namespace=ns, data=data)
            _say_designs(ns, ev.summary["designs"])
            folder = out if len(chosen) == 1 else out / ns.strip("/").replace("/", "_")
            for path in plot_run(args.run, folder, dt=args.dt, evaluation=ev, data=data):
                print(path)
    except (BagError, ValueError) as exc:
        print(f"gnc plot: {exc}", file=sys.stderr)
        return 2
    return 0


def _say_designs(namespace: str, designs: dict) -> None:
    """The designs the run was flown with (when more than one), or why they are unknown, on stderr."""
    if designs["problem"]:
        print(f"gnc plot: {namespace}: {designs['problem']}; the in-process loop is designed from --dt and "
              f"the default weights and is not compared with the recording", file=sys.stderr)
    elif len(designs["flown"]) > 1:
        for d in designs["flown"]:
            print(f"gnc plot: {namespace}: design {d['design']} ({d['controller']}, alpha {d['alpha']:g}, "
                  f"{d['reason']}) from step {d['first_step']}", file=sys.stderr)
