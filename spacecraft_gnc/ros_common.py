"""What every node of the suite shares: QoS profiles, parameter declaration, and main()."""
from __future__ import annotations

import sys
from typing import Callable

import rclpy
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor, SingleThreadedExecutor
from rclpy.qos import QoSDurabilityPolicy, QoSHistoryPolicy, QoSProfile, QoSReliabilityPolicy

from .rosenv import check_ros_environment

# Schedules and references: the last one stays available to late joiners (latched).
LATCHED = QoSProfile(history=QoSHistoryPolicy.KEEP_LAST, depth=1,
                     reliability=QoSReliabilityPolicy.RELIABLE,
                     durability=QoSDurabilityPolicy.TRANSIENT_LOCAL)
# A subscriber to a latched topic that must see every message of a burst (still gets the latched one).
LATCHED_INBOX = QoSProfile(history=QoSHistoryPolicy.KEEP_LAST, depth=100,
                           reliability=QoSReliabilityPolicy.RELIABLE,
                           durability=QoSDurabilityPolicy.TRANSIENT_LOCAL)
# State and torque streams: lock-step needs every message, and a recorder that lags behind the loop must
# still get them (a reliable writer drops samples older than its history depth).
STREAM = QoSProfile(history=QoSHistoryPolicy.KEEP_LAST, depth=1000,
                    reliability=QoSReliabilityPolicy.RELIABLE,
                    durability=QoSDurabilityPolicy.VOLATILE)
# Status and diagnostics: best to have them all, fine to miss one.
STATUS = QoSProfile(history=QoSHistoryPolicy.KEEP_LAST, depth=10,
                    reliability=QoSReliabilityPolicy.RELIABLE,
                    durability=QoSDurabilityPolicy.VOLATILE)


def declare(node, name: str, default, description: str, *, low=None, high=None, step=None,
            read_only: bool = False):
    """Declare a parameter with a description (and a range for numbers); return its value."""
    desc = ParameterDescriptor(description=description, read_only=read_only)
    if low is not None or high is not None:
        if isinstance(default, bool):
            raise TypeError("no range for a bool parameter")
        if isinstance(default, int):
            desc.integer_range = [IntegerRange(from_value=int(low), to_value=int(high), step=int(step or 1))]
        else:
            desc.floating_point_range = [FloatingPointRange(from_value=float(low), to_value=float(high),
                                                            step=float(step or 0.0))]
    return node.declare_parameter(name, default, desc).value


def run_node(factory: Callable, args=None, threads: int = 1) -> int:
    """Confine to loopback, init, spin (multi-threaded when threads > 1), shut down cleanly on Ctrl-C."""
    check_ros_environment()
    rclpy.init(args=args if args is not None else sys.argv)
    node = None
    executor = MultiThreadedExecutor(num_threads=threads) if threads > 1 else SingleThreadedExecutor()
    try:
        node = factory()
        executor.add_node(node)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            close = getattr(node, "close", None)
            if close:
                close()
            executor.remove_node(node)
            node.destroy_node()
        executor.shutdown(timeout_sec=1.0)
        rclpy.try_shutdown()
    return 0
