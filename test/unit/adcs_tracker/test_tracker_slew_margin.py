"""Tracking a minimum-time slew against the perturbed plant (J~, eq. 76).

A truly minimum-time slew saturates the rotors (bang-bang, 97% of the node torques at u_max), so no
feedback authority is left; and J~ differs from J by up to 76% (J~_xx = 15 vs 8.5 kg m^2), so the plant
needs far more torque than the reference's for the same motion. The usual practice is to plan with a
torque margin: the reference is the minimum-time slew of a spacecraft with u_max scaled by
``margin``, and the tracker then has the rest of u_max for feedback. With half of u_max kept for
feedback, the Table 5 bounds hold on the slew too.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from adcs_planner.min_time_slew import solve_min_time_slew
from adcs_planner.quaternion import axis_angle_to_quat
from adcs_planner.spacecraft import default_spacecraft
from adcs_tracker.simulate import track_reference

AXIS = np.array([1.0, 2.0, 3.0]) / np.sqrt(14.0)


@pytest.fixture(scope="module")
def runs():
    sc = default_spacecraft()
    q0, qf = np.array([0.0, 0.0, 0.0, 1.0]), axis_angle_to_quat(AXIS, np.radians(60.0))
    out = {}
    for scale in (1.0, 0.5):
        plan = dataclasses.replace(sc, u_max=sc.u_max * scale)
        slew = solve_min_time_slew(q0, qf, plan)
        assert slew.converged
        out[scale] = (slew, track_reference(slew.to_reference(), sc, dt=0.1))
    return sc, out


def test_slew_with_torque_margin_meets_table5(runs):
    sc, out = runs
    slew, run = out[0.5]
    closed, open_ = run.metrics["closed_loop"], run.metrics["open_loop"]
    assert closed["q_e_max"] <= 0.0653 and closed["q_e_avg"] <= 0.0085, closed
    assert open_["q_e_max"] >= 5.0 * closed["q_e_max"], (open_["q_e_max"], closed["q_e_max"])
    assert np.abs(run.closed_loop.u_cmd).max() <= sc.u_max + 1e-15
    # the reference itself respects the reduced bound and is bang-bang at it
    assert np.abs(slew.u).max() <= 0.5 * sc.u_max + 1e-9


def test_margin_costs_time_but_buys_tracking(runs):
    _, out = runs
    (fast, fast_run), (slow, slow_run) = out[1.0], out[0.5]
    assert slow.tf > fast.tf
    # double-integrator scaling: halving the torque stretches a rest-to-rest slew by about sqrt(2)
    assert slow.tf / fast.tf == pytest.approx(np.sqrt(2.0), rel=0.05)
    assert slow_run.metrics["closed_loop"]["q_e_max"] < 0.5 * fast_run.metrics["closed_loop"]["q_e_max"]
