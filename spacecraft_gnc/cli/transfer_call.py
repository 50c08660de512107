"""``gnc transfer-call``: call the running ``transfer_node``'s SolveTransfer service (what ``ros2 service call``
would do) and print the solution.

    gnc transfer-call --radius R --thrust T --mdot M [--inclination DEG] [--raan DEG]
                      [--tangential-velocity V] [--radial-velocity V] [--formulation optimal|paper]
                      [--samples N] [--max-iterations N] [--initial-guess TF L1 L2 ...]
                      [--service NAME] [--timeout S] [--json]

Canonical units (mu = 1, r0 = 1 DU, m0 = 1); the angles are given here in degrees and sent in radians.
The node validates the request; its message is printed as is. Exit code: 0 solved, 1 the service answered
success = false, 2 no service / no answer within --timeout.
"""
from __future__ import annotations

import argparse
import math
import sys
import time

from spacecraft_gnc.ros.names import SOLVE_TRANSFER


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
    p.add_argument("--service", default=SOLVE_TRANSFER, help="service name (default %(default)s)")
    p.add_argument("--timeout", type=float, default=60.0, metavar="S",
                   help="seconds to wait for the service and its answer (default %(default)s)")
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


def call_service(request, service: str, timeout: float):
    """One call in a context of its own; returns the response, or raises TimeoutError."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from spacecraft_gnc_msgs.srv import SolveTransfer

    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        node = rclpy.create_node("gnc_transfer_call", context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        try:
            client = node.create_client(SolveTransfer, service)
            deadline = time.monotonic() + timeout
            while not client.service_is_ready():
                if time.monotonic() > deadline:
                    raise TimeoutError(f"service {service} not available after {timeout:g} s "
                                       f"(is transfer_node running, in this ROS_DOMAIN_ID?)")
                executor.spin_once(timeout_sec=0.05)
            future = client.call_async(request)
            while not future.done():
                if time.monotonic() > deadline:
                    raise TimeoutError(f"no answer from {service} within {timeout:g} s")
                executor.spin_once(timeout_sec=0.05)
            return future.result()
        finally:
            executor.shutdown()
            node.destroy_node()
    finally:
        context.try_shutdown()


def _call(args) -> int:
    from spacecraft_gnc.ros.environment import check_ros_environment
    from .common import emit_json
    check_ros_environment()
    request = build_request(args)
    t0 = time.monotonic()
    try:
        response = call_service(request, args.service, args.timeout)
    except TimeoutError as exc:
        print(f"gnc transfer-call: {exc}", file=sys.stderr)
        if args.json:
            emit_json({"success": False, "converged": False, "message": str(exc), "service": args.service})
        return 2
    wall = time.monotonic() - t0
    summary = response_summary(response)
    _print_human(summary, args.service, wall)
    if args.json:
        emit_json({**summary, "service": args.service, "wall_time": wall})
    return 0 if summary["success"] else 1
