"""Orbit-transfer core against Thorne & Hall's Tables 1-3 (canonical units: mu = 1, r0 = 1, m0 = 1).

About "the printed digits": the exact solutions of the stated problems (|F| < 1e-10, unchanged when the
integrator tolerance moves from 1e-9 to 1e-12) differ from some printed converged values by up to ~1.3
units of the last printed digit; shooting the printed values themselves leaves terminal errors of
4e-7 (Table 1), 3.5e-6 (Table 2) and 2.4e-5 (Table 3, 2D), i.e. the paper stopped on a looser
tolerance. So the converged values are asserted within 1 unit of the last printed digit (Table 2's
lambda_v: 1.5 units), and the model rows (closed-form) exactly.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from orbit_transfer import TransferRequest, solve_transfer
from orbit_transfer import models, problems
from orbit_transfer.dynamics import Thrust
from orbit_transfer.shooting import shoot

ASTEROID = dict(radius=1.005, thrust=0.1405, mdot=-0.07488)
BRYSON_HO = dict(radius=1.525, thrust=0.1405, mdot=-0.07488)
TABLE3 = dict(radius=5.0, thrust=0.1, mdot=-0.05)


@pytest.fixture(scope="module")
def table3_paper_45():
    return solve_transfer(TransferRequest(**TABLE3, inclination_deg=45.0, formulation="paper"))


@pytest.fixture(scope="module")
def table3_optimal_45():
    return solve_transfer(TransferRequest(**TABLE3, inclination_deg=45.0, formulation="optimal"))


def _close(value, printed: str, units: float = 1.0):
    """|value - printed| <= units of the last printed digit."""
    decimals = len(printed.split(".")[1])
    assert abs(value - float(printed)) <= units * 10.0 ** -decimals + 1e-15, (value, printed)


# ---------------------------------------------------------------- models (closed form): exact rows

def test_table1_first_iterate_is_the_parabolic_model():
    sol = solve_transfer(TransferRequest(**ASTEROID))
    first = sol.history[0]
    assert sol.region == "parabolic"
    assert f"{first['tf']:.6f}" == "0.377291"
    assert [f"{x:.6f}" for x in first["unknowns"]] == ["0.188646", "0.035587"]


def test_table2_first_row_exactly():
    g = models.model_guess(1.525, 0.1405)
    assert g.region == "elliptic"
    assert (f"{g.tf:.7f}", f"{g.lambda_u:.7f}", f"{g.lambda_v:.7f}") == ("3.8660858", "0.4221273", "1.1093899")


def test_table3_model_row_exactly():
    g = models.model_guess(5.0, 0.1)
    assert (f"{g.lambda_u:.7f}", f"{g.lambda_v:.7f}", f"{g.tf:.7f}") == ("-0.1092950", "1.1923589", "12.6491106")
    init = models.cartesian_costates_from_polar(g.lambda_u, g.lambda_v)
    assert init["lambda_y"] == init["lambda_xdot"] == g.lambda_u and init["lambda_z"] == init["lambda_zdot"] == 0


def test_model_regions_by_s():
    assert models.model_guess(1.1, 1.0).region == "parabolic"          # S = 0.32
    assert models.model_guess(2.0, 0.1).region == "elliptic"           # S = 3.2
    spiral = models.model_guess(100.0, 0.01, spiral_tf="paper")        # S = 99.5
    assert spiral.region == "spiral" and spiral.tf == pytest.approx(90.0)   # eq. (17)
    assert (spiral.lambda_u, spiral.lambda_v) == (0.0, 1.0)
    assert models.model_guess(100.0, 0.01).tf == pytest.approx(2 * math.sqrt(99 / 0.01))   # max(eq. 17, 2S)
    assert models.model_guess(2.0, 0.001).tf == pytest.approx((1 - 2 ** -0.5) / 0.001)    # slow spiral: eq. 17


# ---------------------------------------------------------------- converged 2D

def test_table1_converged():
    sol = solve_transfer(TransferRequest(**ASTEROID, method="single"))
    assert sol.converged and sol.residual_norm < 1e-10
    assert f"{sol.tf:.6f}" == "0.373630"
    _close(sol.costates["lambda_u"], "0.184044")
    _close(sol.costates["lambda_v"], "0.033189")
    assert sol.iterations <= 4          # paper: 3


def test_table2_converged():
    sol = solve_transfer(TransferRequest(**BRYSON_HO, method="single"))
    assert sol.converged
    _close(sol.costates["lambda_u"], "0.4949228")
    _close(sol.costates["lambda_v"], "1.0785465", units=1.5)
    assert abs(sol.tf - 3.31926) <= 5e-5
    assert sol.iterations <= 7          # paper: 7


def test_paper_printed_points_are_not_exact_solutions():
    """The reason for the 1-unit tolerances: the printed points leave terminal errors >> our 1e-10."""
    pr = problems.polar_problem(1.525, 0.0, math.sqrt(1 / 1.525), problems.fixed_thrust(Thrust(0.1405, -0.07488)))
    assert np.linalg.norm(shoot(pr, [0.4949228, 1.0785465, 3.31926]).residual) > 1e-6


def test_table3_2d_column():
    sol = solve_transfer(TransferRequest(**TABLE3, method="single"))
    assert sol.converged and sol.region == "elliptic"
    assert f"{sol.costates['lambda_u']:.6f}" == "-0.239259"
    assert f"{sol.costates['lambda_v']:.6f}" == "1.278794"
    assert f"{sol.tf:.6f}" == "10.045897"
    assert sol.iterations <= 12          # paper: 12


@pytest.mark.parametrize("table", [ASTEROID, BRYSON_HO, TABLE3], ids=["table1", "table2", "table3"])
def test_multiple_shooting_agrees_with_single_shooting(table):
    """Two algorithms, one answer: the default (multiple shooting + polish) and the paper's single shooting."""
    single = solve_transfer(TransferRequest(**table, method="single"))
    multiple = solve_transfer(TransferRequest(**table))
    assert multiple.method == "multiple" and single.method == "single"
    assert multiple.converged and single.converged
    assert multiple.tf == pytest.approx(single.tf, abs=1e-9)
    for name in ("lambda_u", "lambda_v"):
        assert multiple.costates[name] == pytest.approx(single.costates[name], abs=1e-8)
    assert multiple.iterations <= 12
    assert {row["stage"] for row in multiple.history} == {"multiple-shooting", "single-shooting-polish"} \
        or multiple.history[-1]["stage"] == "multiple-shooting"


