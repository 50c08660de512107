"""``gnc transfer-call``: call the running ``transfer_node``'s SolveTransfer service (what ``ros2 service call``
would do) and print the solution.

    gnc transfer-call --radius R --thrust T --mdot M [--inclination DEG] [--raan DEG]
                      [--tangential-velocity V] [--radial-velocity V] [--formulation optimal|paper]
                      [--samples N] [--max-iterations N] [--initial-guess TF L1 L2 ...]
                      [--namespace NS] [--service NAME] [--timeout S] [--heartbeat-timeout S] [--action]
                      [--json]

Canonical units (mu = 1, r0 = 1 DU, m0 = 1); the angles are given here in degrees and sent in radians.
The node validates the request; its message is printed as is. Progress and errors go through the client
node's logger (stderr and /rosout); the result goes to stdout. Exit code: 0 solved, 1 the service answered
success = false, 2 no service / no answer within --timeout, 3 the server went away while solving (its node
left the graph, or its heartbeat on /diagnostics stopped: a killed node is noticed within
--heartbeat-timeout, long before DDS discovery notices), 130 interrupted (Ctrl-C: the client leaves, and
the node cancels the solve).

``--action`` sends the request as a goal of the ``solve_transfer`` action instead: a progress bar over the
Newton iterates (stage, |F|, limiter factor), and Ctrl-C cancels the goal, waiting for the node to confirm
(:mod:`.transfer_action_call`).
"""
from __future__ import annotations

import argparse
import math
import time

from spacecraft_gnc.ros.names import NAMESPACE, SOLVE_TRANSFER

HEARTBEAT_TIMEOUT = 1.5   # [s] of silence on /diagnostics from a server that published there (1 Hz): gone
EXIT_SOLVED, EXIT_FAILED, EXIT_NO_ANSWER, EXIT_SERVER_GONE, EXIT_INTERRUPTED = 0, 1, 2, 3, 130


class CallError(RuntimeError):
    """No answer: the message is the one line the caller reports."""
    code = EXIT_NO_ANSWER


class ServerGone(CallError):
    code = EXIT_SERVER_GONE


