"""``gnc``: one entry point for the offline tools and the demo.

Subcommands are modules of :mod:`spacecraft_gnc.cli`, listed in ``COMMAND_MODULES`` in the order
``gnc --help`` shows them. A module that is listed but not present yet is skipped.
"""
from __future__ import annotations

import argparse
import importlib
import sys

COMMAND_MODULES = (
    "slew", "slew_table", "pointing", "track", "montecarlo", "compare", "transfer", "transfer_sweep",
    "transfer_call", "constellation", "demo", "bag_info", "plot", "bag_repair", "sros2_policy", "view",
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


def verb_name(args) -> str:
    """``slew`` or, for a verb with actions, ``slew-table run`` (the action's dest is ``<verb>_command``)."""
    action = getattr(args, f"{args.command.replace('-', '_')}_command", None)
    return f"{args.command} {action}" if action else args.command


def input_error_line(exc: BaseException) -> str:
    """The one line a bad input file gives: ``<file>: <key>: <problem>`` (ConfigFileError's message;
    a ScheduleError's ``<field>: <problem>``; a missing file's ``<file>: <reason>``)."""
    if isinstance(exc, FileNotFoundError) and exc.filename and not isinstance(exc, ValueError):
        return f"{exc.filename}: {exc.strerror or 'no such file'}"
    return str(exc).replace("\n", " ")


def main(argv: list[str] | None = None) -> int:
    """Run one verb. A bad input file (ConfigFileError, a schedule's ScheduleError, a missing file) is
    one line ``gnc <verb>: <file>: <key>: <problem>`` on stderr and exit status 2, never a traceback."""
    from spacecraft_gnc.ros.environment import stacks_on_signal
    stacks_on_signal()                    # `kill -USR1 PID`: where a stuck verb is
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 0
    from adcs_planner.config_reader import ConfigFileError
    from adcs_planner.pointing_schedule.validation import ScheduleError
    try:
        return int(args.func(args) or 0)
    except (ConfigFileError, ScheduleError, FileNotFoundError) as exc:
        print(f"gnc {verb_name(args)}: {input_error_line(exc)}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
