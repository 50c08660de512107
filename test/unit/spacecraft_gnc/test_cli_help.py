"""Every ``gnc`` verb (and every action of a verb with actions) answers ``--help`` and ``-h`` with its usage
and exit 0, without starting ROS or writing a file; the node executables' help text (ros.runtime)."""
from __future__ import annotations

import argparse
import contextlib
import io

import pytest

from spacecraft_gnc.cli import build_parser, main
from spacecraft_gnc.ros.params import ParamSpec, usage_text
from spacecraft_gnc.ros.runtime import help_requested


def _commands(parser=None, prefix=()):
    parser = parser or build_parser()
    for action in parser._actions:                       # noqa: SLF001  (argparse keeps no public list)
        if isinstance(action, argparse._SubParsersAction):   # noqa: SLF001
            for name, sub in action.choices.items():
                yield (*prefix, name)
                yield from _commands(sub, (*prefix, name))


COMMANDS = sorted(set(_commands()))


def test_every_verb_is_found():
    verbs = {c[0] for c in COMMANDS}
    assert {"demo", "bag-info", "plot", "bag-repair", "view", "transfer-call", "slew-table"} <= verbs
    assert len(verbs) >= 15


@pytest.mark.parametrize("flag", ["--help", "-h"])
@pytest.mark.parametrize("command", COMMANDS, ids=" ".join)
def test_verb_answers_help(command, flag, tmp_path, monkeypatch):
    import rclpy
    monkeypatch.chdir(tmp_path)
    out = io.StringIO()
    with contextlib.redirect_stdout(out), pytest.raises(SystemExit) as stop:
        main([*command, flag])
    assert stop.value.code == 0
    assert out.getvalue().startswith(f"usage: gnc {' '.join(command)}"), out.getvalue()[:200]
    assert not rclpy.ok(), "--help initialised rclpy"
    assert list(tmp_path.iterdir()) == []


def test_help_flags_anywhere_but_the_program():
    assert help_requested(["plant_node", "--help"]) and help_requested(["plant_node", "-h"])
    assert help_requested(["plant_node", "--ros-args", "-p", "dt:=0.1", "--help"])
    assert not help_requested(["plant_node", "--ros-args", "-p", "dt:=0.1", "-r", "__ns:=/sat1"])
    assert not help_requested(["--help"]) and not help_requested(None)


def test_usage_lists_name_default_range_and_mode():
    specs = (ParamSpec("alpha", 10.0, "weight", low=1.0, high=1e6, read_only=False),
             ParamSpec("mode", "lockstep", "how", choices=("lockstep", "realtime")),
             ParamSpec("workers", 2, "pool", low=1, high=64), ParamSpec("label", "", "empty"))
    text = usage_text("x_node", "x_node: does x.", specs)
    rows = {line.split()[0]: line.split() for line in text.splitlines() if line.startswith("  ")}
    assert rows["alpha"][:4] == ["alpha", "10.0", "[1.0,", "1000000.0]"] and rows["alpha"][4] == "live"
    assert rows["mode"][:4] == ["mode", "lockstep", "lockstep|realtime", "read-only"]
    assert rows["workers"][:4] == ["workers", "2", "[1,", "64]"]
    assert rows["label"][:3] == ["label", "''", "-"]
    assert "use_sim_time" in rows and text.startswith("usage: x_node [-h] [--ros-args")


def test_sigusr1_prints_the_stacks_of_a_running_verb(tmp_path):
    """``kill -USR1`` on a running ``gnc`` prints where each thread is (ros.environment.stacks_on_signal) and
    the verb goes on; in-process, with stderr captured (no file descriptor), it is skipped, not an error."""
    import os
    import signal
    import subprocess
    import sys
    import time
    from spacecraft_gnc.ros.environment import stacks_on_signal
    with contextlib.redirect_stderr(io.StringIO()):
        assert stacks_on_signal() is False
    # a verb that runs for a while: the slow part stands in for a stuck one (it prints "ready" first)
    code = ("import sys, time\n"
            "import spacecraft_gnc.cli as cli\n"
            "def wait(args):\n"
            "    print('ready', flush=True)\n"
            "    time.sleep(3)\n"
            "    return 0\n"
            "real = cli.build_parser\n"
            "def parser():\n"
            "    p = real()\n"
            "    p.set_defaults(func=wait)\n"
            "    return p\n"
            "cli.build_parser = parser\n"
            "sys.exit(cli.main([]))\n")
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            cwd=tmp_path, env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)})
    assert proc.stdout.readline().strip() == "ready"
    proc.send_signal(signal.SIGUSR1)
    time.sleep(0.5)
    out, err = proc.communicate(timeout=30)
    assert proc.returncode == 0, err
    assert "most recent call first" in err and "in wait" in err
