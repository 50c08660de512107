"""``gnc transfer``: one minimum-time orbit transfer (Thorne & Hall), canonical units.

    gnc transfer --radius R --thrust T --mdot M [--inclination DEG] [--raan DEG]
                 [--tangential-velocity V] [--radial-velocity U] [--formulation optimal|paper]
                 [--method auto|single|multiple] [--max-iterations N] [--json] [--plot DIR]

Units: mu = 1, initial circular orbit r0 = 1 DU (v0 = 1 DU/TU), m0 = 1; thrust in DU/TU^2 at m0,
mdot in mass units/TU (negative), angles in degrees. ``--tangential-velocity 0`` means a circular target.
With ``--json`` the last line is one JSON object: converged, tf, costates, iterations, initial_guess,
region, formulation, dimension, method, message, fallback, transversality.
``--method single`` is the paper's single shooting with the limiter (18); the default ``auto`` uses
multiple shooting for coplanar raising (it converges over the whole Fig. 6 range) and single shooting
otherwise.
"""
from __future__ import annotations


def register(subparsers) -> None:
    p = subparsers.add_parser("transfer", help="minimum-time continuous-thrust orbit transfer (shooting)",
                              description=__doc__.split("\n\n", 1)[1] if __doc__ else None)
    p.add_argument("--radius", type=float, required=True, help="final radius R [DU] (> 0, != 1; < 1 lowers)")
    p.add_argument("--thrust", type=float, required=True, help="thrust T [canonical], a(0) = T")
    p.add_argument("--mdot", type=float, default=0.0, help="mass-flow rate [mass units/TU], <= 0 (default 0)")
    p.add_argument("--inclination", type=float, default=0.0, help="target inclination [deg] (default 0)")
    p.add_argument("--raan", type=float, default=0.0, help="target ascending node [deg] (default 0)")
    p.add_argument("--tangential-velocity", type=float, default=0.0,
                   help="final tangential velocity [DU/TU] (0 = circular, the default)")
    p.add_argument("--radial-velocity", type=float, default=0.0, help="final radial velocity [DU/TU] (default 0)")
    p.add_argument("--formulation", choices=("optimal", "paper"), default="optimal",
                   help="3D: optimal transversality (default) or the paper's lambda_y(0) = lambda_xdot(0)")
    p.add_argument("--method", choices=("auto", "single", "multiple"), default="auto",
                   help="auto (default): multiple shooting for 2D raising, else single; single: the paper's")
    p.add_argument("--max-iterations", type=int, default=60, help="Newton iterate limit (default 60)")
    p.add_argument("--json", action="store_true", help="last line: one JSON object")
    p.add_argument("--plot", metavar="DIR", default=None, help="write trajectory / thrust angle / history figures")
    p.set_defaults(func=run)


def run(args) -> int:
    from orbit_transfer import TransferRequest, solve_transfer

    from .common import emit_json
    req = TransferRequest(radius=args.radius, thrust=args.thrust, mdot=args.mdot,
                          inclination_deg=args.inclination, raan_deg=args.raan,
                          radial_velocity=args.radial_velocity, tangential_velocity=args.tangential_velocity,
                          formulation=args.formulation, method=args.method, max_iterations=args.max_iterations)
    try:
        sol = solve_transfer(req)
    except ValueError as exc:
        if args.json:
            emit_json({"converged": False, "error": str(exc)})
        else:
            print(f"gnc transfer: error: {exc}")
        return 2
    figures = []
    if args.plot:
        from orbit_transfer.plots import solution_figures
        figures = solution_figures(sol, args.plot)
    if args.json:
        out = sol.to_dict()
        out.pop("history")
        out["history_tf"] = [row["tf"] for row in sol.history]
        out["figures"] = figures
        emit_json(out)
    else:
        state = "converged" if sol.converged else "NOT converged"
        print(f"{state} in {sol.iterations} iterations ({sol.dimension}, {sol.method} shooting, "
              f"formulation {sol.formulation}, "
              f"initial guess from the {sol.region} model{', fallback ' + sol.fallback if sol.fallback else ''})")
        print(f"tf = {sol.tf:.9f} TU   |F| = {sol.residual_norm:.2e}")
        for name, value in sol.costates.items():
            print(f"  {name:12s} = {value: .9f}")
        if sol.transversality:
            print("  transversality: " + ", ".join(f"{k} = {v:.3e}" for k, v in sol.transversality.items()))
        for path in figures:
            print(f"wrote {path}")
    return 0 if sol.converged else 1
