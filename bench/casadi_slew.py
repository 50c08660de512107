"""The peer a user would pick instead of PTR: CasADi + IPOPT direct transcription of the Minimum-Time Slew.

Same problem as :func:`adcs_planner.min_time_slew.solve_min_time_slew`: eqs. 9-16 with the gyrostat
dynamics of eq. 3 built symbolically in CasADi from the :class:`Spacecraft`'s numbers, K nodes, free final
time (objective tf, eq. 9), |u_i| <= u_max (14), |r_i| <= r_max (13), rest-to-rest boundary conditions
(15-16) with the rotors at rest at t0, SLERP initial guess (as section VI) with zero rates, momenta and
torques.

Two transcriptions:
- ``"trapezoidal"`` (default, what a CasADi user would typically write, and the faster of the two here):
  trapezoidal collocation x_{k+1} - x_k = h/2 (f_k + f_{k+1});
- ``"foh"``: multiple shooting, controls first-order hold between nodes (eq. 41) and the
  dynamics integrated over each interval by fixed-step RK4 (``n_sub`` steps), the discrete model of PTR.

Variables are scaled (u by u_max, r by r_max, w by a rate scale, tf by 10 s); IPOPT with MUMPS, exact
Hessian, adaptive barrier update and tol 1e-6 (the monotone default converged ~5x faster on the 60 deg
slew but to a 0.5 % longer local optimum).

The NLP is built once per (spacecraft, K, transcription) with the boundary quaternions as parameters and
re-solved; ``solve_time_s`` is the IPOPT call only (build excluded).
"""
from __future__ import annotations

import math
import time

import numpy as np

from adcs_planner.quaternion import IDENTITY, quat_to_axis_angle, error_quaternion, slerp
from adcs_planner.slew_time import eigenaxis_inertia_torque
from adcs_planner.spacecraft import load_spacecraft
from adcs_planner.state import MOMENTUM, QUAT, RATE

_CACHE: dict = {}


def _dynamics(sc):
    """x_dot = f(x, u) of eq. 3 as a CasADi SX function (q scalar-last, eq. 10-12)."""
    import casadi as ca
    x = ca.SX.sym("x", 11)
    u = ca.SX.sym("u", 4)
    q, w, r = x[QUAT], x[RATE], x[MOMENTUM]
    J = ca.DM(np.asarray(sc.J))
    J_inv = ca.DM(np.asarray(sc.J_inv))
    A_r = ca.DM(np.asarray(sc.A_r))
    wx, wy, wz = w[0], w[1], w[2]
    Om = ca.vertcat(ca.horzcat(0, wz, -wy, wx),                                   # Omega(w), eq. 4
                    ca.horzcat(-wz, 0, wx, wy),
                    ca.horzcat(wy, -wx, 0, wz),
                    ca.horzcat(-wx, -wy, -wz, 0))
    q_dot = 0.5 * ca.mtimes(Om, q)                                                # eq. 10
    w_dot = -ca.mtimes(J_inv, ca.cross(w, ca.mtimes(J, w) + ca.mtimes(A_r, r)) + ca.mtimes(A_r, u))  # eq. 11
    return ca.Function("f", [x, u], [ca.vertcat(q_dot, w_dot, u)])                # eq. 12: r_dot = u


def _interval_foh(f, n_sub: int):
    """x_{k+1} = F(x_k, u_k, u_{k+1}, h): RK4 with n_sub steps and linearly interpolated u (eq. 41)."""
    import casadi as ca
    x = ca.SX.sym("x", 11)
    u0 = ca.SX.sym("u0", 4)
    u1 = ca.SX.sym("u1", 4)
    h = ca.SX.sym("h")
    dt = h / n_sub
    xs = x
    for i in range(n_sub):
        s0, s1 = i / n_sub, (i + 1) / n_sub
        ua, ub = (1 - s0) * u0 + s0 * u1, (1 - s1) * u0 + s1 * u1
        um = 0.5 * (ua + ub)
        k1 = f(xs, ua)
        k2 = f(xs + 0.5 * dt * k1, um)
        k3 = f(xs + 0.5 * dt * k2, um)
        k4 = f(xs + dt * k3, ub)
        xs = xs + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return ca.Function("F", [x, u0, u1, h], [xs])


