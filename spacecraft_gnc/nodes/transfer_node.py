"""``transfer_node``: the orbit-transfer core behind the ``SolveTransfer`` service and action (a managed
node; a thin ROS adapter).

Serves ``solve_transfer`` (:data:`spacecraft_gnc.ros.names.SOLVE_TRANSFER`), relative to the node's
namespace: ``/gnc/solve_transfer`` by default, ``/sat1/solve_transfer`` with ``--ros-args -r __ns:=/sat1``
(or remapped on its own: ``-r solve_transfer:=/other``). Canonical units at this edge (mu = 1, r0 = 1 DU,
m0 = 1, TU = sqrt(r0^3/mu)), angles in radians; see ``msg_defs/srv/SolveTransfer.srv`` and
``docs/transfer_service.md``. The action of the same name (:mod:`spacecraft_gnc.ros.transfer_action`)
takes the same request as a goal, sends feedback for every Newton iterate and stops the solve on cancel.

Lifecycle (:class:`spacecraft_gnc.ros.managed.ManagedNode`): *configure* reads the parameters, builds the
:class:`~spacecraft_gnc.service.transfer_jobs.TransferJobs` (validation, cache, shared solves, the worker
pool, deadlines: ROS-free) and creates the service; *activate* starts answering; while *inactive* every
request is answered at once with ``success = false`` and why; *cleanup* fails what is in flight, shuts the
pool down and removes the service (once the last request in flight has been answered). ``solve_timeout``
is live (``ros2 param set``: requests arriving from then on use it); the other parameters are read-only.

Clients that go away: the service's introspection events (metadata only) name the client of each request
taken, in take order; a 0.1-s steady timer compares those clients with the ones still in the graph (the
service's reply readers) and cancels the requests of the clients that left, so a solve nobody awaits is
stopped and its worker freed; a goal goes when every action client that could have sent it has left
(:class:`~spacecraft_gnc.ros.transfer_action.GoalClients`). A SIGKILLed client leaves the graph after its
participant's lease: ~1 s for ``gnc transfer-call`` (``config/fastdds_client.xml``), DDS's 20 s otherwise.
The same timer enforces the deadlines and refreshes the health on ``/diagnostics`` (pending, running,
queued, cache hits/misses, timeouts, workers replaced, answered, refused, goals orphaned; WARN when every
worker is busy, ERROR when no solve can start).

Threading: the service callback is a coroutine in a reentrant callback group on a single-threaded executor,
so all job state lives in the executor thread: a pool thread only triggers a guard condition, whose
callback hands the finished solves back to the jobs.
"""
from __future__ import annotations

import collections
import math
import sys
import time

from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.service_introspection import ServiceIntrospectionState
from rclpy.task import Future
from service_msgs.msg import ServiceEventInfo
from spacecraft_gnc_msgs.srv import SolveTransfer

from spacecraft_gnc.ros import names
from spacecraft_gnc.ros.diagnostics import ERROR, OK, WARN
from spacecraft_gnc.ros.environment import check_ros_environment
from spacecraft_gnc.ros.managed import ManagedNode
from spacecraft_gnc.ros.params import ParamError, ParamSpec
from spacecraft_gnc.ros.qos import service_qos
from spacecraft_gnc.ros.runtime import help_requested, run_node
from spacecraft_gnc.ros.transfer_action import TransferAction
from spacecraft_gnc.service.responses import fill_or_fail
from spacecraft_gnc.service.transfer_jobs import JobSettings, TransferJobs
from spacecraft_gnc.service.transfer_request import DIRECT_BUDGET, Limits
from spacecraft_gnc.service.workers import DEFAULT_SOLVER, POOL_KINDS, start_forkserver

WATCHDOG_PERIOD = 0.1   # [s] between deadline, client and health checks (the deadlines' slack)
LEVELS = {"ok": OK, "warn": WARN, "error": ERROR}

