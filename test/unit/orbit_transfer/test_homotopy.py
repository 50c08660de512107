"""3D targets straight from the costate models (orbit_transfer.homotopy), Thorne & Hall's Table 3 case
(R = 5, T = 0.1, mdot = -0.05; canonical units mu = 1, r0 = 1, m0 = 1). Before the homotopy these took
97 (polar ellipse, paper), 92 (optimal), 129 / 122 (i = 120) iterates through the fallbacks; the paper
reached its polar ellipse in 18 from its 45 deg solution, not from the models."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from orbit_transfer import TransferRequest, dynamics, problems, solve_transfer
from orbit_transfer.dynamics import Thrust

TABLE3 = dict(radius=5.0, thrust=0.1, mdot=-0.05)
POLAR_ELLIPSE = dict(inclination_deg=90.0, tangential_velocity=0.4)


def _close(value, printed: str, units: float = 1.0):
    decimals = len(printed.split(".")[1])
    assert abs(value - float(printed)) <= units * 10.0 ** -decimals + 1e-15, (value, printed)


def _resimulated_end(sol):
    """Integrate eqs. (19)-(30) from the reported costates with LSODA (not the solver's DOP853)."""
    c, req = sol.costates, sol.request
    thrust = Thrust(req.thrust, req.mdot)
    z0 = [1, 0, 0, 0, 1, 0] + [c[name] for name in problems.CARTESIAN_COSTATE_NAMES]
    out = solve_ivp(lambda t, z: dynamics.cartesian_rhs(z, thrust.acceleration(t)), (0.0, sol.tf), z0,
                    method="LSODA", rtol=1e-12, atol=1e-12)
    return out.y[:3, -1], out.y[3:6, -1]


def _assert_on_target(sol, inclination, v_t):
    r, v = _resimulated_end(sol)
    h = np.cross(r, v)
    k = problems.orbit_normal(math.radians(inclination), 0.0)
    assert np.linalg.norm(r) == pytest.approx(5.0, abs=1e-7)
    assert r @ v / np.linalg.norm(r) == pytest.approx(0.0, abs=1e-7)
    assert h == pytest.approx(k * 5.0 * v_t, abs=1e-7)


def test_table3_polar_ellipse_paper_from_the_models():
    """The paper's printed answer (its Table 3, i = 90 column), reached without its 45 deg solution."""
    sol = solve_transfer(TransferRequest(**TABLE3, **POLAR_ELLIPSE, formulation="paper"))
    assert sol.converged and sol.fallback is None and sol.region != "user"
    assert sol.iterations <= 30, sol.iterations                  # paper: 18 from the 45 deg solution
    c = sol.costates
    for name, printed in (("lambda_y", "-0.161830"), ("lambda_z", "0.353082"), ("lambda_ydot", "1.550567"),
                          ("lambda_zdot", "0.827519")):
        _close(c[name], printed)
    _close(sol.tf, "14.437969")
    assert {row["stage"].split(" ")[0] for row in sol.history} <= {"homotopy", "single-shooting-polish"}
    _assert_on_target(sol, 90.0, 0.4)


def test_table3_polar_ellipse_optimal_from_the_models():
    from_45 = solve_transfer(TransferRequest(**TABLE3, inclination_deg=45.0))
    via_45 = solve_transfer(TransferRequest(**TABLE3, **POLAR_ELLIPSE, initial_guess=from_45))
    sol = solve_transfer(TransferRequest(**TABLE3, **POLAR_ELLIPSE))
    assert sol.converged and sol.iterations <= 30 and sol.fallback is None
    assert sol.tf == pytest.approx(via_45.tf, abs=1e-8)                # the same transfer by another path
    assert sol.tf < 14.437969 - 3.0                                      # the paper's condition costs 3.3 TU
    assert abs(sol.transversality["k_dot_Lf"]) < 1e-8
    _assert_on_target(sol, 90.0, 0.4)


@pytest.mark.parametrize("inclination", [60.0, 90.0, 120.0])
@pytest.mark.parametrize("formulation", ["paper", "optimal"])
def test_circular_targets_from_the_models(inclination, formulation):
    """Within 30 iterates from the models alone; the answer re-simulates onto the target and equals
    multiple shooting from the solution 15 deg closer (another path) to 1e-8 in tf. (The paper's
    formulation has more than one extremal at 120 deg: single shooting from 105 deg lands on
    tf = 12.763, this branch is 15.549; the optimal formulation's 11.097 is below both.)"""
    sol = solve_transfer(TransferRequest(**TABLE3, inclination_deg=inclination, formulation=formulation))
    assert sol.converged and sol.fallback is None and sol.iterations <= 30, (sol.iterations, sol.message)
    _assert_on_target(sol, inclination, math.sqrt(1 / 5.0))
    near = solve_transfer(TransferRequest(**TABLE3, inclination_deg=inclination - 15.0, formulation=formulation))
    other = solve_transfer(TransferRequest(**TABLE3, inclination_deg=inclination, formulation=formulation,
                                           initial_guess=near))
    assert other.converged and other.tf == pytest.approx(sol.tf, abs=1e-8)
    if formulation == "optimal":
        assert abs(sol.transversality["k_dot_L0"]) < 1e-10
    else:
        assert sol.costates["lambda_y"] == sol.costates["lambda_xdot"]


def test_a_failure_is_reported_within_the_budget():
    """Bryson-Ho to i = 57.3 deg, optimal, which the homotopy does not reach: not converged within the
    request's budget (10 x max_iterations, or ``budget``), no fallback after it, no corrector longer
    than max_iterations (about a second of shots for the 600 iterates of the default)."""
    for max_iterations, budget in ((1, None), (2, None), (5, 7), (60, 40), (60, None)):
        sol = solve_transfer(TransferRequest(radius=1.525, thrust=0.1405, mdot=-0.07488, budget=budget,
                                             inclination_deg=math.degrees(1.0), max_iterations=max_iterations))
        total = budget if budget is not None else 10 * max_iterations
        assert sol.iterations <= total and sol.iterations == len(sol.history)
        assert not sol.converged and sol.message.startswith("homotopy") and sol.fallback is None


def test_the_papers_method_stays_within_its_budget():
    """method single keeps the paper's single shooting and the old fallbacks, all within budget
    (10 x max_iterations unless given); with max_iterations 1 it used to raise IndexError."""
    for max_iterations in (1, 3):
        sol = solve_transfer(TransferRequest(radius=1.525, thrust=0.1405, mdot=-0.07488, method="single",
                                             inclination_deg=math.degrees(1.0), max_iterations=max_iterations))
        assert not sol.converged and sol.iterations <= 10 * max_iterations
    sol = solve_transfer(TransferRequest(radius=1.525, thrust=0.1405, mdot=-0.07488, method="single",
                                         inclination_deg=math.degrees(1.0), budget=25))
    assert sol.iterations <= 25
    with pytest.raises(ValueError, match="^budget"):
        solve_transfer(TransferRequest(**TABLE3, budget=0))


@pytest.mark.parametrize("formulation", ["paper", "optimal"])
def test_inclined_non_circular_lowering(formulation):
    """R = 0.6, i = 10 deg, v_t = 1.25, u = -0.03 (refused before: lowering was coplanar only): from the
    coplanar lowering (the paper's reversal) by the homotopy; lambda_x(0) = -1 as the lowering's
    lambda_r(0); the answer re-simulates onto the target. The direct (CasADi) check is in
    test/e2e/test_transfer_inclined_lowering.py."""
    fields = dict(radius=0.6, thrust=0.1405, mdot=-0.07488, inclination_deg=10.0, tangential_velocity=1.25,
                  radial_velocity=-0.03)
    sol = solve_transfer(TransferRequest(**fields, formulation=formulation))
    assert sol.converged and sol.iterations <= 60 and sol.costates["lambda_x"] == -1.0
    assert sol.history[0]["stage"].startswith("homotopy 0 deg")
    r, v = _resimulated_end(sol)
    h = np.cross(r, v)
    assert np.linalg.norm(r) == pytest.approx(0.6, abs=1e-7)
    assert r @ v / 0.6 == pytest.approx(-0.03, abs=1e-7)
    assert h == pytest.approx(problems.orbit_normal(math.radians(10.0), 0.0) * 0.6 * 1.25, abs=1e-7)
    traj = sol.trajectory(30)
    assert traj.mass[-1] == pytest.approx(1 - 0.07488 * sol.tf)
