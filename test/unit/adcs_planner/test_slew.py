"""Minimum-Time Slew OPT acceptance: Table 3 fits, double-integrator limit, bang-bang torques, bounds,
re-simulated accuracy, optional power/energy/rate constraints."""
import pickle

import numpy as np
import pytest

from adcs_planner.min_time_slew import SlewResult, solve_axis_angle, solve_min_time_slew
from adcs_planner.quaternion import axis_angle_to_quat
from adcs_planner.spacecraft import default_spacecraft
from adcs_planner.state import MOMENTUM, RATE

# the paper's positive grid (section V.A): 1..10 deg, then 15..180 deg in 5-deg steps
PAPER_ANGLES_DEG = np.r_[np.arange(1, 11), np.arange(15, 181, 5)]


@pytest.fixture(scope="module")
def principal_sweeps():
    out = {}
    for i in range(3):
        axis = np.eye(3)[i]
        out[i] = [solve_axis_angle(axis, np.deg2rad(a), verify=False) for a in PAPER_ANGLES_DEG]
    return out


def _fit(results):
    theta = np.deg2rad(PAPER_ANGLES_DEG)              # Table 3 is in radians: a = 2 sqrt(J/tau) for b = 1/2
    T = np.array([r.tf for r in results])
    b, log_a = np.polyfit(np.log(theta), np.log(T), 1)
    return np.exp(log_a), b


@pytest.mark.parametrize("i, a_paper, b_paper, a_tol", [(0, 14.4371, 0.5000, 0.01), (1, 14.4371, 0.5000, 0.01),
                                                        (2, 19.7292, 0.5033, 0.02)])
def test_table3_time_fits(principal_sweeps, i, a_paper, b_paper, a_tol):
    res = principal_sweeps[i]
    assert all(r.converged for r in res)
    a, b = _fit(res)
    assert abs(a - a_paper) <= a_tol * a_paper, (a, a_paper)
    if i < 2:
        assert abs(b - 0.5) <= 0.01, b
    else:
        assert abs(b - b_paper) <= 0.01, b


def test_table3_energy_fit_x(principal_sweeps):
    """E = c theta + d about x: c = 78.0329, d = -0.0225 (Table 3). J_r is not in Table 1 and was inferred
    from this c for a continuous bang-bang profile, so this checks the energy bookkeeping (eq. 28 at
    the nodes, eq. 57) against the discrete solutions, not J_r itself."""
    res = principal_sweeps[0]
    theta = np.deg2rad(PAPER_ANGLES_DEG)
    c, d = np.polyfit(theta, [r.energy for r in res], 1)
    assert abs(c - 78.0329) < 0.01 * 78.0329 and abs(d) < 0.5, (c, d)
    assert all(r.energy_dense <= r.energy * (1 + 1e-9) for r in res)


@pytest.mark.parametrize("i", [0, 1, 2])
def test_double_integrator_limit_until_saturation(principal_sweeps, sc, i):
    """T = 2 sqrt(theta J_ii / tau_max) while the rotor momentum needed, tau_max T / 2, is available."""
    tau = sc.tau_max()[i]
    h_max = np.abs(sc.A_r[i]).sum() * sc.r_max                       # body momentum at rotor saturation
    for a_deg, r in zip(PAPER_ANGLES_DEG, principal_sweeps[i]):
        theta = np.deg2rad(a_deg)
        T_di = 2.0 * np.sqrt(theta * sc.J[i, i] / tau)
        if tau * T_di / 2.0 < 0.98 * h_max:
            assert abs(r.tf / T_di - 1.0) < 1e-3, (a_deg, r.tf, T_di)   # K = 30 FOH ramp costs ~2e-4
        else:
            assert r.tf > T_di                                         # saturation slows the slew
    # the z axis saturates inside the paper's grid, x and y do not
    saturates_at_180 = tau * np.sqrt(np.pi * sc.J[i, i] / tau) > h_max
    assert saturates_at_180 == (i == 2)


