"""The compiled shots (orbit_transfer.compiled, numba) against the Python right-hand sides and scipy's
DOP853 they replace (canonical units: mu = 1, r0 = 1, m0 = 1)."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from orbit_transfer import TransferRequest, dynamics, problems, shooting, solve_transfer
from orbit_transfer.dynamics import Thrust

compiled = pytest.importorskip("orbit_transfer.compiled")

RNG = np.random.default_rng(17)


def _kernel_rhs(kind, t, y, par):
    out = np.empty_like(y)
    compiled._rhs(kind, t, y, out, par)
    return out


@pytest.mark.parametrize("with_mass", [False, True])
def test_polar_kernel_is_the_fused_python_rhs(with_mass):
    thrust = Thrust(0.1405, -0.07488, 0.8)
    for _ in range(5):
        z = np.r_[1.0 + RNG.uniform(0, 2), RNG.normal(0, 0.3), 0.5 + RNG.uniform(0, 1), RNG.normal(0, 1, 3)]
        cols = 3 if with_mass else 2
        y = np.r_[z, RNG.normal(0, 1, 6 * cols)]
        t = RNG.uniform(0, 3)
        a = thrust.acceleration(t)
        par = np.array([thrust.thrust, thrust.m_start, thrust.mdot, cols, float(with_mass)])
        expected = dynamics.polar_variational(y.tolist(), a, cols, -a / thrust.mass(t) if with_mass else 0.0)
        assert _kernel_rhs(0, t, y, par) == pytest.approx(expected, rel=1e-13, abs=1e-13)


@pytest.mark.parametrize("with_mass", [False, True])
def test_cartesian_kernel_is_rhs_and_jacobian(with_mass):
    thrust = Thrust(0.1, -0.05, 0.9)
    for _ in range(5):
        z = np.r_[RNG.normal(0, 1, 3) + [2, 0, 0], RNG.normal(0, 0.5, 3), RNG.normal(0, 1, 6)]
        cols = 4
        phi = RNG.normal(0, 1, (12, cols))
        t = RNG.uniform(0, 5)
        a = thrust.acceleration(t)
        par = np.array([thrust.thrust, thrust.m_start, thrust.mdot, cols, float(with_mass)])
        out = _kernel_rhs(1, t, np.r_[z, phi.ravel()], par)
        d_phi = dynamics.cartesian_jacobian(z, a) @ phi
        if with_mass:
            d_phi[:, -1] -= a / thrust.mass(t) * dynamics.cartesian_thrust_direction_jacobian(z)
        assert out[:12] == pytest.approx(dynamics.cartesian_rhs(z, a), rel=1e-13, abs=1e-13)
        assert out[12:].reshape(12, cols) == pytest.approx(d_phi, rel=1e-12, abs=1e-12)


def test_dop853_matches_an_independent_integrator():
    """State, costates and the STM over the Bryson-Ho flight against solve_ivp's Radau (implicit, not DOP853)."""
    pr = problems.polar_problem(1.525, 0.0, 0.8, problems.fixed_thrust(Thrust(0.1405, -0.07488)))
    thrust = Thrust(0.1405, -0.07488)
    y0 = np.r_[pr.initial_state([0.49, 1.08]), pr.directions.ravel()]
    y = shooting.propagate(pr, thrust, y0, 0.0, 3.3, 2)

    def fun(t, yy):
        return dynamics.polar_variational(yy.tolist(), thrust.acceleration(t), 2)
    ref = solve_ivp(fun, (0.0, 3.3), y0, method="Radau", rtol=1e-12, atol=1e-12).y[:, -1]
    assert y == pytest.approx(ref, abs=1e-8)


def test_dop853_takes_the_steps_of_scipys_dop853():
    """Same method, same step control: the end state agrees with scipy.integrate.ode's dop853 to rounding."""
    h = problems.orbit_normal(math.radians(60.0), math.radians(10.0)) * math.sqrt(3.0)
    pr = problems.cartesian_problem(h, 0.0, math.sqrt(1 / 3), problems.fixed_thrust(Thrust(0.1, -0.05)), "optimal")
    thrust = Thrust(0.1, -0.05)
    y0 = np.r_[pr.initial_state([-0.1, 0.3, -0.1, 1.2, 0.4]), pr.directions.ravel()]
    fast = shooting.propagate(pr, thrust, y0, 0.0, 12.0, 5)
    with shooting.using_engine("scipy"):
        slow = shooting.propagate(pr, thrust, y0, 0.0, 12.0, 5)
    assert np.max(np.abs(fast - slow) / (1.0 + np.abs(slow))) < 1e-11


def test_collision_and_bad_engine():
    pr = problems.polar_problem(2.0, 0.0, 0.7, problems.fixed_thrust(Thrust(0.0)))
    with pytest.raises(shooting.ShotFailed, match="r < "):     # coasting with h = 0.01 dives into the centre
        shooting.propagate(pr, Thrust(1e-300), [1.0, 0.0, 0.01, 1.0, 0.0, 1.0], 0.0, 50.0, 0)
    with pytest.raises(ValueError, match="engine"):
        with shooting.using_engine("fortran"):
            pass


@pytest.mark.parametrize("request_fields", [
    dict(radius=1.525, thrust=0.1405, mdot=-0.07488, method="single"),                 # Table 2
    dict(radius=1.525, thrust=0.1405, mdot=-0.07488),                                  # multiple shooting
    dict(radius=5.0, thrust=0.1, mdot=-0.05, inclination_deg=45.0, formulation="paper"),   # Table 3, 45 deg
    dict(radius=0.6, thrust=0.1405, mdot=-0.07488),                                    # lowering (mass column)
], ids=["table2-single", "table2-multiple", "table3-45-paper", "lowering"])
def test_whole_solves_equal_the_scipy_engine(request_fields):
    """The compiled kernels change the cost of a shot, not the answer: tf to 1e-9, same iterates."""
    fast = solve_transfer(TransferRequest(**request_fields))
    with shooting.using_engine("scipy"):
        slow = solve_transfer(TransferRequest(**request_fields))
    assert fast.converged and slow.converged
    assert abs(fast.tf - slow.tf) <= 1e-9
    assert fast.iterations == slow.iterations
    for name, value in slow.costates.items():
        assert fast.costates[name] == pytest.approx(value, abs=1e-8)