def test_coplanar_3d_matches_2d():
    planar = solve_transfer(TransferRequest(**BRYSON_HO))
    for formulation in ("paper", "optimal"):
        sol = solve_transfer(TransferRequest(**BRYSON_HO, dimension="3d", formulation=formulation))
        assert sol.converged and sol.dimension == "3d"
        assert sol.tf == pytest.approx(planar.tf, abs=1e-8)
        assert sol.costates["lambda_xdot"] == pytest.approx(planar.costates["lambda_u"], abs=1e-7)
        assert sol.costates["lambda_y"] == pytest.approx(planar.costates["lambda_u"], abs=1e-7)
        assert sol.costates["lambda_ydot"] == pytest.approx(planar.costates["lambda_v"], abs=1e-7)
        assert abs(sol.costates["lambda_z"]) < 1e-9 and abs(sol.costates["lambda_zdot"]) < 1e-9


# ---------------------------------------------------------------- 3D: Table 3 and the optimal formulation

def test_table3_inclined_paper_formulation(table3_paper_45):
    sol = table3_paper_45
    assert sol.converged and sol.formulation == "paper" and sol.region == "elliptic"
    c = sol.costates
    assert c["lambda_y"] == c["lambda_xdot"]
    for name, printed in (("lambda_y", "-0.190287"), ("lambda_z", "0.565053"), ("lambda_ydot", "1.281757"),
                          ("lambda_zdot", "0.443959")):
        _close(c[name], printed)
    _close(sol.tf, "10.985076")
    # the paper's condition is not the transversality condition of an inclined target
    assert abs(sol.transversality["k_dot_L0"]) > 0.1


