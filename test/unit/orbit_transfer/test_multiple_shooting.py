"""Multiple shooting (orbit_transfer.multiple_shooting) and its initial guess (canonical units)."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from orbit_transfer import TransferRequest, dynamics, models, problems, solve_transfer
from orbit_transfer.dynamics import Thrust
from orbit_transfer.multiple_shooting import MultipleShooting, multiple_shooting_newton


def _polar(radius=5.0, thrust=Thrust(0.1, -0.05)):
    return problems.polar_problem(radius, 0.0, math.sqrt(1.0 / radius), problems.fixed_thrust(thrust))


def _finite_difference_jacobian(ms, X, h=1e-6):
    fd = np.zeros((X.size, X.size))
    for j in range(X.size):
        dX = np.zeros_like(X)
        dX[j] = h
        fd[:, j] = (ms.evaluate(X + dX)[0] - ms.evaluate(X - dX)[0]) / (2.0 * h)
    return fd


def test_jacobian_matches_finite_differences_including_tf():
    """Mass flow makes the dynamics time-varying, so the tf column needs both end-point terms."""
    ms = MultipleShooting(_polar(), segments=4)
    X = ms.initial_unknowns(np.array([-0.2, 1.25, 10.0]))
    X = X + 1e-3 * np.random.default_rng(3).standard_normal(X.size)     # off the guess trajectory
    F, J = ms.evaluate(X)
    fd = _finite_difference_jacobian(ms, X)
    assert J == pytest.approx(fd, abs=1e-5, rel=1e-5)
    assert np.linalg.norm(F[:-3]) > 1e-4          # the perturbed nodes really are discontinuous


def test_jacobian_3d_with_the_transversality_row():
    """3D optimal formulation: 12-dim nodes and the extra equation on p (the transversality condition)."""
    h = problems.orbit_normal(math.radians(30.0), math.radians(20.0)) * math.sqrt(2.0)
    pr = problems.cartesian_problem(h, 0.0, math.sqrt(0.5), problems.fixed_thrust(Thrust(0.1, -0.05)), "optimal")
    ms = MultipleShooting(pr, segments=3)
    X = ms.initial_unknowns(np.array([0.1, 0.2, 0.12, 1.1, 0.1, 3.0]))
    X = X + 1e-4 * np.random.default_rng(5).standard_normal(X.size)
    F, J = ms.evaluate(X)
    assert J.shape == (X.size, X.size)
    fd = _finite_difference_jacobian(ms, X)
    assert J == pytest.approx(fd, abs=1e-5, rel=1e-5)
    assert F[-1] == pytest.approx(pr.extra(X[:5])[0][0])       # the last row is the extra equation


def test_initial_nodes_lie_on_the_guess_trajectory():
    ms = MultipleShooting(_polar(), segments=8)
    X = ms.initial_unknowns(np.array([-0.2, 1.25, 10.0]))
    F, _ = ms.evaluate(X)
    assert np.linalg.norm(F[:-3]) < 1e-8          # continuity defects: only integration error


def test_rejects_tf_dependent_thrust_and_too_few_segments():
    with pytest.raises(ValueError, match="segments"):
        MultipleShooting(_polar(), segments=1)
    lowering = problems.polar_problem(2.0, 0.0, 0.7, lambda tf: Thrust(0.1, 0.05, 1.0 - 0.05 * tf),
                                      dm_start_dtf=-0.05)
    with pytest.raises(ValueError, match="tf"):
        MultipleShooting(lowering, segments=4)


def _resimulate(sol):
    """Independent check: integrate eqs. (2)-(7) with LSODA (not the DOP853 of the solver)."""
    req = sol.request
    thrust = Thrust(req.thrust, req.mdot)
    z0 = [1.0, 0.0, 1.0, 1.0, sol.costates["lambda_u"], sol.costates["lambda_v"]]
    out = solve_ivp(lambda t, z: dynamics.polar_rhs(z, thrust.acceleration(t)), (0.0, sol.tf), z0,
                    method="LSODA", rtol=1e-12, atol=1e-12)
    r, u, v = out.y[:3, -1]
    return r - req.radius, u, v - math.sqrt(1.0 / req.radius)


@pytest.mark.parametrize("radius, s", [(14.973496859940694, 33.59818286283781),     # spiral, A R^2 = 2.8
                                       (62.20578986591329, 5.455594781168517),      # elliptic, A R^2 = 8000
                                       (4.569832250445713, 16.23776739188721)])     # spiral, A R^2 = 0.28
def test_points_the_paper_method_misses_converge_within_30(radius, s):
    """Three of the 40 Fig. 6 grid points where single shooting from the models is still off after 30
    iterates; multiple shooting gets them within 30, and the answer re-simulates to the target."""
    accel = (radius - 1.0) / s ** 2
    single = solve_transfer(TransferRequest(radius=radius, thrust=accel, max_iterations=30, fallback=False,
                                            method="single"))
    multiple = solve_transfer(TransferRequest(radius=radius, thrust=accel, max_iterations=30, fallback=False))
    assert not single.converged
    assert multiple.converged and multiple.method == "multiple" and multiple.iterations <= 30
    assert multiple.residual_norm <= 1e-10
    assert max(abs(x) for x in _resimulate(multiple)) < 1e-7


@pytest.mark.parametrize("radius, s", [(49.06210905067385, 11.288378916846883),     # grid, was 26 iterates
                                       (54.186, 13.688), (76.716, 15.457),           # seeds 1-2, were 28, 29
                                       (3.42, 15.45), (13.22, 0.36), (1.68, 6.29)])   # hard for the damping alone
def test_margin_on_the_map(radius, s):
    """The worst points of the Fig. 6 range for the growth damping from the spiral point (0, 1) now take
    <= 20 iterates (affine damping, elliptic costates on short spirals), the same transfer: tf equal to
    the growth damping's to 1e-9, and the answer re-simulates to the target."""
    accel = (radius - 1.0) / s ** 2
    sol = solve_transfer(TransferRequest(radius=radius, thrust=accel, max_iterations=20, fallback=False))
    assert sol.converged and sol.iterations <= 20, (sol.iterations, sol.message)
    assert max(abs(x) for x in _resimulate(sol)) < 1e-7
    pr = _polar(radius, Thrust(accel))
    old = multiple_shooting_newton(pr, np.array([0.0, 1.0, models.composite_time(radius, accel)])
                                   if s >= 7.0 and radius >= 4.0 else
                                   [sol.initial_guess["lambda_u"], sol.initial_guess["lambda_v"], sol.initial_guess["tf"]],
                                   segments=8, tol=1e-9, max_iterations=40, damping="growth")
    assert old.converged
    from orbit_transfer.shooting import limited_newton
    assert limited_newton(pr, old.P, tol=1e-10).P[-1] == pytest.approx(sol.tf, abs=1e-9)