PARAMS = (
    ParamSpec("workers", 2, "solves run in parallel (pool size)", 1, 64),
    ParamSpec("pool", "process", "worker pool kind: process (CPU-bound solves, no GIL; a stuck solve's worker "
                                 "is killed) or thread (trusted solvers only: a thread cannot be killed)",
              choices=POOL_KINDS),
    ParamSpec("cache_size", 128, "solutions kept in the LRU cache (0 = no cache)", 0, 100000),
    ParamSpec("max_pending", 1000, "requests solving or queued before new ones are refused as busy", 1, 100000),
    ParamSpec("qos_depth", 1000, "service request/response history depth (a burst beyond the DDS default "
                                 "of 10 must not be dropped)", 10, 100000),
    ParamSpec("solve_timeout", 120.0, "seconds a request may wait for a worker, and seconds a solve may run "
                                      "before its worker is killed (live: applies to new requests)",
              0.1, 86400.0, read_only=False),
    ParamSpec("default_max_iterations", 0, "Newton iteration limit used when a request says 0 "
                                           "(0 = the core's default)", 0, 10000),
    ParamSpec("max_iterations_limit", 500, "largest max_iterations a request may ask for", 1, 10000),
    ParamSpec("max_trajectory_samples", 2000, "largest trajectory_samples a request may ask for", 2, 1000000),
    ParamSpec("max_radius", 1000.0, "largest final_radius accepted [DU]", 1.0, 1.0e6),
    ParamSpec("shooting_method", "auto", "auto: multiple shooting for coplanar raising, single otherwise; "
                                         "single: the paper's single shooting with the limiter (18)",
              choices=("auto", "single", "multiple")),
    ParamSpec("direct_budget", DIRECT_BUDGET, "seconds of the direct method (CasADi + IPOPT) for a 3D request "
              "the homotopy leaves without an extremal or with a longer one; 0 (default): never (keep below "
              "solve_timeout)", 0.0, 86400.0),
    ParamSpec("solver", DEFAULT_SOLVER, "module:function solving one validated request (tests plug doubles)"),
)


def limits_from(p: dict) -> Limits:
    """The request limits the parameters set (spacecraft_gnc.service.transfer_request.Limits)."""
    return Limits(default_max_iterations=p["default_max_iterations"], max_iterations=p["max_iterations_limit"],
                  max_trajectory_samples=p["max_trajectory_samples"], max_radius=p["max_radius"],
                  method=p["shooting_method"], direct_budget=p["direct_budget"])


def _gid(values) -> bytes:
    return bytes(v & 0xFF for v in values)


class ClientWatch:
    """Which client sent each request taken, and whether that client is still in the graph.

    rclpy gives a service callback no request header, so the client of a request comes from the service's
    introspection events: rcl publishes a REQUEST_RECEIVED event (client GID, sequence number) as it takes
    each request, and the callback starts in the same executor step, so the n-th ticket taken is the n-th
    event (a single-threaded executor keeps both in take order). A client is gone when its GID, once seen
    among the service's reply readers (``rr<service>Reply``), is no longer there, or when it has not shown
    up there ``UNSEEN_GRACE`` after its request (a client that left within ~0.1 s, before the node's graph
    listed it). The second rule needs the graph to use that naming, which the node checks by finding its
    own reply writer there; with another RMW's naming no client is ever taken for gone."""

    MAX_UNMATCHED = 100000
    UNSEEN_GRACE = 3.0      # [s] the node's graph lists a new client within ~0.1 s here

    def __init__(self, node: ManagedNode, service, resolved: str, depth: int):
        self.node, self.reply_topic = node, f"rr{resolved}Reply"
        self.unmatched: collections.deque = collections.deque()     # tickets awaiting their event
        self.owner: dict[object, bytes] = {}                        # ticket in flight -> client GID
        self.since: dict[object, float] = {}                        # ticket -> when its client was named
        self.seen: set[bytes] = set()
        self.naming_checked = False
        service.configure_introspection(node.steady, service_qos(depth), ServiceIntrospectionState.METADATA)
        node.subscription(SolveTransfer.Event, f"{resolved}/_service_event", self._on_event, service_qos(depth),
                          callback_group=node.internal)

    def take(self) -> object:
        ticket = object()
        if len(self.unmatched) >= self.MAX_UNMATCHED:     # events lost for good: start over
            self.unmatched.clear()
        self.unmatched.append(ticket)
        return ticket

    def done(self, ticket) -> None:
        self.owner.pop(ticket, None)
        self.since.pop(ticket, None)

    def _on_event(self, event) -> None:
        if event.info.event_type == ServiceEventInfo.REQUEST_RECEIVED and self.unmatched:
            ticket = self.unmatched.popleft()
            if ticket in self.node.in_flight:
                self.owner[ticket] = _gid(event.info.client_gid)
                self.since[ticket] = time.monotonic()

    def gone(self) -> list:
        """The tickets in flight whose client has left the graph."""
        if not self.owner:
            return []
        graph = self.node
        live = {_gid(info.endpoint_gid) for info in graph.get_subscriptions_info_by_topic(self.reply_topic,
                                                                                          no_mangle=True)}
        self.seen = (self.seen | live) & (live | set(self.owner.values()))
        if not self.naming_checked:
            self.naming_checked = bool(graph.get_publishers_info_by_topic(self.reply_topic, no_mangle=True))
        late = time.monotonic() - self.UNSEEN_GRACE
        return [t for t, gid in self.owner.items() if gid not in live and
                (gid in self.seen or (self.naming_checked and self.since[t] < late))]