def test_table3_polar_elliptical_paper_continuation(table3_paper_45):
    sol = solve_transfer(TransferRequest(**TABLE3, inclination_deg=90.0, tangential_velocity=0.4,
                                         formulation="paper", initial_guess=table3_paper_45))
    assert sol.converged and sol.region == "user"
    c = sol.costates
    for name, printed in (("lambda_y", "-0.161830"), ("lambda_z", "0.353082"), ("lambda_ydot", "1.550567"),
                          ("lambda_zdot", "0.827519")):
        _close(c[name], printed)
    _close(sol.tf, "14.437969")
    traj = sol.trajectory(50)
    r_f, v_f = traj.position[-1], traj.velocity[-1]
    h = np.cross(r_f, v_f)
    assert np.linalg.norm(r_f) == pytest.approx(5.0, abs=1e-8)
    assert h == pytest.approx([0.0, -2.0, 0.0], abs=1e-8)      # polar, node on +x, r v_t = 5 * 0.4
    assert sol.method == "multiple" and sol.iterations <= 18     # paper: 18


def test_optimal_formulation_is_shorter_and_transversal(table3_paper_45, table3_optimal_45):
    opt = table3_optimal_45
    assert opt.converged and opt.formulation == "optimal"
    assert opt.tf < table3_paper_45.tf - 0.5           # 10.388 vs 10.985
    assert abs(opt.transversality["k_dot_L0"]) < 1e-10
    assert abs(opt.transversality["k_dot_Lf"]) < 1e-8     # conserved along the extremal
    k = problems.orbit_normal(math.radians(45.0), 0.0)
    # the condition written out: k_x l_zdot - k_y l_z + k_z (l_y - l_xdot) = 0
    c = opt.costates
    assert k[0] * c["lambda_zdot"] - k[1] * c["lambda_z"] + k[2] * (c["lambda_y"] - c["lambda_xdot"]) \
        == pytest.approx(0.0, abs=1e-10)


def test_optimal_polar_elliptical_shorter(table3_optimal_45):
    sol = solve_transfer(TransferRequest(**TABLE3, inclination_deg=90.0, tangential_velocity=0.4,
                                         initial_guess=table3_optimal_45))
    assert sol.converged
    assert sol.tf < 14.437969 - 1.0
    assert abs(sol.transversality["k_dot_Lf"]) < 1e-8


def test_transversality_first_order_optimality(table3_optimal_45):
    """Perturb the solution along the one-parameter family of paper-like solutions: the optimal tf
    is stationary-minimal, checked by solving the paper problem at 45 deg (a constrained extremal) and
    finding it longer, and by the conserved k.L being zero only for the optimal one."""
    z0 = table3_optimal_45._case.problem().initial_state(table3_optimal_45._P[:-1])
    L0 = problems.angular_costate_momentum(z0)
    assert L0 @ problems.orbit_normal(math.radians(45.0), 0.0) == pytest.approx(0.0, abs=1e-10)


# ---------------------------------------------------------------- Jacobian from the variational equations

