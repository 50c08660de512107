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
(both clients: :mod:`.transfer_clients`).
"""
from __future__ import annotations

import argparse
import math
import time

from spacecraft_gnc.ros.names import NAMESPACE, SOLVE_TRANSFER

from .transfer_clients import (EXIT_FAILED, EXIT_INTERRUPTED, EXIT_SOLVED, HEARTBEAT_TIMEOUT, ActionCall, CallError,
                               ServiceCall)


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


def _call(args) -> int:
    from spacecraft_gnc.ros.environment import client_lease
    # a SIGKILLed call leaves the node's graph in ~1 s: its solve is stopped. Only for this call's participant:
    # a caller in the same process (a test, a script) and what it starts later keep their environment.
    with client_lease():
        return _call_leased(args)


def _call_leased(args) -> int:
    from rclpy.executors import ExternalShutdownException
    from spacecraft_gnc.ros.environment import check_ros_environment
    from .common import emit_json
    check_ros_environment()
    request = build_request(args)
    t0 = time.monotonic()
    client = ActionCall if args.action else ServiceCall
    caller = client(args.service, args.namespace, args.heartbeat_timeout)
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
                try:
                    call.log.warning(f"interrupted: canceling the goal: {call.cancel()}")
                except KeyboardInterrupt:           # a second Ctrl-C: leave without the node's answer
                    call.log.warning("interrupted again: leaving before the node confirmed the cancel")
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