def test_affine_damping_restarts_within_the_budget():
    """R = 1.68, S = 6.29: the affine damping collapses (its factor below 1e-3); the growth damping
    finishes from the same start within what is left of the budget, and every iterate is counted."""
    radius, s = 1.68, 6.29
    accel = (radius - 1.0) / s ** 2
    g = models.multiple_shooting_guess(radius, accel)
    res = multiple_shooting_newton(_polar(radius, Thrust(accel)), np.array([g.lambda_u, g.lambda_v, g.tf]),
                                   segments=8, tol=1e-9, max_iterations=20)
    assert res.converged and "restarted" in res.message and res.iterations == len(res.history) <= 20
    with pytest.raises(ValueError, match="damping"):
        multiple_shooting_newton(_polar(), [0.0, 1.0, 10.0], segments=8, damping="trust-region")


def test_agrees_with_thrust_continuation():
    """R = 11.8, A = 0.75: the paper's method only gets there by continuation in thrust (69 iterates);
    multiple shooting from the models finds the same transfer directly."""
    radius, accel = 11.809693878911531, 0.7514821313503968
    via_continuation = solve_transfer(TransferRequest(radius=radius, thrust=accel, method="single",
                                                      max_iterations=30))
    direct = solve_transfer(TransferRequest(radius=radius, thrust=accel, max_iterations=30, fallback=False))
    assert via_continuation.fallback == "thrust-continuation" and via_continuation.converged
    assert direct.converged and direct.iterations < 20
    assert direct.tf == pytest.approx(via_continuation.tf, abs=1e-8)
    assert direct.costates["lambda_u"] == pytest.approx(via_continuation.costates["lambda_u"], abs=1e-7)


def test_far_low_thrust_without_fallback():
    """R = 100, A = 0.01 (S = 99.5): single shooting needs 68 iterates and a fallback."""
    sol = solve_transfer(TransferRequest(radius=100.0, thrust=0.01, max_iterations=30, fallback=False))
    assert sol.converged and sol.fallback is None and sol.iterations <= 30
    assert sol.tf == pytest.approx(239.4958, abs=1e-3)


