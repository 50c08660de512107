"""``gnc slew``: one Minimum-Time Slew (attitude paper, III.A / IV / VI.A) from the identity attitude.

    gnc slew --axis X Y Z --angle DEG [--nodes K] [--spacecraft FILE] [--p-max W] [--e-max J]
             [--w-max RAD_S] [--json] [--plot DIR] [--save-reference FILE] [-v]

Solves the rest-to-rest minimum-time reorientation by PTR (Table 2 settings), re-integrates the nonlinear
dynamics with the FOH torque history (solve_ivp) and prints tf, energy (eq. 28), peak power (eq. 27),
iterations, J_vc, J_tr and the re-simulated final attitude error and rate. With ``--json`` the last line is
one JSON object. ``--plot DIR`` writes quaternion, rate, rotor momentum, torque, power and PTR
convergence figures; ``--save-reference FILE`` (.npz or .json) writes the ReferenceTrajectory.
"""
from __future__ import annotations

import argparse


def register(subparsers) -> None:
    p = subparsers.add_parser("slew", help="minimum-time slew about an axis (PTR)", description=__doc__,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--axis", nargs=3, type=float, metavar=("X", "Y", "Z"), required=True,
                   help="Euler axis in the body frame (normalized)")
    p.add_argument("--angle", type=float, required=True, metavar="DEG", help="rotation angle [deg]")
    p.add_argument("--nodes", "-K", type=int, default=30, metavar="K", help="temporal nodes (default 30)")
    p.add_argument("--spacecraft", metavar="FILE", help="spacecraft YAML (default: Table 1 satellite)")
    p.add_argument("--p-max", type=float, metavar="W", help="instantaneous power bound (eq. 27)")
    p.add_argument("--e-max", type=float, metavar="J", help="total energy bound (eq. 28)")
    p.add_argument("--w-max", type=float, metavar="RAD_S", help="body slew-rate bound |w| [rad/s]")
    p.add_argument("--json", action="store_true", help="last line: one JSON object")
    p.add_argument("--plot", metavar="DIR", help="write figures into DIR")
    p.add_argument("--save-reference", metavar="FILE", help="write the ReferenceTrajectory (.npz/.json)")
    p.add_argument("-v", "--verbose", action="store_true", help="log each PTR iteration")
    p.set_defaults(func=_run)


def _run(args) -> int:
    import logging
    import sys

    import numpy as np

    from adcs_planner.min_time_slew import solve_axis_angle
    from adcs_planner.spacecraft import default_spacecraft, load_spacecraft
    from .common import emit_json
    from .figures import plot_slew

    if args.verbose:
        logging.basicConfig(level=logging.DEBUG, stream=sys.stderr, format="%(name)s: %(message)s")
    if np.linalg.norm(args.axis) == 0.0:
        print("gnc slew: --axis must be a non-zero vector", file=sys.stderr)
        return 2
    if args.nodes < 3:
        print("gnc slew: --nodes must be at least 3", file=sys.stderr)
        return 2
    sc = load_spacecraft(args.spacecraft) if args.spacecraft else default_spacecraft()   # bad file: exit 2
    opts = {k: v for k, v in (("p_max", args.p_max), ("e_max", args.e_max), ("w_max", args.w_max))
            if v is not None}
    res = solve_axis_angle(args.axis, np.deg2rad(args.angle), sc, K=args.nodes, **opts)
    out = {"axis": (np.asarray(args.axis) / np.linalg.norm(args.axis)).tolist(), "angle_deg": args.angle,
           "K": args.nodes, "spacecraft": sc.name, **res.summary(), "status": res.status}
    if args.save_reference:
        out["reference"] = str(res.to_reference(schedule_id=f"slew-{args.angle:g}deg").save(args.save_reference))
    if args.plot:
        out["plots"] = [str(p) for p in plot_slew(res, sc, args.plot)]
    if args.json:
        emit_json(out)
    else:
        print(f"minimum-time slew {args.angle:g} deg about {np.round(out['axis'], 4).tolist()} "
              f"({sc.name}, K = {args.nodes})")
        print(f"  converged {res.converged} in {res.iterations} PTR iterations, {res.solve_time_s:.3f} s "
              f"(J_vc {res.J_vc:.2e}, J_tr {res.J_tr:.2e})")
        print(f"  tf {res.tf:.4f} s, energy {res.energy:.2f} J, peak power {res.peak_power:.2f} W")
        print(f"  max |u| {res.max_abs_torque:.4f} N m, max |r| {res.max_abs_momentum:.4f} N m s")
        print(f"  re-simulated: final attitude error {res.final_attitude_error_rad:.2e} rad, "
              f"final rate {res.final_rate_rad_s:.2e} rad/s")
        for key in ("reference", "plots"):
            if key in out:
                print(f"  {key}: {out[key]}")
    return 0 if res.converged else 1