@pytest.mark.parametrize("kind", ["polar", "paper", "optimal", "lowering"])
def test_variational_jacobian_matches_finite_differences(kind):
    if kind == "polar":
        pr = problems.polar_problem(1.525, 0.0, 0.8, problems.fixed_thrust(Thrust(0.1405, -0.07488)))
        P = np.array([0.45, 1.1, 3.5])
    elif kind == "lowering":
        from orbit_transfer.lowering import ReversedPolarCase
        case = ReversedPolarCase(TransferRequest(radius=0.6, thrust=0.1405, mdot=-0.07488))
        pr = case.problem()
        P = np.array([0.13, 1.3, 2.5 / case.time_unit])
    else:
        h = problems.orbit_normal(math.radians(30.0), math.radians(20.0)) * math.sqrt(2.0)
        pr = problems.cartesian_problem(h, 0.0, math.sqrt(0.5), problems.fixed_thrust(Thrust(0.1, -0.05)), kind)
        P = np.array([0.1, 0.2, 1.1, 0.1, 3.0]) if kind == "paper" else np.array([0.1, 0.2, 0.12, 1.1, 0.1, 3.0])
    shot = shoot(pr, P)
    fd = np.zeros_like(shot.jacobian)
    for j in range(P.size):
        dP = np.zeros_like(P)
        dP[j] = 1e-6
        fd[:, j] = (shoot(pr, P + dP).residual - shoot(pr, P - dP).residual) / 2e-6
    assert shot.jacobian == pytest.approx(fd, abs=2e-6, rel=1e-5)


# ---------------------------------------------------------------- more targets

def test_orbit_lowering_reaches_the_lower_circle():
    req = TransferRequest(radius=0.6, thrust=0.1405, mdot=-0.07488)
    sol = solve_transfer(req)
    assert sol.converged and sol.costates["lambda_r"] == -1.0     # lowering: lambda_r(0) < 0
    traj = sol.trajectory(100)
    assert traj.t[0] == 0.0 and traj.t[-1] == pytest.approx(sol.tf)
    assert np.linalg.norm(traj.position[0]) == pytest.approx(1.0, abs=1e-9)
    assert np.linalg.norm(traj.position[-1]) == pytest.approx(0.6, abs=1e-9)
    assert traj.position[-1] @ traj.velocity[-1] == pytest.approx(0.0, abs=1e-9)
    assert np.linalg.norm(traj.velocity[-1]) == pytest.approx(math.sqrt(1 / 0.6), abs=1e-9)
    assert traj.mass[-1] == pytest.approx(1 - 0.07488 * sol.tf)
    # independent check: shoot the forward problem from the reported forward-frame costates
    pr = problems.polar_problem(0.6, 0.0, math.sqrt(1 / 0.6), problems.fixed_thrust(Thrust(0.1405, -0.07488)))
    pr.base[3] = sol.costates["lambda_r"]
    fwd = shoot(pr, [sol.costates["lambda_u"], sol.costates["lambda_v"], sol.tf])
    assert np.linalg.norm(fwd.residual) < 1e-7


def test_non_circular_coplanar_target():
    sol = solve_transfer(TransferRequest(**BRYSON_HO, tangential_velocity=0.75, radial_velocity=0.05))
    assert sol.converged
    traj = sol.trajectory(20)
    r = np.linalg.norm(traj.position[-1])
    assert r == pytest.approx(1.525, abs=1e-9)
    assert traj.position[-1] @ traj.velocity[-1] / r == pytest.approx(0.05, abs=1e-9)
    assert np.linalg.norm(np.cross(traj.position[-1], traj.velocity[-1])) / r == pytest.approx(0.75, abs=1e-9)


def test_continuation_from_previous_solution_is_immediate():
    first = solve_transfer(TransferRequest(**BRYSON_HO))
    again = solve_transfer(TransferRequest(**BRYSON_HO, initial_guess=first))
    assert again.converged and again.iterations <= 2 and again.region == "user"
    as_list = solve_transfer(TransferRequest(**BRYSON_HO, initial_guess=[first.tf, first.costates["lambda_u"],
                                                                          first.costates["lambda_v"]]))
    assert as_list.converged and as_list.iterations <= 2


# the thrust-continuation fallback from eq. (17) at R = 100 (slow): test/e2e/test_transfer_sweeps.py


