"""One init / spin / shutdown pattern for every node of the suite: :func:`run_node`.

* The process is confined to loopback first (:func:`~spacecraft_gnc.ros.environment.check_ros_environment`).
* A bad parameter (:class:`~spacecraft_gnc.ros.params.ParamError`, raised while the node is built) ends
  the process with exit code 2 and one line ``<executable>: parameter <name>: ...`` on stderr.
* A ``--params-file`` that does not exist or is not valid YAML ends the process the same way, before
  ``rclpy.init`` would fail on it with a traceback: ``<executable>: parameter file <path>: line N: ...``.
* A managed node (:class:`~spacecraft_gnc.ros.managed.ManagedNode`) with ``autostart`` (the default)
  is configured and activated before spinning; a failed configure exits 2 with its reason.
* Python ``logging`` of the cores (``adcs_planner``, ``adcs_tracker``, ``orbit_transfer``) goes to the
  node's logger, so it reaches the console and ``/rosout``.
* SIGINT (Ctrl-C) and SIGTERM only set a flag; the executor then stops, the node's ``close()`` runs (a
  recorder closes its bag there), the node is destroyed and the process exits 0. The signal is logged as
  ``<SIGNAL>: <node.stop_message>``. SIGUSR1 prints every thread's Python stack to stderr and goes on
  (``kill -USR1 PID`` on a process that seems stuck; ``gnc`` does the same).
* The executor: rclpy's SingleThreadedExecutor by default, a MultiThreadedExecutor for ``threads > 1``, or
  ``rclpy.experimental.EventsExecutor`` for ``executor="events"`` (the lock-step loop's nodes and the
  recorder: no wait set rebuilt per callback, docs/performance_ros.md). ``GNC_EXECUTOR`` overrides it for
  benchmarks: ``default`` (each node's SingleThreaded / MultiThreaded executor, as before the
  EventsExecutor), ``events``, ``single``.
* ``-h`` / ``--help`` prints the executable's usage, its description and
  its parameters (:func:`~spacecraft_gnc.ros.params.usage_text` of the node's ``PARAMS``) and exits 0 before
  anything else: no loopback notice, no ``rclpy.init``, no node, no file.
* ``GNC_PROFILE_DIR`` set: the process runs under cProfile, written at exit to
  ``$GNC_PROFILE_DIR/<executable>-<pid>.prof`` (``python -m pstats``); docs/performance_ros.md.
"""
from __future__ import annotations

import logging
import os
import signal
import sys
from pathlib import Path
from typing import Callable

import rclpy
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor, SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions

from .environment import check_ros_environment, stacks_on_signal
from .params import ParamError, usage_text
from .peers import offer_alive

EXIT_CONFIG_ERROR = 2
SPIN_PERIOD = 0.1   # [s] how long a signal may wait for the executor to notice it
CORE_LOGGERS = ("adcs_planner", "adcs_tracker", "orbit_transfer")
EXECUTOR_VAR = "GNC_EXECUTOR"      # overrides the executor (benchmarks): default | events | single
PROFILE_VAR = "GNC_PROFILE_DIR"   # profile the node process into this folder (cProfile)


class ParamsFileError(ValueError):
    """A --params-file argument that is missing or malformed."""


def check_params_files(argv) -> None:
    """Raise ParamsFileError naming the file, the line and the problem for a bad ``--params-file``."""
    import yaml
    argv = list(argv or [])
    for i, arg in enumerate(argv[:-1]):
        if arg != "--params-file":
            continue
        path = Path(argv[i + 1])
        try:
            data = yaml.safe_load(path.read_text())
        except OSError as exc:
            raise ParamsFileError(f"parameter file {path}: {exc.strerror or exc}") from None
        except yaml.YAMLError as exc:
            mark = getattr(exc, "problem_mark", None)
            where = f"line {mark.line + 1}: " if mark is not None else ""
            raise ParamsFileError(f"parameter file {path}: {where}{getattr(exc, 'problem', None) or exc}") from None
        if not isinstance(data, dict):
            raise ParamsFileError(f"parameter file {path}: must map node names to {{ros__parameters: ...}}")
        for node, section in data.items():
            if not isinstance(section, dict) or not isinstance(section.get("ros__parameters"), dict):
                raise ParamsFileError(f"parameter file {path}: {node}: needs a 'ros__parameters' mapping")


class _NodeLogHandler(logging.Handler):
    """Python logging records -> the node's rclpy logger (console and /rosout)."""

    def __init__(self, node):
        super().__init__(logging.INFO)
        self._logger = node.get_logger()

    def emit(self, record) -> None:
        try:
            text = f"{record.name}: {record.getMessage()}"
            if record.levelno >= logging.ERROR:
                self._logger.error(text)
            elif record.levelno >= logging.WARNING:
                self._logger.warning(text)
            else:
                self._logger.info(text)
        except Exception:   # noqa: BLE001  (logging must never raise)
            pass


def forward_core_logging(node) -> logging.Handler:
    """Route the cores' Python logging to ``node``'s logger; returns the handler (to remove it)."""
    handler = _NodeLogHandler(node)
    for name in CORE_LOGGERS:
        logger = logging.getLogger(name)
        logger.addHandler(handler)
        logger.setLevel(logging.INFO)
        logger.propagate = False
    return handler


PUBLISHED_TEXT = "published counts: "


def report_published(node) -> None:
    """Log what the node sent per topic, as one JSON line (``gnc demo`` compares it with the bag)."""
    import json
    counts = getattr(node, "published_counts", None)
    if counts is not None:
        node.get_logger().info(PUBLISHED_TEXT + json.dumps(counts(), sort_keys=True))


