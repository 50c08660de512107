"""``gnc``: one entry point for the offline tools and the demo.

Subcommands are modules of :mod:`spacecraft_gnc.cli`, listed in ``COMMAND_MODULES`` in the order
``gnc --help`` shows them. A module that is listed but not present yet is skipped.
"""
from __future__ import annotations

import argparse
import importlib
import sys

COMMAND_MODULES = (
    "slew", "slew_table", "pointing", "track", "transfer", "transfer_sweep", "transfer_call",
    "demo", "bag_info", "plot", "bag_repair",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="gnc",
        description="spacecraft_gnc: attitude trajectory optimization (PTR), LQR tracking, "
                    "minimum-time orbit transfers, and the ROS 2 closed-loop demo.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(f"spacecraft_gnc.cli.{name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"spacecraft_gnc.cli.{name}":
                continue
            raise
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 0
    return int(args.func(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
