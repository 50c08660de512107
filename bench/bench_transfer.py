"""Bryson-Ho Earth-Mars transfer (Thorne & Hall Table 2: R = 1.525, T = 0.1405, mdot = -0.07488, canonical
units mu = 1, r0 = 1, m0 = 1), side by side in one run from the same model guess:

* ``limited_newton``: the paper's single shooting with the limiter (eq. 18), ``method="single"``, its
  shots through the compiled kernels (:mod:`orbit_transfer.compiled`, numba);
* ``multiple_shooting``: the default for 2D raising (8 segments, then a single-shooting polish);
* ``*_scipy``: the same two with every shot through scipy's DOP853 and Python right-hand sides (the
  method before the compiled kernels, ``shooting.using_engine("scipy")``);
* ``scipy_root_hybr_*``: scipy.optimize.root (MINPACK hybrd/hybrj) on the same (compiled) shooting function;
* ``scipy_solve_bvp``: scipy's collocation solver on eqs. (2)-(7) with tf as a parameter, its mesh
  started on the model guess's trajectory;
* ``heyoka_taylor``: the peer from the field. pykep 3 (ESA's trajectory toolbox, whose indirect
  low-thrust methods integrate with heyoka) is on the package index as 3.0.1 only, and that wheel does
  not import (FileNotFoundError: pykep/trajopt/gym/tops/_tops_cr3bp.json is missing from it), so the
  peer is heyoka itself: its Taylor integrator (LLVM-compiled, tol 1e-12) with its own first-order
  variational equations of eqs. (2)-(7) in (lambda_u, lambda_v), driving the same limited Newton (18)
  from the same guess. heyoka integrates and differentiates the flow; it has no boundary-value solver,
  so the Newton loop is ours. Its one-off JIT build is timed apart (``build_ms``).

A second case, a 16-revolution-class spiral (R = 14.97, S = 33.6, A = 0.0124) that single shooting
from the models does not solve within 30 iterates, compares the shooting methods and engines there.

    .venv/bin/python bench/bench_transfer.py [--repeats N] [--json]

Times are medians over N repeats of a whole solve (the model guess, every shot, and the solution).
"""
from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from orbit_transfer import TransferRequest, models, problems, solve_transfer  # noqa: E402
from orbit_transfer.dynamics import Thrust  # noqa: E402
from orbit_transfer.shooting import shoot, using_engine  # noqa: E402

R, T, MDOT = 1.525, 0.1405, -0.07488


def _median_time(fn, repeats):
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def ours(method="single", radius=R, thrust=T, mdot=MDOT, max_iterations=60):
    sol = solve_transfer(TransferRequest(radius=radius, thrust=thrust, mdot=mdot, method=method,
                                         max_iterations=max_iterations, fallback=False))
    return {"converged": sol.converged, "tf": sol.tf, "iterations": sol.iterations, "shots": sol.iterations,
            "lambda_u": sol.costates["lambda_u"], "lambda_v": sol.costates["lambda_v"]}


def scipy_engine(fn):
    """fn with every shot through scipy's DOP853 (Python right-hand sides): the method before the kernels."""
    def run():
        with using_engine("scipy"):
            return fn()
    return run


def bvp_peer(nodes: int = 41):
    from scipy.integrate import solve_bvp, solve_ivp

    from orbit_transfer import dynamics
    thrust = Thrust(T, MDOT)
    g = models.model_guess(R, T)
    tau = np.linspace(0.0, 1.0, nodes)
    start = solve_ivp(lambda t, z: dynamics.polar_rhs(z, thrust.acceleration(t)), (0.0, g.tf),
                      [1.0, 0.0, 1.0, 1.0, g.lambda_u, g.lambda_v], t_eval=tau * g.tf, rtol=1e-10, atol=1e-10)
    v_f = math.sqrt(1.0 / R)

    def rhs(s, y, p):            # d/ds with t = tf s
        return p[0] * np.array(dynamics.polar_rhs(y, T / (1.0 + MDOT * p[0] * s)))

    def bc(ya, yb, p):
        return np.array([ya[0] - 1.0, ya[1], ya[2] - 1.0, ya[3] - 1.0, yb[0] - R, yb[1], yb[2] - v_f])

    res = solve_bvp(rhs, bc, tau, start.y, p=[g.tf], tol=1e-8, max_nodes=20000)
    lam = res.sol(0.0)
    return {"converged": bool(res.success), "tf": float(res.p[0]), "iterations": None, "shots": None,
            "lambda_u": float(lam[4] / lam[3]), "lambda_v": float(lam[5] / lam[3]),
            "mesh_nodes": int(res.x.size)}