class TransferNode(ManagedNode):
    PARAMS = PARAMS
    stop_message = "stopping the solves"

    def __init__(self):
        super().__init__(names.TRANSFER_NODE)
        self.jobs: TransferJobs | None = None
        self.service = None
        self.action: TransferAction | None = None
        self.goal_stats: collections.Counter = collections.Counter()
        self.watch: ClientWatch | None = None
        self.in_flight: set = set()          # tickets of the requests being answered
        self._retiring = False               # cleanup: remove the service once nothing is in flight
        self.internal = MutuallyExclusiveCallbackGroup()
        self.wakeup = self.create_guard_condition(self._on_wake, callback_group=self.internal)

    # -- lifecycle ---------------------------------------------------------------------------------------------
    def configure(self, p: dict) -> None:
        try:
            self.jobs = TransferJobs(JobSettings.from_params(p), limits_from(p), new_future=Future,
                                     wake=self.wakeup.trigger, warn=self.get_logger().warning,
                                     stats=self.jobs.stats if self.jobs is not None else None)
        except (ImportError, AttributeError) as exc:
            raise ParamError(f"parameter solver: cannot load {p['solver']!r}: {exc}") from None
        self._retiring = False
        if self.service is None:
            self.service = self.create_service(SolveTransfer, names.SOLVE_TRANSFER, self._on_request,
                                               qos_profile=service_qos(p["qos_depth"]),
                                               callback_group=ReentrantCallbackGroup())
        self.service_name = self.resolve_service_name(names.SOLVE_TRANSFER)
        if self.action is None:
            self.action = TransferAction(self, ReentrantCallbackGroup())
        try:
            self.watch = ClientWatch(self, self.service, self.service_name, p["qos_depth"])
        except Exception as exc:  # noqa: BLE001 - serving matters more than noticing clients that leave
            self.watch = None
            self.get_logger().warning(f"no service introspection ({exc}): a client that goes away is not noticed")
        self.timer(WATCHDOG_PERIOD, self._tick, callback_group=self.internal)
        self._report()

    def activate(self) -> None:
        p = self.params
        self.get_logger().info(
            f"serving {self.service_name} (SolveTransfer service and action, canonical units, radians): "
            f"{p['workers']} {p['pool']} workers, cache {p['cache_size']}, solve timeout {p['solve_timeout']} s")

    def waiting_for(self) -> str:
        return f"SolveTransfer requests on {self.service_name} (service and action)"

    def deactivate(self) -> None:
        self.get_logger().info("inactive: new requests are refused (requests already taken are answered)")

    def cleanup(self) -> None:
        self._teardown("node cleaned up (lifecycle cleanup)")

    def on_shutdown(self, state):
        result = super().on_shutdown(state)
        self._teardown("node shutting down (lifecycle shutdown)")
        return result

    def close(self) -> None:
        """Stop solving (queued work cancelled, workers killed, awaited requests failed); log a summary.
        run_node calls it on SIGINT/SIGTERM with the context still up, so the summary reaches /rosout."""
        if self.jobs is not None:
            self.jobs.close()
            self.get_logger().info(f"shutting down: {self.jobs.summary()}")

    def _teardown(self, why: str) -> None:
        if self.jobs is not None:
            self.jobs.close(why)
            self.get_logger().info(f"{why}: {self.jobs.summary()}")
        self.watch = None
        self._retiring = True
        self._retire_service()

    def _retire_service(self) -> None:
        """Destroy the service and the action, but only with no request or goal in flight: the executor
        still has to send their answers through them."""
        if self._retiring and not self.in_flight and (self.service is not None or self.action is not None):
            if self.service is not None:
                self.destroy_service(self.service)
            if self.action is not None:
                self.action.destroy()
            self.service, self.action, self._retiring = None, None, False

    def stats_goal(self, key: str) -> None:
        self.goal_stats[key] += 1

    def after_request(self) -> None:
        """A request or goal was answered: once the last is out, a retiring service can go."""
        if self._retiring and not self.in_flight:
            self.wakeup.trigger()

    # -- live parameters ---------------------------------------------------------------------------------------
    def validate_live(self, name: str, value) -> None:
        if name == "solve_timeout" and not (isinstance(value, float) and math.isfinite(value) and value > 0):
            raise ParamError(f"parameter solve_timeout: must be a finite number of seconds > 0, got {value!r}")

    def apply_live(self, name: str, value) -> None:
        if name == "solve_timeout" and self.jobs is not None:
            self.jobs.set_solve_timeout(value)

    # -- requests ----------------------------------------------------------------------------------------------
    async def _on_request(self, request, response):
        ticket = self.watch.take() if self.watch is not None else object()
        self.in_flight.add(ticket)
        try:
            if self.active and self.jobs is not None and not self.jobs.closed:
                answer = await self.jobs.answer(request, ticket)
            else:
                answer = self.jobs.refuse(request, self.refusal())
            self.get_logger().info(answer.log_line)
            return fill_or_fail(response, answer.outcome)
        finally:
            self.in_flight.discard(ticket)
            if self.watch is not None:
                self.watch.done(ticket)
            self.after_request()               # destroy the service after this response is sent

    def refusal(self) -> str:
        if self._retiring or self.jobs is None or self.jobs.closed:
            return f"{self.get_fully_qualified_name()} is shutting down its service; not solving"
        return (f"{self.get_fully_qualified_name()} is inactive: not solving (activate it: "
                f"ros2 lifecycle set {self.get_fully_qualified_name()} activate)")

    def _on_wake(self) -> None:
        """Guard condition: finished solves from a pool thread, or a service to remove."""
        if self.jobs is not None:
            self.jobs.on_finished()
        self._retire_service()

    def _tick(self) -> None:
        if self.jobs is None:
            return
        if self.watch is not None:
            for ticket in self.watch.gone():
                if self.jobs.cancel(ticket, "the client went away"):
                    self.get_logger().info("a client went away: its request was cancelled")
        if self.action is not None:
            for _ in range(self.action.cancel_orphans()):
                self.stats_goal("goals_orphaned")
                self.get_logger().info("a goal's client went away: its goal was cancelled")
        self.jobs.check_timeouts()
        self._report()

    def _report(self) -> None:
        level, message = self.jobs.condition()
        values = {**self.jobs.health_values(), "goals": self.goal_stats["goals"],
                  "goals_canceled": self.goal_stats["goals_canceled"],
                  "goals_orphaned": self.goal_stats["goals_orphaned"]}
        if self.active:
            self.health.set(LEVELS[level], message or "active", **values)
        else:
            self.health.update(**values)


def main(argv: list[str] | None = None) -> int:
    """Run the node until Ctrl-C (SIGINT); exit code 0 on a clean stop, 2 on a bad parameter.

    The fork server starts before rclpy.init (:func:`workers.start_forkserver`). A SIGINT before run_node
    installs its handler (while the fork server starts or rclpy initialises) is a KeyboardInterrupt and
    also ends quietly with 0; after that, run_node's handler stops the node cleanly."""
    if help_requested(argv if argv is not None else sys.argv):
        return run_node(TransferNode, argv)          # the usage, before the fork server or ROS
    try:
        check_ros_environment()
        start_forkserver()
        return run_node(TransferNode, argv)
    except KeyboardInterrupt:
        return 0


if __name__ == "__main__":
    sys.exit(main())
