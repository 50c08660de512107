"""``gnc bag-repair RUN``: restore a bag whose recorder was killed or whose disk filled up.

    gnc bag-repair RUN [--json]

The MCAP file of a killed writer (or of a recorder that stopped on a refused write, exit code 1) has no
summary, index or footer and there is no metadata.yaml. Every
message in a chunk that reached the disk (the recorder flushes one every flush_period) is written again,
with its schema (message definition), channel and QoS metadata, into a complete bag with a regenerated
metadata.yaml. The original file is kept as ``<name>.mcap.damaged``. A complete bag is left alone.
"""
from __future__ import annotations

import argparse


def register(subparsers) -> None:
    p = subparsers.add_parser("bag-repair", help="restore the index and metadata.yaml of a killed recording",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("run", metavar="RUN", help="run folder (holding the bag) or the bag directory")
    p.add_argument("--json", action="store_true", help="last line: one JSON object")
    p.set_defaults(func=_run)


def _run(args) -> int:
    import sys
    from ..bag import BagError, repair_bag, verify_bag
    from .common import emit_json
    try:
        report = repair_bag(args.run)
        check = verify_bag(report["path"])
    except BagError as exc:
        print(f"gnc bag-repair: {exc}", file=sys.stderr)
        return 2
    report["verified"] = check["agree"]
    report["problems"] = check["problems"]
    if args.json:
        emit_json(report)
    elif not report["repaired"]:
        print(f"{report['path']}: {report['reason']} ({report['recovered']} messages); nothing to do")
    else:
        topics = ", ".join(f"{t}: {n}" for t, n in report["topics"].items())
        print(f"{report['path']}: recovered {report['recovered']} messages [{topics}]")
        print(f"  original kept as {report['original']} ({report['original_bytes']} bytes)")
        print(f"  both readers: {'agree' if check['agree'] else 'DISAGREE: ' + '; '.join(check['problems'])}")
    return 0 if check["agree"] else 1