def start_managed(node) -> None:
    """Configure and activate a managed node whose ``autostart`` is true; ParamError when configure fails."""
    from .managed import ManagedNode
    from rclpy.lifecycle import TransitionCallbackReturn
    if not isinstance(node, ManagedNode) or not node.params.get("autostart", True):
        return
    if node.trigger_configure() != TransitionCallbackReturn.SUCCESS:
        error = node.configure_error
        raise error if isinstance(error, ParamError) else ParamError(f"configure: {error}")
    node.trigger_activate()


HELP_FLAGS = ("-h", "--help")


def help_requested(argv) -> bool:
    """``-h`` or ``--help`` among the arguments (``argv[0]`` is the program). Neither is a ROS argument (a
    ``-p``/``-r`` value is one ``name:=value`` token), so they mean help also after ``--ros-args``."""
    return any(arg in HELP_FLAGS for arg in list(argv or [])[1:])


def node_specs(factory) -> tuple:
    """The parameters a node built by ``factory`` declares: its ``PARAMS`` (and ``autostart`` for a managed
    node)."""
    from .managed import AUTOSTART, ManagedNode
    specs = tuple(getattr(factory, "PARAMS", ()))
    if isinstance(factory, type) and issubclass(factory, ManagedNode):
        specs += (AUTOSTART,)
    return specs


def print_usage(factory, argv, params=None) -> None:
    """The executable's ``--help``: usage, the node module's description, its parameters."""
    module = sys.modules.get(getattr(factory, "__module__", ""), None)
    doc = (getattr(module, "__doc__", None) or "").strip().split("\n\n")[0]
    prog = Path(argv[0]).stem if argv else Path(sys.argv[0]).stem
    sys.stdout.write(usage_text(prog, doc, node_specs(factory) if params is None else tuple(params)))
    sys.stdout.flush()


def make_executor(threads: int = 1, executor: str | None = None):
    """The executor a node spins in (module docstring): ``executor`` "events" or None (single-threaded, or
    multi-threaded for threads > 1); the ``GNC_EXECUTOR`` environment variable overrides it."""
    kind = os.environ.get(EXECUTOR_VAR, "").strip() or executor or "default"
    if kind == "events":
        from rclpy.experimental import EventsExecutor
        return EventsExecutor()
    if kind == "single" or threads <= 1:
        return SingleThreadedExecutor()
    return MultiThreadedExecutor(num_threads=threads)


def run_node(factory: Callable, args=None, threads: int = 1, executor: str | None = None,
             params=None) -> int:
    """Confine to loopback, init, build the node, spin (multi-threaded when threads > 1, the EventsExecutor
    with executor="events") until SIGINT or SIGTERM, close and shut down; see the module docstring for exit
    codes and messages. ``params``: the node's ParamSpecs for ``--help`` when ``factory`` is not the node
    class (default: ``factory.PARAMS``)."""
    argv = args if args is not None else sys.argv
    if help_requested(argv):
        print_usage(factory, argv, params)
        return 0
    profile_dir = os.environ.get(PROFILE_VAR)
    if not profile_dir:
        return _run_node(factory, args, threads, executor)
    import cProfile
    profiler = cProfile.Profile()
    try:
        return profiler.runcall(_run_node, factory, args, threads, executor)
    finally:
        Path(profile_dir).mkdir(parents=True, exist_ok=True)
        profiler.dump_stats(str(Path(profile_dir) / f"{Path(sys.argv[0]).stem}-{os.getpid()}.prof"))


def _run_node(factory: Callable, args=None, threads: int = 1, executor_kind: str | None = None) -> int:
    check_ros_environment()
    argv = args if args is not None else sys.argv
    try:
        check_params_files(argv)
    except ParamsFileError as exc:
        print(f"{Path(sys.argv[0]).stem}: {exc}", file=sys.stderr)
        return EXIT_CONFIG_ERROR
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    stop: list[int] = []
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda received, _frame: stop.append(received))
    stacks_on_signal()                           # `kill -USR1 PID`: every thread's stack
    node = None
    executor = make_executor(threads, executor_kind)
    try:
        try:
            node = factory()
            forward_core_logging(node)
            node.alive_pub = offer_alive(node)        # ~/alive: its watchers see it live (ros.peers)
            # in the executor before configure makes the entities: an EventsExecutor is told of events
            # (a peer's liveliness) from the moment they exist
            executor.add_node(node)
            start_managed(node)
        except ParamError as exc:
            print(f"{Path(sys.argv[0]).stem}: {exc}", file=sys.stderr)
            return EXIT_CONFIG_ERROR
        pause = getattr(node, "spin_pause", None)     # a node's wait between executor steps (recorder)
        while not stop and rclpy.ok():
            executor.spin_once(timeout_sec=SPIN_PERIOD)
            if pause is not None:
                pause()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            if stop:
                node.get_logger().info(f"{signal.Signals(stop[0]).name}: "
                                       f"{getattr(node, 'stop_message', 'shutting down')}")
            close = getattr(node, "close", None)
            if close:
                close()
            report_published(node)
            for name in CORE_LOGGERS:
                logging.getLogger(name).handlers[:] = [h for h in logging.getLogger(name).handlers
                                                       if not isinstance(h, _NodeLogHandler)]
            executor.remove_node(node)
            node.destroy_node()
        executor.shutdown(timeout_sec=1.0)
        rclpy.try_shutdown()
    return 0