_HEYOKA = {}


def heyoka_integrator():
    """(taylor_adaptive with the variational equations, its initial variational state, build seconds),
    built once per process; None without heyoka."""
    if "ta" not in _HEYOKA:
        try:
            import heyoka as hy
        except ImportError:
            return None
        t0 = time.perf_counter()
        r, u, v, lr, lu, lv = hy.make_vars("r", "u", "v", "lr", "lu", "lv")
        a = hy.par[0] / (1.0 + hy.par[1] * hy.time)                        # a(t) = T / (m0 + mdot t)
        rho = hy.sqrt(lu * lu + lv * lv)
        system = [(r, u), (u, v * v / r - 1.0 / (r * r) + a * lu / rho), (v, -u * v / r + a * lv / rho),   # (2)-(4)
                  (lr, lu * (v * v / r - 2.0 / (r * r)) / r - lv * u * v / (r * r)),                       # (5)
                  (lu, -lr + lv * v / r), (lv, (-2.0 * lu * v + lv * u) / r)]                               # (6)-(7)
        ta = hy.taylor_adaptive(hy.var_ode_sys(system, [lu, lv], order=1), [1.0, 0.0, 1.0, 1.0, 0.4, 1.1],
                                tol=1e-12, pars=[T, MDOT], compact_mode=True)
        _HEYOKA.update(ta=ta, var0=np.array(ta.state[6:]), build=time.perf_counter() - t0)
    return _HEYOKA["ta"], _HEYOKA["var0"], _HEYOKA["build"]


def heyoka_peer(tol: float = 1e-10, max_iterations: int = 60):
    """Limited Newton (18) on heyoka's shots (Bryson-Ho, from the model guess)."""
    from orbit_transfer import dynamics
    built = heyoka_integrator()
    if built is None:
        return {"converged": False, "tf": math.nan, "iterations": None, "shots": None, "missing": "heyoka"}
    ta, var0, build = built
    g = models.model_guess(R, T)
    P = np.array([g.lambda_u, g.lambda_v, g.tf])
    v_f = math.sqrt(1.0 / R)
    thrust = Thrust(T, MDOT)
    for shots in range(1, max_iterations + 1):
        ta.time = 0.0
        ta.state[:6] = [1.0, 0.0, 1.0, 1.0, P[0], P[1]]
        ta.state[6:] = var0
        ta.propagate_until(float(P[2]))
        zf, phi = ta.state[:6], ta.state[6:].reshape(6, 2)
        F = np.array([zf[0] - R, zf[1], zf[2] - v_f])
        if np.linalg.norm(F) <= tol:
            break
        f_end = np.asarray(dynamics.polar_rhs(zf, thrust.acceleration(P[2])))
        step = -np.linalg.solve(np.column_stack([phi[:3], f_end[:3]]), F)
        P = P + step / (1.0 + np.linalg.norm(step))                          # (18)
    return {"converged": bool(np.linalg.norm(F) <= tol), "tf": float(P[2]), "iterations": shots, "shots": shots,
            "lambda_u": float(P[0]), "lambda_v": float(P[1]), "build_ms": build * 1e3}