def _scales(sc) -> tuple[np.ndarray, float, float]:
    """Variable scaling: x = Sx * x_bar, u = u_max * u_bar, tf = St * tf_bar (IPOPT converges far faster)."""
    tau = sc.u_max * np.abs(sc.A_r).sum(axis=1)
    w_s = float(np.max(np.sqrt(tau / np.diag(sc.J))))     # ~ peak rate of a 1 rad eigenaxis slew
    Sx = np.r_[np.ones(4), w_s * np.ones(3), sc.r_max * np.ones(4)]
    return Sx, float(sc.u_max), 10.0


def _build(sc, K: int, transcription: str, n_sub: int, ipopt_options: dict | None):
    import casadi as ca
    f = _dynamics(sc)
    Sx, Su, St = _scales(sc)
    Xb = ca.SX.sym("X", 11, K)
    Ub = ca.SX.sym("U", 4, K)
    tfb = ca.SX.sym("tf")
    P = ca.SX.sym("p", 8)                                    # [q_initial, q_final]
    X = ca.diag(ca.DM(Sx)) @ Xb
    U = Su * Ub
    h = St * tfb / (K - 1)
    if transcription == "foh":
        F = _interval_foh(f, n_sub).map(K - 1)
        defects = F(X[:, :-1], U[:, :-1], U[:, 1:], ca.repmat(h, 1, K - 1)) - X[:, 1:]
    elif transcription == "trapezoidal":
        fk = f.map(K)(X, U)
        defects = X[:, :-1] + 0.5 * h * (fk[:, :-1] + fk[:, 1:]) - X[:, 1:]
    else:
        raise ValueError(f"unknown transcription {transcription!r} (foh or trapezoidal)")
    defects = ca.diag(ca.DM(1.0 / Sx)) @ defects
    bc = ca.vertcat(Xb[QUAT, 0] - P[:4], Xb[RATE.start:MOMENTUM.stop, 0],         # eq. 15 (rotors at rest at t0)
                    Xb[QUAT, K - 1] - P[4:8], Xb[RATE, K - 1])   # eq. 16
    g = ca.vertcat(ca.vec(defects), bc)
    w = ca.vertcat(ca.vec(Xb), ca.vec(Ub), tfb)
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
            "ipopt.tol": 1e-6, "ipopt.max_iter": 1000, "ipopt.mu_strategy": "adaptive"}
    opts.update(ipopt_options or {})
    solver = ca.nlpsol("min_time_slew", "ipopt", {"x": w, "p": P, "f": tfb, "g": g}, opts)
    big = 1e3
    lbx = np.concatenate([np.tile(np.r_[-1.5 * np.ones(4), -big * np.ones(3), -np.ones(4)], K),
                          -np.ones(4 * K), [1e-3]])        # eqs. 13-14 in scaled units (column-major vec)
    ubx = np.concatenate([np.tile(np.r_[1.5 * np.ones(4), big * np.ones(3), np.ones(4)], K),
                          np.ones(4 * K), [100.0]])
    n_g = g.shape[0]
    return {"solver": solver, "lbx": lbx, "ubx": ubx, "lbg": np.zeros(n_g), "ubg": np.zeros(n_g), "K": K,
            "scales": (Sx, Su, St)}


def _guess(sc, q0, qf, K: int, scales) -> np.ndarray:
    """SLERP attitudes, zero rates/momenta/torques (section VI); tf from the eigenaxis double integrator."""
    s = np.linspace(0.0, 1.0, K)
    Q = slerp(q0, qf, s)
    if np.dot(Q[-1], qf) < 0:                                 # keep the path ending exactly at +qf
        Q = -Q
    X = np.zeros((11, K))
    X[QUAT] = Q.T
    axis, angle = quat_to_axis_angle(error_quaternion(q0, qf))
    J_n, tau_n = eigenaxis_inertia_torque(axis, sc)
    tf0 = max(2.0 * math.sqrt(max(float(angle), 1e-3) * J_n / tau_n), 0.1)
    return np.concatenate([X.ravel(order="F"), np.zeros(4 * K), [tf0 / scales[2]]])     # (X = 0 but q)