def register(subparsers) -> None:
    p = subparsers.add_parser("transfer-call", help="call the transfer_node service (SolveTransfer)",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--radius", type=float, required=True, help="final radius R [DU] (r0 = 1)")
    p.add_argument("--thrust", type=float, required=True, help="thrust T [canonical, m0 = 1]")
    p.add_argument("--mdot", type=float, required=True, help="mass-flow rate [canonical], <= 0")
    p.add_argument("--inclination", type=float, default=0.0, metavar="DEG",
                   help="target inclination [deg] (sent in rad; 0 = coplanar, 2D)")
    p.add_argument("--raan", type=float, default=0.0, metavar="DEG", help="target ascending node [deg]")
    p.add_argument("--tangential-velocity", type=float, default=0.0, metavar="V",
                   help="final tangential velocity [DU/TU]; 0 = circular at R")
    p.add_argument("--radial-velocity", type=float, default=0.0, metavar="V",
                   help="final radial velocity [DU/TU]")
    p.add_argument("--formulation", default="", help="optimal (default) or paper")
    p.add_argument("--samples", type=int, default=0, metavar="N", help="trajectory points to return (0 = none)")
    p.add_argument("--max-iterations", type=int, default=0, metavar="N", help="Newton limit (0 = node default)")
    p.add_argument("--initial-guess", type=float, nargs="+", metavar="X", default=[],
                   help="[tf, costates...] instead of the costate model")
    p.add_argument("--namespace", default=NAMESPACE, metavar="NS",
                   help="namespace a relative --service resolves in (default %(default)s; a satellite: /sat1)")
    p.add_argument("--service", default=SOLVE_TRANSFER, help="service name (default %(default)s)")
    p.add_argument("--timeout", type=float, default=60.0, metavar="S",
                   help="seconds to wait for the service and its answer (default %(default)s)")
    p.add_argument("--heartbeat-timeout", type=float, default=HEARTBEAT_TIMEOUT, metavar="S",
                   help="seconds without the server's /diagnostics before it counts as gone (default "
                        "%(default)s; 0: watch the graph only)")
    p.add_argument("--action", action="store_true",
                   help="send a goal of the solve_transfer action instead: a progress bar over the Newton "
                        "iterates, Ctrl-C cancels the solve")
    p.add_argument("--json", action="store_true", help="last line: one JSON object")
    p.set_defaults(func=_call)


def build_request(args):
    """The SolveTransfer request from the arguments (degrees -> radians here, nothing else converted)."""
    from spacecraft_gnc_msgs.srv import SolveTransfer
    req = SolveTransfer.Request()
    req.final_radius = float(args.radius)
    req.thrust = float(args.thrust)
    req.mass_flow_rate = float(args.mdot)
    req.inclination = math.radians(args.inclination)
    req.raan = math.radians(args.raan)
    req.final_tangential_velocity = float(args.tangential_velocity)
    req.final_radial_velocity = float(args.radial_velocity)
    req.formulation = str(args.formulation)
    req.initial_guess = [float(v) for v in args.initial_guess]
    if not 0 <= args.max_iterations < 2**32:
        raise SystemExit(f"gnc transfer-call: --max-iterations must be in [0, 2^32), got {args.max_iterations}")
    if not 0 <= args.samples < 2**32:
        raise SystemExit(f"gnc transfer-call: --samples must be in [0, 2^32), got {args.samples}")
    req.max_iterations = int(args.max_iterations)
    req.trajectory_samples = int(args.samples)
    return req


def response_summary(resp) -> dict:
    """A JSON-able dict of the response; keys shared with ``gnc transfer --json`` where they mean the same."""
    names = list(resp.state_names)
    times = list(resp.trajectory_time)
    states = list(resp.trajectory_states)
    width = len(names) or 1
    return {
        "success": bool(resp.success), "converged": bool(resp.success), "message": resp.message,
        "tf": float(resp.time_of_flight),
        "costates": dict(zip(resp.costate_names, (float(v) for v in resp.initial_costates))),
        "iterations": int(resp.iterations), "region": resp.region, "formulation": resp.formulation,
        "state_names": names,
        "trajectory": {"time": times,
                       "states": [states[i:i + width] for i in range(0, len(states), width)]},
    }


def _print_human(summary: dict, service: str, wall: float) -> None:
    status = "solved" if summary["success"] else "FAILED"
    print(f"{service}: {status} in {wall:.3f} s: {summary['message']}")
    if not summary["success"]:
        return
    print(f"  tf = {summary['tf']:.9g} TU, {summary['iterations']} iterations, "
          f"region {summary['region']}, formulation {summary['formulation']}")
    for name, value in summary["costates"].items():
        print(f"  {name}(0) = {value:.9g}")
    n = len(summary["trajectory"]["time"])
    if n:
        print(f"  trajectory: {n} samples of ({', '.join(summary['state_names'])})")


class ServiceCall:
    """One SolveTransfer call from a client node of its own (context, executor), which also watches the
    server: it is gone when the service leaves the graph (a node that stops cleanly) or when the server
    node's heartbeat on /diagnostics (1 Hz) has been silent for ``heartbeat_timeout`` (a killed node: DDS
    discovery only drops it after its lease, ~20 s). Use as a context manager."""

    def __init__(self, service: str, namespace: str = NAMESPACE, heartbeat_timeout: float = HEARTBEAT_TIMEOUT,
                 signal_handlers: bool = True):
        import rclpy
        from rclpy.signals import SignalHandlerOptions
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.executors import SingleThreadedExecutor
        from spacecraft_gnc_msgs.srv import SolveTransfer
        from spacecraft_gnc.ros import names
        from spacecraft_gnc.ros.qos import STATUS
        self.heartbeat_timeout = heartbeat_timeout
        self.context = rclpy.Context()
        # without rclpy's handlers Ctrl-C is a KeyboardInterrupt with the context still up (to cancel a goal)
        rclpy.init(context=self.context, signal_handler_options=(
            SignalHandlerOptions.ALL if signal_handlers else SignalHandlerOptions.NO))
        self.node = rclpy.create_node("gnc_transfer_call", namespace=namespace or "/", context=self.context)
        self.log = self.node.get_logger()
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.client = self.node.create_client(SolveTransfer, service)
        self.name = self.node.resolve_service_name(service)
        self.heard: dict[str, float] = {}            # node name -> last /diagnostics status from it
        self.node.create_subscription(DiagnosticArray, names.DIAGNOSTICS, self._on_diagnostics, STATUS)

    def __enter__(self) -> "ServiceCall":
        return self

    def __exit__(self, *exc) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()

    def _on_diagnostics(self, msg) -> None:
        now = time.monotonic()
        for status in msg.status:
            self.heard[status.name] = now

    def servers(self) -> list[str]:
        """The fully qualified names of the nodes serving the service (from the graph)."""
        out = []
        for name, namespace in self.node.get_node_names_and_namespaces():
            try:
                services = self.node.get_service_names_and_types_by_node(name, namespace)
            except Exception:  # noqa: BLE001 - the node left meanwhile
                continue
            if any(s == self.name for s, _ in services):
                out.append(f"{namespace.rstrip('/')}/{name}")
        return out

    def spin_until(self, predicate, deadline: float, what: str, check=lambda: None) -> None:
        while not predicate():
            if time.monotonic() > deadline:
                raise CallError(what)
            check()
            self.executor.spin_once(timeout_sec=0.05)

    def wait_for_server(self, kind: str, ready, deadline: float, timeout: float) -> None:
        """Spin until ``ready()`` (the ``kind``, "service" or "action", is in the graph) or CallError."""
        self.log.info(f"waiting for {kind} {self.name}")
        self.spin_until(ready, deadline, f"{kind} {self.name} not available after {timeout:g} s "
                                         f"(is transfer_node running and active, in this ROS_DOMAIN_ID?)")

    def call(self, request, timeout: float):
        """The response, or CallError / ServerGone (one line saying why)."""
        deadline = time.monotonic() + timeout
        self.wait_for_server("service", self.client.service_is_ready, deadline, timeout)
        check = self.server_check(self.client.service_is_ready)
        future = self.client.call_async(request)
        self.log.info(f"request sent to {self.name}" + (f" (served by {', '.join(check.servers)})"
                                                        if check.servers else ""))
        self.spin_until(future.done, deadline, f"no answer from {self.name} within {timeout:g} s", check)
        return future.result()

    def server_check(self, ready):
        """A check for :meth:`spin_until` that raises ServerGone when ``ready()`` turns false (the server
        left the graph) or the serving nodes' heartbeat stops; its ``servers`` are the serving nodes (asked
        of the graph again every 0.5 s while none is known)."""
        found_at = time.monotonic()

        def check():
            nonlocal found_at
            now = time.monotonic()
            if not ready():
                raise ServerGone(f"{self.name} went away while solving (its node left the graph); no answer")
            if not check.servers and now - found_at > 0.5:
                check.servers, found_at = self.servers(), now
            heard = [self.heard[s] for s in check.servers if s in self.heard]
            if self.heartbeat_timeout > 0 and heard and now - max(heard) > self.heartbeat_timeout:
                raise ServerGone(f"{self.name} went away while solving: {', '.join(check.servers)} silent on "
                                 f"/diagnostics for {now - max(heard):.1f} s (killed?); no answer")
        check.servers = self.servers()
        return check


def _call(args) -> int:
    from rclpy.executors import ExternalShutdownException
    from spacecraft_gnc.ros.environment import check_ros_environment
    from .common import emit_json
    check_ros_environment()
    request = build_request(args)
    t0 = time.monotonic()
    if args.action:
        from .transfer_action_call import ActionCall
        caller = ActionCall(args.service, args.namespace, args.heartbeat_timeout)
    else:
        caller = ServiceCall(args.service, args.namespace, args.heartbeat_timeout)
    with caller as call:
        try:
            response = call.call(request, args.timeout)
        except CallError as exc:
            call.log.error(str(exc))
            if args.json:
                emit_json({"success": False, "converged": False, "message": str(exc), "service": call.name})
            return exc.code
        except (KeyboardInterrupt, ExternalShutdownException):
            if args.action:
                call.log.warning(f"interrupted: canceling the goal: {call.cancel()}")
            else:
                call.log.warning(f"interrupted: leaving {call.name} (the node cancels the solve)")
            return EXIT_INTERRUPTED
        wall = time.monotonic() - t0
        call.log.info(f"answered in {wall:.3f} s")
        service = call.name
    summary = response_summary(response)
    _print_human(summary, service, wall)
    if args.json:
        extra = {"feedback": len(call.feedback)} if args.action else {}
        emit_json({**summary, "service": service, "wall_time": wall, **extra})
    return EXIT_SOLVED if summary["success"] else EXIT_FAILED
