"""Start node processes the way a user would (their console scripts), and always reap them by PID.

Used by the test fixtures and by ``gnc demo``. Each process gets the loopback-only ROS environment with an
explicit domain id (:func:`spacecraft_gnc.ros.environment.ros_environment`) and its own process group, so stopping
it (SIGINT, then SIGTERM, then SIGKILL) also stops anything it started, and nothing else.
"""
from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from .environment import ros_environment


def ros_args(params_file: str | Path | None = None, **params) -> list[str]:
    """The ``--ros-args`` part of a node's command line (for ``ProcessGroup.start(..., ros_args=...)``):
    a parameter file, then ``-p name:=value`` for each parameter (bools as true/false, lists as YAML
    lists with strings quoted)."""
    args = ["--params-file", str(params_file)] if params_file is not None else []
    for name, value in params.items():
        args += ["-p", f"{name}:={_param_text(value)}"]
    return args


def _param_text(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(f"'{v}'" if isinstance(v, str) else _param_text(v) for v in value) + "]"
    return str(value)


def executable(name: str) -> str:
    """Path of one of our console scripts, next to this interpreter (the venv's bin/)."""
    candidate = Path(sys.executable).parent / name
    if candidate.exists():
        return str(candidate)
    found = shutil.which(name)
    if not found:
        raise FileNotFoundError(f"executable {name!r} not found (is the package installed? run `make setup`)")
    return found


@dataclass
class NodeProcess:
    name: str
    popen: subprocess.Popen
    log_path: Path | None = None
    _log_file: object = field(default=None, repr=False)

    @property
    def pid(self) -> int:
        return self.popen.pid

    def alive(self) -> bool:
        return self.popen.poll() is None

    def log_text(self) -> str:
        if self.log_path and self.log_path.exists():
            return self.log_path.read_text(errors="replace")
        return ""

    def signal(self, sig: int) -> None:
        if self.alive():
            try:
                os.killpg(self.popen.pid, sig)
            except ProcessLookupError:
                pass

    def stop(self, timeout: float = 10.0) -> int | None:
        """SIGINT (clean shutdown, like Ctrl-C), then SIGTERM, then SIGKILL; always waits (reaps)."""
        for sig, wait in ((signal.SIGINT, timeout), (signal.SIGTERM, 3.0), (signal.SIGKILL, 3.0)):
            if not self.alive():
                break
            self.signal(sig)
            try:
                self.popen.wait(wait)
            except subprocess.TimeoutExpired:
                continue
        rc = self.popen.wait(5.0) if self.alive() else self.popen.returncode
        if self._log_file is not None:
            self._log_file.close()
            self._log_file = None
        return rc


class ProcessGroup:
    """The node processes of one run: started one by one, stopped together in reverse order."""

    def __init__(self, domain_id: int, log_dir: str | Path | None = None, extra_env: dict | None = None):
        self.domain_id = int(domain_id)
        self.log_dir = Path(log_dir) if log_dir else None
        self.extra_env = dict(extra_env or {})
        self.processes: list[NodeProcess] = []

    def start(self, exe: str, *args: str, name: str | None = None, ros_args: list[str] | None = None,
              env: dict | None = None) -> NodeProcess:
        name = name or exe
        cmd = [executable(exe), *args]
        if ros_args:
            cmd += ["--ros-args", *ros_args]
        full_env = ros_environment(self.domain_id, {**os.environ, **self.extra_env, **(env or {})})
        log_file, log_path = None, None
        if self.log_dir:
            self.log_dir.mkdir(parents=True, exist_ok=True)
            log_path = self.log_dir / f"{name}.log"
            log_file = open(log_path, "ab")
        popen = subprocess.Popen(cmd, env=full_env, stdin=subprocess.DEVNULL,
                                 stdout=log_file or subprocess.DEVNULL, stderr=subprocess.STDOUT,
                                 start_new_session=True)
        proc = NodeProcess(name, popen, log_path, log_file)
        self.processes.append(proc)
        return proc

    def check_alive(self) -> None:
        dead = [p for p in self.processes if not p.alive()]
        if dead:
            p = dead[0]
            tail = "\n".join(p.log_text().splitlines()[-20:])
            raise RuntimeError(f"{p.name} (pid {p.pid}) exited with code {p.popen.returncode}\n{tail}")

    def stop_all(self, timeout: float = 10.0) -> dict[str, int | None]:
        codes = {}
        for proc in reversed(self.processes):
            codes[proc.name] = proc.stop(timeout)
        return codes

    def __enter__(self) -> "ProcessGroup":
        return self

    def __exit__(self, *exc) -> None:
        self.stop_all()


def wait_for(predicate, timeout: float, interval: float = 0.05, what: str = "condition"):
    """Poll ``predicate`` until it returns a truthy value (returned) or raise TimeoutError."""
    deadline = time.monotonic() + timeout
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() > deadline:
            raise TimeoutError(f"timed out after {timeout:.1f} s waiting for {what}")
        time.sleep(interval)