def peer(with_jacobian: bool):
    from scipy.optimize import root
    pr = problems.polar_problem(R, 0.0, math.sqrt(1.0 / R), problems.fixed_thrust(Thrust(T, MDOT)))
    g = models.model_guess(R, T)
    P0 = np.array([g.lambda_u, g.lambda_v, g.tf])
    calls = [0]

    def fun(P):
        calls[0] += 1
        shot = shoot(pr, P)
        return (shot.residual, shot.jacobian) if with_jacobian else shot.residual

    res = root(fun, P0, jac=with_jacobian, method="hybr", options={"xtol": 1e-12})
    residual = np.linalg.norm(shoot(pr, res.x).residual)
    return {"converged": bool(res.success and residual < 1e-8), "tf": float(res.x[2]), "iterations": None,
            "shots": calls[0], "lambda_u": float(res.x[0]), "lambda_v": float(res.x[1]),
            "residual_norm": float(residual)}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    ours()  # warm-up (imports, the compiled kernels' cache)
    heyoka_integrator()  # the peer's JIT build, once, timed apart
    rows = _table("Bryson-Ho (Table 2)", (
        ("limited_newton", ours), ("multiple_shooting", lambda: ours("multiple")),
        ("limited_newton_scipy", scipy_engine(ours)), ("multiple_shooting_scipy", scipy_engine(lambda: ours("multiple"))),
        ("scipy_root_hybr_jac", lambda: peer(True)), ("scipy_root_hybr_fd", lambda: peer(False)),
        ("scipy_solve_bvp", bvp_peer), ("heyoka_taylor", heyoka_peer)), args.repeats)
    base = rows["limited_newton"]["median_ms"]
    print(f"target <= 10 ms: {'met' if base <= 10.0 else 'NOT met'} ({base:.2f} ms, median of {args.repeats}); "
          f"x{rows['limited_newton_scipy']['median_ms'] / base:.1f} faster than the scipy engine, "
          f"x{rows['scipy_solve_bvp']['median_ms'] / base:.1f} than solve_bvp; |tf - tf(scipy engine)| = "
          f"{abs(rows['limited_newton']['tf'] - rows['limited_newton_scipy']['tf']):.1e}")
    hy_row = rows["heyoka_taylor"]
    if hy_row.get("converged"):
        print(f"heyoka (the peer): {hy_row['median_ms']:.2f} ms a solve after a {hy_row['build_ms']:.0f} ms JIT build, "
              f"x{hy_row['median_ms'] / base:.1f} ours; |tf - ours| = {abs(hy_row['tf'] - rows['limited_newton']['tf']):.1e}")
    else:
        print(f"heyoka (the peer): not run ({hy_row.get('missing', 'did not converge')})")
    radius, s = 14.973496859940694, 33.59818286283781
    spiral = dict(radius=radius, thrust=(radius - 1.0) / s ** 2, mdot=0.0, max_iterations=30)
    spiral_rows = _table(f"spiral R = {radius:.2f}, S = {s:.1f} (30 iterates at most)", (
        ("limited_newton", lambda: ours("single", **spiral)), ("multiple_shooting", lambda: ours("multiple", **spiral)),
        ("multiple_shooting_scipy", scipy_engine(lambda: ours("multiple", **spiral)))),
        max(1, args.repeats // 3))
    if args.json:
        print(json.dumps({"case": "bryson-ho", "repeats": args.repeats, "results": rows, "spiral": spiral_rows}))
    return 0


def _table(title, runs, repeats):
    print(title)
    rows = {}
    for name, fn in runs:
        seconds, out = _median_time(fn, repeats)
        rows[name] = {"median_ms": seconds * 1e3, **out}
    base = rows["limited_newton"]["median_ms"]
    for name, row in rows.items():
        row["ratio_to_ours"] = row["median_ms"] / base
        shots = row["shots"] if row["shots"] is not None else "-"
        its = row["iterations"] if row["iterations"] is not None else "-"
        print(f"  {name:24s} {row['median_ms']:8.2f} ms  shots {shots:>3}  iterations {its:>3}  "
              f"tf {row['tf']:.8f}  converged {row['converged']}  x{row['ratio_to_ours']:.2f}")
    return rows


if __name__ == "__main__":
    sys.exit(main())
