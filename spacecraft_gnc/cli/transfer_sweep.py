"""``gnc transfer-sweep``: the Fig. 4 costate locus and Fig. 6 iteration map over (R, S), canonical units.

    gnc transfer-sweep [--n-radius 20] [--n-s 20 | --random N --seed K] [--method auto|single]
                       [--workers N | --dask ADDR] [--plot DIR] [--out FILE.json]

Each point is R (DU) and S = sqrt((R - 1) / A) (eq. 9), solved from the costate models with no
fallback and at most --max-iterations iterates; points with A < --a-min are skipped. The last line of
stdout is one JSON summary (fraction converged, median and worst iterations, the failed points).
"""
from __future__ import annotations

import argparse


def register(subparsers) -> None:
    from orbit_transfer import sweeps
    p = subparsers.add_parser("transfer-sweep", help="Fig. 4 / Fig. 6 sweep of the transfer solver over (R, S)",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sweeps.add_arguments(p)
    p.set_defaults(func=sweeps.run)
