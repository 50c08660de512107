"""Inclined orbit lowering (R < 1 with i != 0, circular and non-circular targets; canonical units mu = 1,
r0 = 1, m0 = 1), which the core refused before ('radius: ... coplanar targets only'): the homotopy in
inclination from the coplanar lowering (the paper's reversal), both transversality formulations.

Checked three ways: re-simulation of the reported costates with LSODA (not the solver's DOP853) onto
the target; the optimal formulation's transversality k.L = 0; and an independent direct solve, a
Hermite-Simpson collocation NLP in CasADi/IPOPT (thrust direction as a control with |u| <= 1, tf free,
started from a naive spiral, not from our answer), which must find the same minimum time to the
discretization error and nothing shorter than the optimal formulation's extremal. Slow (IPOPT solves)."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from orbit_transfer import TransferRequest, dynamics, problems, solve_transfer
from orbit_transfer.dynamics import Thrust

pytestmark = pytest.mark.slow

CASES = {
    "circular-15deg": dict(radius=0.6, thrust=0.1405, mdot=-0.07488, inclination_deg=15.0),
    "elliptic-10deg": dict(radius=0.6, thrust=0.1405, mdot=-0.07488, inclination_deg=10.0,
                           tangential_velocity=1.25, radial_velocity=-0.03),
    "elliptic-20deg-raan": dict(radius=0.7, thrust=0.2, mdot=-0.05, inclination_deg=20.0, raan_deg=40.0,
                                tangential_velocity=1.15),
}


def _resimulate(sol):
    c, req = sol.costates, sol.request
    thrust = Thrust(req.thrust, req.mdot)
    z0 = [1, 0, 0, 0, 1, 0] + [c[name] for name in problems.CARTESIAN_COSTATE_NAMES]
    out = solve_ivp(lambda t, z: dynamics.cartesian_rhs(z, thrust.acceleration(t)), (0.0, sol.tf), z0,
                    method="LSODA", rtol=1e-12, atol=1e-12)
    return out.y[:3, -1], out.y[3:6, -1]


def direct_min_time(req: TransferRequest, tf_guess: float, intervals: int = 80) -> float:
    """Minimum tf by Hermite-Simpson collocation (CasADi + IPOPT), from a naive spiral guess."""
    import casadi as ca
    v_f = req.tangential_velocity or math.sqrt(1.0 / req.radius)
    k = problems.orbit_normal(math.radians(req.inclination_deg), math.radians(req.raan_deg))
    h_t = k * req.radius * v_f
    opti = ca.Opti()
    n = intervals
    X = opti.variable(6, 2 * n + 1)          # nodes and midpoints
    U = opti.variable(3, 2 * n + 1)
    tf = opti.variable()

    def f(x, u, t):
        r = x[0:3]
        a = req.thrust / (1.0 + req.mdot * t)
        return ca.vertcat(x[3:6], -r / ca.norm_2(r) ** 3 + a * u)
    h = tf / n
    for i in range(n):
        t0 = i * h
        x0, xm, x1 = X[:, 2 * i], X[:, 2 * i + 1], X[:, 2 * i + 2]
        f0, fm, f1 = f(x0, U[:, 2 * i], t0), f(xm, U[:, 2 * i + 1], t0 + h / 2), f(x1, U[:, 2 * i + 2], t0 + h)
        opti.subject_to(x1 == x0 + h / 6 * (f0 + 4 * fm + f1))
        opti.subject_to(xm == (x0 + x1) / 2 + h / 8 * (f0 - f1))
    for j in range(2 * n + 1):
        opti.subject_to(ca.sumsqr(U[:, j]) <= 1.0)
    opti.subject_to(X[:, 0] == ca.DM([1, 0, 0, 0, 1, 0]))
    rf, vf = X[0:3, -1], X[3:6, -1]
    opti.subject_to(ca.cross(rf, vf) == ca.DM(h_t))
    opti.subject_to(ca.sumsqr(rf) == req.radius ** 2)                  # with h: v_t = |h| / R
    opti.subject_to(ca.dot(rf, vf) / req.radius == req.radial_velocity)
    opti.subject_to(opti.bounded(0.3 * tf_guess, tf, 3.0 * tf_guess))
    opti.minimize(tf)
    # naive start: the radius shrinking linearly along a circle in the initial plane, retrograde thrust
    s = np.linspace(0.0, 1.0, 2 * n + 1)
    radius = 1.0 + (req.radius - 1.0) * s
    theta = np.cumsum(np.r_[0.0, np.diff(s)] * tf_guess / radius ** 1.5)
    speed = radius ** -0.5
    opti.set_initial(X, np.vstack([radius * np.cos(theta), radius * np.sin(theta), 0 * s,
                                   -speed * np.sin(theta), speed * np.cos(theta), 0 * s]))
    opti.set_initial(U, np.vstack([np.sin(theta), -np.cos(theta), 0 * s]))
    opti.set_initial(tf, tf_guess)
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "max_iter": 3000, "tol": 1e-10})
    return float(opti.solve().value(tf))


@pytest.mark.parametrize("name", list(CASES))
def test_inclined_lowering_reaches_the_target_and_is_the_minimum(name):
    fields = CASES[name]
    optimal = solve_transfer(TransferRequest(**fields))
    paper = solve_transfer(TransferRequest(**fields, formulation="paper"))
    for sol in (optimal, paper):
        assert sol.converged and sol.iterations <= 60, (sol.formulation, sol.iterations, sol.message)
        assert sol.costates["lambda_x"] == -1.0                     # lowering: lambda_x(0) < 0
        r, v = _resimulate(sol)
        h = np.cross(r, v)
        v_t = fields.get("tangential_velocity", 0.0) or math.sqrt(1.0 / fields["radius"])
        k = problems.orbit_normal(math.radians(fields["inclination_deg"]), math.radians(fields.get("raan_deg", 0.0)))
        assert np.linalg.norm(r) == pytest.approx(fields["radius"], abs=1e-7)
        assert r @ v / np.linalg.norm(r) == pytest.approx(fields.get("radial_velocity", 0.0), abs=1e-7)
        assert h == pytest.approx(k * fields["radius"] * v_t, abs=1e-7)
    assert abs(optimal.transversality["k_dot_L0"]) < 1e-9 and abs(optimal.transversality["k_dot_Lf"]) < 1e-7
    assert optimal.tf <= paper.tf + 1e-9                               # the paper's condition is a restriction
    direct = direct_min_time(optimal.request, tf_guess=1.2 * optimal.tf)
    print(f"\n{name}: optimal tf {optimal.tf:.8f} ({optimal.iterations} iterates), paper {paper.tf:.6f} "
          f"({paper.iterations}), direct collocation {direct:.8f}")
    assert direct == pytest.approx(optimal.tf, rel=1e-5)


def test_inclined_lowering_refused_by_the_papers_single_shooting_only():
    with pytest.raises(ValueError, match="^method"):
        solve_transfer(TransferRequest(**CASES["circular-15deg"], method="single"))
