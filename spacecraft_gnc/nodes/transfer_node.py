"""``transfer_node``: the orbit-transfer core behind the ``SolveTransfer`` service (a thin ROS adapter).

Serves ``/gnc/solve_transfer`` (:data:`spacecraft_gnc.ros.names.SOLVE_TRANSFER`; remappable:
``--ros-args -r /gnc/solve_transfer:=/other``). Canonical units at this edge (mu = 1, r0 = 1 DU, m0 = 1,
TU = sqrt(r0^3/mu)), angles in radians; see ``msg_defs/srv/SolveTransfer.srv`` and ``docs/transfer_service.md``.

The node declares its parameters, hands each request to a
:class:`spacecraft_gnc.service.transfer_jobs.TransferJobs` (validation, cache, shared solves, the worker
pool, timeouts: ROS-free) and fills the response. The service callback is a coroutine in a reentrant
callback group on a single-threaded executor, so all job state lives in the executor thread: a pool
thread only triggers a guard condition, whose callback hands the finished solves back to the jobs.
"""
from __future__ import annotations

import sys

from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.node import Node
from rclpy.task import Future
from spacecraft_gnc_msgs.srv import SolveTransfer

from orbit_transfer.request import Limits
from spacecraft_gnc.ros import names
from spacecraft_gnc.ros.environment import check_ros_environment
from spacecraft_gnc.ros.params import ParamSpec, declare_params
from spacecraft_gnc.ros.qos import service_qos
from spacecraft_gnc.ros.runtime import run_node
from spacecraft_gnc.service.responses import fill_or_fail
from spacecraft_gnc.service.transfer_jobs import JobSettings, TransferJobs
from spacecraft_gnc.service.workers import DEFAULT_SOLVER, POOL_KINDS, start_forkserver

NODE_NAME = "transfer_node"
WATCHDOG_PERIOD = 0.5   # s between solve_timeout checks

PARAMETERS = (
    ParamSpec("workers", 2, "solves run in parallel (pool size)", 1, 64),
    ParamSpec("pool", "process", "worker pool kind: process (CPU-bound solves, no GIL) or thread",
              choices=POOL_KINDS),
    ParamSpec("cache_size", 128, "solutions kept in the LRU cache (0 = no cache)", 0, 100000),
    ParamSpec("max_pending", 1000, "requests solving or queued before new ones are refused as busy", 1, 100000),
    ParamSpec("qos_depth", 1000, "service request/response history depth (a burst beyond the DDS default "
                                 "of 10 must not be dropped)", 10, 100000),
    ParamSpec("solve_timeout", 120.0, "seconds a started solve may take before its requests fail", 0.1, 86400.0),
    ParamSpec("default_max_iterations", 0, "Newton iteration limit used when a request says 0 "
                                           "(0 = the core's default)", 0, 10000),
    ParamSpec("max_iterations_limit", 500, "largest max_iterations a request may ask for", 1, 10000),
    ParamSpec("max_trajectory_samples", 2000, "largest trajectory_samples a request may ask for", 2, 1000000),
    ParamSpec("max_radius", 1000.0, "largest final_radius accepted [DU]", 1.0, 1.0e6),
    ParamSpec("shooting_method", "auto", "auto: multiple shooting for coplanar raising, single otherwise; "
                                         "single: the paper's single shooting with the limiter (18)",
              choices=("auto", "single", "multiple")),
    ParamSpec("solver", DEFAULT_SOLVER, "module:function solving one validated request (tests plug doubles)"),
)


def limits_from(p: dict) -> Limits:
    """The request limits the parameters set (orbit_transfer.request.Limits)."""
    return Limits(default_max_iterations=p["default_max_iterations"], max_iterations=p["max_iterations_limit"],
                  max_trajectory_samples=p["max_trajectory_samples"], max_radius=p["max_radius"],
                  method=p["shooting_method"])


class TransferNode(Node):
    def __init__(self, **node_kwargs):
        super().__init__(NODE_NAME, **node_kwargs)
        p = self.params = declare_params(self, PARAMETERS)
        self.jobs = TransferJobs(JobSettings.from_params(p), limits_from(p), new_future=Future,
                                 wake=self._wake, warn=self.get_logger().warning)
        internal = MutuallyExclusiveCallbackGroup()
        self.wakeup = self.create_guard_condition(self.jobs.on_finished, callback_group=internal)
        self.watchdog = self.create_timer(WATCHDOG_PERIOD, self.jobs.check_timeouts, callback_group=internal)
        self.service = self.create_service(SolveTransfer, names.SOLVE_TRANSFER, self._on_request,
                                           qos_profile=service_qos(p["qos_depth"]),
                                           callback_group=ReentrantCallbackGroup())
        self.get_logger().info(
            f"serving {self.service.srv_name} (SolveTransfer, canonical units, radians): "
            f"{p['workers']} {p['pool']} workers, cache {p['cache_size']}, solve timeout {p['solve_timeout']} s")

    async def _on_request(self, request, response):
        answer = await self.jobs.answer(request)
        response = fill_or_fail(response, answer.outcome)
        self.get_logger().info(answer.log_line)
        return response

    def _wake(self) -> None:
        """Pool thread: run jobs.on_finished in the executor thread."""
        self.wakeup.trigger()

    def close(self) -> None:
        """Stop solving (queued work cancelled, workers terminated, awaited requests failed); log a summary.
        run_node calls it on SIGINT/SIGTERM with the context still up, so the summary reaches /rosout."""
        self.jobs.close()
        self.get_logger().info(f"shutting down: {self.jobs.summary()}")


def main(argv: list[str] | None = None) -> int:
    """Run the node until Ctrl-C (SIGINT); exit code 0 on a clean stop.

    The fork server starts before rclpy.init (:func:`workers.start_forkserver`). A SIGINT before run_node
    installs its handler (while the fork server starts or rclpy initialises) is a KeyboardInterrupt and
    also ends quietly with 0; after that, run_node's handler stops the node cleanly."""
    try:
        check_ros_environment()
        start_forkserver()
        return run_node(TransferNode, argv)
    except KeyboardInterrupt:
        return 0


if __name__ == "__main__":
    sys.exit(main())
