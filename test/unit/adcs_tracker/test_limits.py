"""Caps of the tracker and the plant (adcs_tracker.limits): a reference over MAX_STEPS is refused before
anything is allocated; the plant refuses a bad initial state and a bad step duration, changing nothing."""
from __future__ import annotations

import numpy as np
import pytest

from adcs_planner.reference import ReferenceTrajectory
from adcs_tracker import lqr
from adcs_tracker.limits import MAX_STEPS, MIN_MAX_DURATION_S, check_reference_size, default_max_duration
from adcs_tracker.plant import GyrostatPlant
from adcs_tracker.simulate import simulate
from adcs_tracker.synthetic import synthetic_reference

REST = np.r_[0.0, 0.0, 0.0, 1.0, np.zeros(7)]


def _two_node_reference(horizon: float) -> ReferenceTrajectory:
    return ReferenceTrajectory(t=[0.0, horizon], x=[REST, REST], u=np.zeros((2, 4)))


def test_a_million_steps_is_refused_naming_node_times_and_dt():
    with pytest.raises(ValueError, match=r"^node_times/dt: a 100000-s reference at dt = 0\.1 s is 1000000 control "
                                         r"steps, over the cap of 200000"):
        check_reference_size(1e5, 0.1)
    assert check_reference_size(2e4, 0.1) == MAX_STEPS                     # at the cap: allowed
    assert check_reference_size(600.0, None, 601) == 600


@pytest.mark.parametrize("horizon, dt, nodes, name", [
    (float("nan"), 0.1, 2, "node_times"), (0.0, 0.1, 2, "node_times"), (600.0, float("inf"), 2, "dt"),
    (600.0, -0.1, 2, "dt"), (600.0, None, MAX_STEPS + 2, "node_times"),
])
def test_bad_sizes_name_the_input(horizon, dt, nodes, name):
    with pytest.raises(ValueError, match=rf"^{name}: "):
        check_reference_size(horizon, dt, nodes)


def test_design_tracker_refuses_before_allocating(monkeypatch):
    def never(*a, **k):
        raise AssertionError("the step grid was built before the size check")
    monkeypatch.setattr(lqr, "step_grid", never)
    with pytest.raises(ValueError, match=r"^node_times/dt: .* 1000000 control steps"):
        lqr.design_tracker(_two_node_reference(1e5), dt=0.1)


def test_plant_refuses_a_bad_initial_state():
    for x0, what in [(np.r_[0, 0, 0, 0.5, np.zeros(7)], r"not a unit quaternion \(norm 0\.5\)"),
                     (np.r_[0, 0, 0, 0, np.zeros(7)], r"not a unit quaternion \(norm 0\)"),
                     (np.r_[REST[:4], np.nan, np.zeros(6)], "must be finite"),
                     (np.r_[REST[:10], np.inf], "must be finite"),
                     ("abc", "expected 11 numbers"), (np.zeros(10), "expected 11 values")]:
        with pytest.raises(ValueError, match=rf"^initial_state: .*{what}"):
            GyrostatPlant(None, x0, 0.1)
    plant = GyrostatPlant(None, np.r_[0, 0, 0, 1.0 + 1e-9, np.zeros(7)], 0.1)   # within UNIT_TOL: renormalized
    assert np.linalg.norm(plant.x[:4]) == pytest.approx(1.0, abs=1e-15)
    with pytest.raises(ValueError, match="^initial_state: "):
        plant.reset(np.r_[0, 0, 0, 2.0, np.zeros(7)])


@pytest.mark.parametrize("duration", [float("nan"), float("inf"), -0.1, 0.0, MIN_MAX_DURATION_S * 1.01, 1e9])
def test_plant_refuses_a_bad_step_duration_and_changes_nothing(duration):
    plant = GyrostatPlant(None, None, 0.1)
    before = (plant.x.copy(), plant.t, plant.step_index)
    with pytest.raises(ValueError, match=r"^duration: a step must be finite, > 0 and <= max_duration = 60 s"):
        plant.step([0.01, 0.0, 0.0, 0.0], dt=duration)
    assert np.array_equal(plant.x, before[0]) and (plant.t, plant.step_index) == before[1:]


def test_default_and_explicit_duration_caps():
    assert default_max_duration(0.1) == MIN_MAX_DURATION_S                  # a 1-s node-spacing tracker runs
    assert default_max_duration(10.0) == 100.0                              # 10 x dt
    plant = GyrostatPlant(None, None, 0.1, max_duration=0.5)
    plant.step(np.zeros(4), dt=0.5)
    with pytest.raises(ValueError, match=r"^duration: .*<= max_duration = 0\.5 s, got 0\.6"):
        plant.step(np.zeros(4), dt=0.6)
    with pytest.raises(ValueError, match="^max_duration: "):
        GyrostatPlant(None, None, 1.0, max_duration=0.5)


def test_simulate_runs_a_reference_whose_longest_step_is_past_the_default_cap(sc):
    """Non-uniform node spacing: the longest tracker step is 80 s, past the default max(10 x 1 s, 60 s)."""
    ref = synthetic_reference("smooth", T=20.0, h=1.0, seed=3)
    t = np.r_[ref.t, ref.t[-1] + 80.0]
    x = np.vstack([ref.x, ref.x[-1]])
    x[-1, 4:7] = 0.0
    long = ReferenceTrajectory(t=t, x=x, u=np.vstack([ref.u, np.zeros(4)]))
    gains = lqr.design_tracker(long, sc, dt=None)
    assert gains.dt_steps.max() == pytest.approx(80.0) and gains.dt == pytest.approx(1.0)
    sim = simulate(gains, closed_loop=False, plant_spacecraft=sc.perturbed())
    assert np.all(np.isfinite(sim.x)) and len(sim.x) == gains.N + 1
