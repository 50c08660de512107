"""One init / spin / shutdown pattern for every node of the suite: :func:`run_node`.

* The process is confined to loopback first (:func:`~spacecraft_gnc.ros.environment.check_ros_environment`).
* A bad parameter (:class:`~spacecraft_gnc.ros.params.ParamError`, raised while the node is built) ends
  the process with exit code 2 and one line ``<executable>: parameter <name>: ...`` on stderr.
* SIGINT (Ctrl-C) and SIGTERM only set a flag; the executor then stops, the node's ``close()`` runs (a
  recorder closes its bag there), the node is destroyed and the process exits 0. The signal is logged as
  ``<SIGNAL>: <node.stop_message>``.
"""
from __future__ import annotations

import signal
import sys
from pathlib import Path
from typing import Callable

import rclpy
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor, SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions

from .environment import check_ros_environment
from .params import ParamError

EXIT_CONFIG_ERROR = 2
SPIN_PERIOD = 0.1   # [s] how long a signal may wait for the executor to notice it


def run_node(factory: Callable, args=None, threads: int = 1) -> int:
    """Confine to loopback, init, build the node, spin (multi-threaded when threads > 1) until SIGINT or
    SIGTERM, close and shut down; see the module docstring for exit codes and messages."""
    check_ros_environment()
    rclpy.init(args=args if args is not None else sys.argv, signal_handler_options=SignalHandlerOptions.NO)
    stop: list[int] = []
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda received, _frame: stop.append(received))
    node = None
    executor = MultiThreadedExecutor(num_threads=threads) if threads > 1 else SingleThreadedExecutor()
    try:
        try:
            node = factory()
        except ParamError as exc:
            print(f"{Path(sys.argv[0]).stem}: {exc}", file=sys.stderr)
            return EXIT_CONFIG_ERROR
        executor.add_node(node)
        while not stop and rclpy.ok():
            executor.spin_once(timeout_sec=SPIN_PERIOD)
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
            executor.remove_node(node)
            node.destroy_node()
        executor.shutdown(timeout_sec=1.0)
        rclpy.try_shutdown()
    return 0
