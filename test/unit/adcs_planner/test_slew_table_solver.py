"""Slew table against the real Minimum-Time Slew solver and the committed config/slew_table.csv."""
from __future__ import annotations

import math

import numpy as np
import pytest

from adcs_planner import slew_table as st
from adcs_planner.quaternion import axis_angle_to_quat, quat_multiply

mts = pytest.importorskip("adcs_planner.min_time_slew")


def _committed():
    try:
        path = st.default_table_path()
    except FileNotFoundError:
        pytest.skip("config/slew_table.csv not computed yet")
    return path


def test_committed_table_is_the_full_grid():
    tab = st.SlewTable.from_csv(_committed())
    assert len(tab) == 8800
    want = {j.key for j in st.grid_jobs()}
    have = {st.row_key(a, th) for a, th in zip(tab.axis, tab.angle_deg)}
    assert have == want
    assert tab.converged.mean() > 0.95
    ok = tab.converged
    assert np.all(tab.tf[ok] > 0) and np.all(np.isfinite(tab.energy[ok]))


def test_real_solver_through_the_runner(tmp_path):
    jobs = st.grid_jobs(np.array([[0.0, 0.0, 1.0]]), [-30.0, 90.0])
    s = st.run_grid(tmp_path / "t.csv", jobs, options={"verify": False})
    tab = st.SlewTable.from_csv(tmp_path / "t.csv")
    assert s.computed == 2 and s.converged == 2
    # z-axis double-integrator limit 2 sqrt(theta J_zz / tau_z) (no momentum saturation at these angles)
    T_di = 2 * np.sqrt(np.radians(np.abs(tab.angle_deg)) * 6.0 / (0.06 * 4 * 0.26))
    assert np.all(tab.tf >= 0.995 * T_di) and np.all(tab.tf < 1.05 * T_di), (tab.tf, T_di)


def test_estimator_matches_direct_solve_off_grid():
    est = st.default_estimator()
    rng = np.random.default_rng(11)
    q_from = rng.normal(size=4)
    q_from /= np.linalg.norm(q_from)
    for _ in range(2):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        angle = rng.uniform(math.radians(20), math.radians(170))
        q_to = quat_multiply(q_from, axis_angle_to_quat(axis, angle))
        r = mts.solve_min_time_slew(q_from, q_to, K=30, verify=False)
        assert r.converged, r.status
        T, E = est.estimate(q_from, q_to)
        assert abs(T - r.tf) / r.tf < 0.04, (np.degrees(angle), T, r.tf)
        assert abs(E - r.energy) / r.energy < 0.06, (np.degrees(angle), E, r.energy)


def test_estimate_slew_exact_and_table_agree():
    q_from = np.r_[0.0, 0.0, 0.0, 1.0]
    q_to = axis_angle_to_quat([0.6, 0.0, 0.8], math.radians(75))
    exact = st.estimate_slew(q_from, q_to, exact=True)
    assert exact.success and "exact" in exact.method and math.isclose(exact.angle_rad, math.radians(75))
    _committed()
    table = st.estimate_slew(q_from, q_to)
    assert "table" in table.method and abs(table.t_min_s - exact.t_min_s) / exact.t_min_s < 0.04