def test_bang_bang_and_bounds(principal_sweeps, sc):
    for i in range(3):
        for r in principal_sweeps[i]:
            assert r.max_abs_torque <= sc.u_max * (1 + 1e-6)
            assert np.abs(r.x[:, MOMENTUM]).max() <= sc.r_max * (1 + 1e-6)        # eqs. 13, 60 at the nodes
            # between nodes (quadratic r under the FOH torque), checked at 20 points per interval; the
            # OPT enforces it at 1/4, 1/2, 3/4 of each interval, leaving < 0.1 % overshoot
            assert r.max_abs_momentum <= sc.r_max * (1 + 1e-3)
    # 60 deg about x: every rotor torque sits at +-u_max except around the single switch
    r = principal_sweeps[0][list(PAPER_ANGLES_DEG).index(60)]
    at_limit = np.isclose(np.abs(r.u), sc.u_max, atol=1e-4 * sc.u_max)
    assert at_limit.mean() >= 0.9
    assert np.all(np.sign(r.u[0]) == -np.sign(r.u[-1]))                # accelerate, then brake
    for j in range(4):                                                   # one switch per rotor
        assert np.count_nonzero(np.diff(np.sign(r.u[:, j]))) == 1
    # 180 deg about z saturates the rotors: momentum at the bound, torque off while coasting
    rz = principal_sweeps[2][-1]
    assert rz.max_abs_momentum > 0.99 * sc.r_max
    assert np.isclose(np.abs(rz.x[:, MOMENTUM]).max(), sc.r_max, rtol=1e-4)


def test_non_principal_60deg_resimulated(sc):
    axis = np.array([1.0, 2.0, 3.0]) / np.sqrt(14.0)
    r = solve_axis_angle(axis, np.deg2rad(60.0))
    assert r.converged
    assert r.final_attitude_error_rad <= 1e-3 and r.final_rate_rad_s <= 1e-3
    assert r.J_vc <= 1e-5 and r.J_tr <= 1e-5
    assert r.max_abs_torque <= sc.u_max * (1 + 1e-6) and r.max_abs_momentum <= sc.r_max * (1 + 1e-3)
    assert 19.0 < r.tf < 23.0          # the paper's arbitrary-axis 60 deg slew took ~21.3 s (section VI.A)
    ref = r.to_reference()
    assert ref.K == 30 and ref.report.converged and np.isclose(ref.t[-1], r.tf)


def test_between_arbitrary_orientations_and_compiled_cache(sc):
    q0 = axis_angle_to_quat([0.3, -1.0, 0.2], 1.1)
    qf = axis_angle_to_quat([-0.5, 0.4, 1.0], 2.0)
    r1 = solve_min_time_slew(q0, qf)
    r2 = solve_min_time_slew(q0, qf)
    assert r1.converged and r2.compiled and abs(r1.tf - r2.tf) < 1e-6
    assert r1.final_attitude_error_rad <= 1e-3 and r1.final_rate_rad_s <= 1e-3
    # same rotation in the opposite sign of q_final: same answer (q ~ -q)
    r3 = solve_min_time_slew(q0, -qf)
    assert abs(r3.tf - r1.tf) < 1e-6
    # picklable entry point and result (process pools)
    pickle.loads(pickle.dumps(solve_min_time_slew))
    assert isinstance(pickle.loads(pickle.dumps(r1)), SlewResult)


def test_power_energy_and_rate_constraints(sc):
    axis, th = [1.0, 2.0, 3.0], np.deg2rad(60)
    free = solve_axis_angle(axis, th)
    p = solve_axis_angle(axis, th, p_max=5.0)
    assert p.converged and p.tf > free.tf
    node_power = np.abs(p.u * p.x[:, MOMENTUM]).sum(1) / sc.J_r             # eq. 27 at the nodes (eq. 56)
    assert node_power.max() <= 5.0 * (1 + 1e-4) and free.peak_power > 5.0
    e = solve_axis_angle(axis, th, e_max=60.0)
    assert e.converged and e.tf > free.tf and e.energy <= 60.0 * 1.01 and free.energy > 60.0
    w = solve_axis_angle([1.0, 0, 0], th, w_max=0.03)
    assert w.converged and np.linalg.norm(w.x[:, RATE], axis=1).max() <= 0.03 * (1 + 1e-6)
    # rate-limited eigenaxis slew: accelerate, coast, brake: T = theta / w + w J / tau
    T = th / 0.03 + 0.03 * sc.J[0, 0] / sc.tau_max()[0]
    assert abs(w.tf - T) / T < 5e-3


def test_heuristic_tf_lower_bound_falls_back(monkeypatch):
    """If the default t_f lower bound (0.7 x estimate) were active at the solution, the slew is re-solved
    without it: force it with a wrong, 2x too large estimate."""
    import adcs_planner.min_time_slew as mts
    good = solve_axis_angle([1.0, 0, 0], np.deg2rad(60), verify=False, use_cache=False)
    true_est = mts.eigenaxis_time_estimate
    monkeypatch.setattr(mts, "eigenaxis_time_estimate", lambda q0, qf, sc: 2.0 * true_est(q0, qf, sc))
    r = solve_axis_angle([1.0, 0, 0], np.deg2rad(60), verify=False, use_cache=False)
    assert r.converged and abs(r.tf - good.tf) < 1e-5