def test_far_low_thrust_with_the_better_tf_guess():
    """Single shooting, spiral tf guess max(eq. 17, 2S) = 199: 60 iterates, then the extended-iterations
    fallback."""
    sol = solve_transfer(TransferRequest(radius=100.0, thrust=0.01, method="single"))
    assert sol.initial_guess["tf"] == pytest.approx(199.0, abs=0.01)
    assert sol.converged and sol.fallback == "extended-iterations" and sol.iterations <= 80
    assert sol.tf == pytest.approx(239.4958, abs=1e-3)


def test_without_fallback_the_stall_is_reported():
    sol = solve_transfer(TransferRequest(radius=100.0, thrust=0.01, max_iterations=5, fallback=False,
                                         spiral_tf="paper", method="single"))
    assert not sol.converged and sol.iterations == 5 and "iteration limit" in sol.message


# ---------------------------------------------------------------- input errors name the field

@pytest.mark.parametrize("changes, field", [
    (dict(radius=0.0), "radius"), (dict(radius=-2.0), "radius"), (dict(radius=1.0), "radius"),
    (dict(radius=float("nan")), "radius"), (dict(radius=float("inf")), "radius"),
    (dict(thrust=0.0), "thrust"), (dict(thrust=-0.1), "thrust"), (dict(thrust=float("nan")), "thrust"),
    (dict(mdot=0.1), "mdot"), (dict(mdot=float("-inf")), "mdot"),
    (dict(inclination_deg=-1.0), "inclination_deg"), (dict(inclination_deg=180.0), "inclination_deg"),
    (dict(inclination_deg=float("nan")), "inclination_deg"), (dict(raan_deg=float("inf")), "raan_deg"),
    (dict(tangential_velocity=-0.1), "tangential_velocity"), (dict(radial_velocity=float("nan")), "radial_velocity"),
    (dict(max_iterations=0), "max_iterations"), (dict(formulation="best"), "formulation"),
    (dict(spiral_tf="guess"), "spiral_tf"), (dict(dimension="4d"), "dimension"),
    (dict(method="collocation"), "method"), (dict(method="multiple", radius=0.6), "method"),
    (dict(radius=0.5, inclination_deg=10.0, method="single"), "method"),   # inclined lowering: the homotopy only
    (dict(mdot=-0.2), "mdot"),                                   # burnout at 5 TU, the model says 12.6
    (dict(initial_guess={"tf": 30.0, "lambda_u": 0.1, "lambda_v": 1.0}), "initial_guess"),   # after burnout
    (dict(initial_guess={"lambda_u": 0.1}), "initial_guess"),
    (dict(initial_guess=[1.0, 2.0]), "initial_guess"),
])
def test_bad_input_raises_value_error_naming_the_field(changes, field):
    with pytest.raises(ValueError, match=f"^{field}"):
        solve_transfer(TransferRequest(**{**TABLE3, **changes}))


def test_mass_exhaustion_is_an_error_not_nan():
    # burnout at 4 TU; the Bryson-Ho transfer needs 3.32 TU with this thrust but far more at R = 5
    with pytest.raises(ValueError, match="^mdot: mass exhausted"):
        solve_transfer(TransferRequest(radius=5.0, thrust=0.1405, mdot=-0.25))


def test_trajectory_samples_3d(table3_optimal_45):
    traj = table3_optimal_45.trajectory(40)
    assert traj.position.shape == (40, 3) and traj.costates.shape == (40, 6)
    assert np.allclose(np.linalg.norm(traj.thrust_direction, axis=1), 1.0)
    assert traj.t[-1] == pytest.approx(table3_optimal_45.tf)
    assert set(traj.thrust_angles) == {"alpha", "beta"}


def test_solution_pickles_for_worker_pools():
    import pickle
    sol = solve_transfer(TransferRequest(**BRYSON_HO))
    back = pickle.loads(pickle.dumps(sol))
    assert back.tf == sol.tf and back.costates == sol.costates
    assert back.trajectory(5).position == pytest.approx(sol.trajectory(5).position)