def get_solver(spacecraft=None, K: int = 30, transcription: str = "trapezoidal", n_sub: int = 4,
               ipopt_options: dict | None = None):
    """The built NLP (cached); returns (spacecraft, build dict, build time [s] or 0 if cached)."""
    sc = spacecraft if spacecraft is not None else load_spacecraft()
    key = (sc.key(), K, transcription, n_sub, tuple(sorted((ipopt_options or {}).items())))
    if key in _CACHE:
        return sc, _CACHE[key], 0.0
    t0 = time.perf_counter()
    built = _build(sc, K, transcription, n_sub, ipopt_options)
    built["build_time_s"] = time.perf_counter() - t0
    _CACHE[key] = built
    return sc, built, built["build_time_s"]


def solve_casadi_slew(q0, qf, spacecraft=None, K: int = 30, transcription: str = "trapezoidal", n_sub: int = 4,
                      ipopt_options: dict | None = None) -> dict:
    """Minimum-time rest-to-rest slew q0 -> qf (scalar-last) by CasADi + IPOPT.

    Returns dict(tf, solve_time_s, success, status, iterations, energy, peak_power, build_time_s, t, x, u)."""
    sc, b, _ = get_solver(spacecraft, K, transcription, n_sub, ipopt_options)
    q0 = np.asarray(q0, float) / np.linalg.norm(q0)
    qf = np.asarray(qf, float) / np.linalg.norm(qf)
    if np.dot(q0, qf) < 0:                                     # the shorter way round (q and -q agree)
        qf = -qf
    w0 = _guess(sc, q0, qf, K, b["scales"])
    solver = b["solver"]
    t0 = time.perf_counter()
    sol = solver(x0=w0, p=np.concatenate([q0, qf]), lbx=b["lbx"], ubx=b["ubx"], lbg=b["lbg"], ubg=b["ubg"])
    solve_time = time.perf_counter() - t0
    stats = solver.stats()
    w = np.asarray(sol["x"]).ravel()
    Sx, Su, St = b["scales"]
    X = w[:11 * K].reshape(K, 11) * Sx                         # column-major vec of (11, K) = rows per node
    U = w[11 * K:15 * K].reshape(K, 4) * Su
    tf = float(w[-1]) * St
    t = np.linspace(0.0, tf, K)
    power = np.sum(np.abs(U * X[:, MOMENTUM]), axis=1) / sc.J_r   # eq. 27 integrand at the nodes
    energy = float(np.sum(0.5 * (power[1:] + power[:-1]) * np.diff(t)))   # eq. 28, trapezoid
    return {"tf": tf, "solve_time_s": solve_time, "success": bool(stats.get("success", False)),
            "status": str(stats.get("return_status", "")), "iterations": int(stats.get("iter_count", -1)),
            "energy": energy, "peak_power": float(power.max()), "build_time_s": b["build_time_s"],
            "transcription": transcription, "K": K, "t": t, "x": X, "u": U}


def _main(argv=None) -> int:
    import argparse
    from adcs_planner.quaternion import axis_angle_to_quat
    p = argparse.ArgumentParser(description="CasADi/IPOPT minimum-time slew (the peer of gnc slew)")
    p.add_argument("--axis", type=float, nargs=3, default=[0.3, -0.5, 0.8])
    p.add_argument("--angle", type=float, default=60.0, help="[deg]")
    p.add_argument("--nodes", type=int, default=30)
    p.add_argument("--transcription", choices=("foh", "trapezoidal"), default="trapezoidal")
    p.add_argument("--repeats", type=int, default=5)
    a = p.parse_args(argv)
    qf = axis_angle_to_quat(np.array(a.axis), math.radians(a.angle))
    times = []
    for _ in range(a.repeats):
        r = solve_casadi_slew(IDENTITY, qf, K=a.nodes, transcription=a.transcription)
        times.append(r["solve_time_s"])
    print(f"casadi/ipopt ({a.transcription}, K={a.nodes}): tf = {r['tf']:.4f} s, success {r['success']} "
          f"({r['status']}, {r['iterations']} iterations), build {r['build_time_s']:.2f} s, "
          f"solve median {1e3 * float(np.median(times)):.1f} ms over {a.repeats}, energy {r['energy']:.2f} J")
    return 0


if __name__ == "__main__":
    raise SystemExit(_main())