def test_iteration_count_includes_rejected_trials():
    P0 = np.array([-0.2173, 1.1004, 20.7669])         # R = 2.84, S = 7.85 with the elliptic costates
    res = multiple_shooting_newton(_polar(2.8427002469369964, Thrust((1.8427002469369964) / 7.847599703514611 ** 2)),
                                   P0, segments=8, max_iterations=12)
    assert res.iterations == len(res.history) == 12
    assert any(it.rejected for it in res.history)
    kept = [it for it in res.history if not it.rejected]
    assert all(it.scale is not None for it in kept[:-1])


def test_guess_keeps_the_paper_models_below_s3():
    for radius, accel in ((1.005, 0.1405), (1.525, 0.1405)):      # Tables 1 and 2
        assert models.multiple_shooting_guess(radius, accel) == models.model_guess(radius, accel, "paper")
    table3 = models.multiple_shooting_guess(5.0, 0.1)              # S = 6.3: elliptic costates, composite tf
    paper = models.model_guess(5.0, 0.1)
    assert (table3.lambda_u, table3.lambda_v, table3.region) == (paper.lambda_u, paper.lambda_v, "elliptic")
    assert table3.tf == pytest.approx(math.hypot(models.spiral_time(5.0, 0.1), 2.0 * math.sqrt(40.0)))   # R = 5: p = 2
    far = models.multiple_shooting_guess(100.0, 0.01)
    assert (far.lambda_u, far.lambda_v, far.region) == (0.0, 1.0, "spiral")
    assert far.tf == pytest.approx(models.composite_time(100.0, 0.01))
    low = models.multiple_shooting_guess(2.0, 0.01)                # R < 4, S = 10: no composite
    assert (low.lambda_u, low.lambda_v) == (0.0, 1.0)
    assert low.tf == pytest.approx(max(models.spiral_time(2.0, 0.01), 20.0))


def test_composite_time_has_both_limits():
    slow = models.composite_time(3.0, 1e-6)            # A R^2 << 1: the spiral of eq. (17)
    assert slow / models.spiral_time(3.0, 1e-6) == pytest.approx(1.0, abs=1e-3)
    fast = models.composite_time(50.0, 10.0)           # A R^2 >> 1: rectilinear, 2S
    assert fast / (2.0 * models.s_parameter(50.0, 10.0)) == pytest.approx(1.0, abs=0.01)


# ---------------------------------------------------------------- the shot integrator

def test_integrator_matches_solve_ivp():
    from orbit_transfer.shooting import integrate
    thrust = Thrust(0.1405, -0.07488)
    z0 = [1.0, 0.0, 1.0, 1.0, 0.42, 1.11]

    def fun(t, z):
        return dynamics.polar_rhs(z, thrust.acceleration(t))
    ours = integrate(fun, z0, 0.0, 3.3, 1e-12, 1e-12, scalar_radius=True)
    ref = solve_ivp(fun, (0.0, 3.3), z0, method="Radau", rtol=1e-12, atol=1e-12).y[:, -1]
    assert ours == pytest.approx(ref, abs=1e-9)


def test_integrator_stops_a_dive_into_the_centre():
    from orbit_transfer.shooting import ShotFailed, integrate
    z0 = [1.0, 0.0, 0.01, 1.0, 0.0, 1.0]              # coasting, h = 0.01: periapsis ~ h^2 / 2 = 5e-5

    def fun(t, z):
        return dynamics.polar_rhs(z, 0.0)
    with pytest.raises(ShotFailed, match="r < "):
        integrate(fun, z0, 0.0, 50.0, 1e-10, 1e-10, scalar_radius=True)


def test_shots_in_threads_match_serial():
    """transfer_node's pool=thread runs solves concurrently: the Fortran DOP853 must not share state."""
    from concurrent.futures import ThreadPoolExecutor
    cases = [dict(radius=1.525, thrust=0.1405, mdot=-0.07488), dict(radius=5.0, thrust=0.1, mdot=-0.05),
             dict(radius=14.973496859940694, thrust=0.012378656814121, mdot=0.0)] * 2
    serial = [solve_transfer(TransferRequest(**c)).tf for c in cases]
    with ThreadPoolExecutor(max_workers=3) as pool:
        threaded = list(pool.map(lambda c: solve_transfer(TransferRequest(**c)).tf, cases))
    assert threaded == serial
