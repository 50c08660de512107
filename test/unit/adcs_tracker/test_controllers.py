"""The controllers by name (adcs_tracker.controllers): what the tracker node designs for a reference with
``controller:=tvlqr|eigenaxis|bang_coast_bang``, on one step grid, flown by the same loop."""
import numpy as np
import pytest

from adcs_planner.quaternion import quat_angle
from adcs_planner.state import MOMENTUM, QUAT, RATE
from adcs_tracker.baselines import BASELINES, BaselineController, Targets, build_baseline
from adcs_tracker.controllers import CONTROLLERS, design_controller
from adcs_tracker.lqr import TrackerGains, design_tracker
from adcs_tracker.simulate import simulate
from adcs_tracker.synthetic import synthetic_reference


@pytest.fixture(scope="module")
def slew(sc):
    """One rest-to-rest slew (34 deg) in a 60-s window, no observation flagged: its target is the end."""
    return synthetic_reference("bang_bang", T=60.0, h=1.0, seed=2, sc=sc, n_slews=1, observe_every=0)


def test_the_names_are_the_comparisons():
    from adcs_tracker.comparison import CONTROLLERS as compared
    assert CONTROLLERS == compared == ("tvlqr", *BASELINES)


def test_tvlqr_is_the_papers_design(sc, slew):
    got, want = design_controller(slew, sc, "tvlqr", dt=0.1, alpha=20.0), design_tracker(slew, sc, dt=0.1,
                                                                                       alpha=20.0)
    assert isinstance(got, TrackerGains)
    assert np.array_equal(got.K, want.K) and np.array_equal(got.t, want.t)


@pytest.mark.parametrize("dt", [0.1, 0.3, None])
def test_a_baseline_flies_the_tvlqrs_step_grid(sc, dt):
    """dt is snapped as the TV-LQR's (nodes are steps; None: the node spacing), so the plant that steps the
    reference steps either controller alike."""
    ref = synthetic_reference("smooth", T=12.0, h=1.0, seed=1, sc=sc, level=0.3)
    lqr = design_tracker(ref, sc, dt=dt)
    for name in BASELINES:
        c = design_controller(ref, sc, name, dt=dt, Q=np.eye(10), alpha=3.0)    # LQR weights: ignored
        assert isinstance(c, BaselineController) and c.name == name
        assert c.N == lqr.N and np.abs(c.t - lqr.t).max() <= 1e-12
        assert np.allclose(c.x_ref[0, MOMENTUM], ref.x[0, MOMENTUM])
        assert c.schedule_id == ref.schedule_id


def test_a_baseline_aims_at_the_references_observations_else_its_end(sc):
    ref = synthetic_reference("smooth", T=12.0, h=1.0, seed=1, sc=sc, level=0.3, observe_every=4)
    tg = Targets.from_reference(ref)
    assert np.array_equal(tg.t, [4.0, 8.0, 12.0]) and np.allclose(tg.q, ref.x[[4, 8, 12], QUAT])
    ref.observe[:] = False
    ref.observe[0] = True              # only the start flagged: nothing ahead to observe, the end is the target
    tg = Targets.from_reference(ref)
    assert np.array_equal(tg.t, [12.0]) and np.allclose(tg.q, ref.x[-1:, QUAT])


def test_each_controller_flies_the_slew_to_its_end(sc, slew):
    """The same loop (simulate, the plant J~) flies each one; the baselines end within 1 mrad of the slew's
    final attitude at rest, within the torque bound."""
    q_end = slew.x[-1, QUAT]
    for name in CONTROLLERS:
        c = design_controller(slew, sc, name, dt=0.1)
        sim = simulate(c, plant_spacecraft=sc.perturbed(), x0=slew.x[0])
        assert quat_angle(q_end, sim.x[-1, QUAT]) < 1e-3, name
        assert np.linalg.norm(sim.x[-1, RATE]) < 1e-4, name
        assert np.abs(sim.u_cmd).max() <= sc.u_max * (1 + 1e-12)


def test_same_commands_as_the_baseline_built_by_hand(sc, slew):
    """design_controller(bang_coast_bang) is build_baseline on the reference's end as the one target."""
    c = design_controller(slew, sc, "bang_coast_bang", dt=0.1)
    by_hand = build_baseline("bang_coast_bang", Targets(t=[60.0], q=slew.x[-1:, QUAT], q0=slew.x[0, QUAT]),
                             np.round(np.arange(601) * 0.1, 12), sc, r0=slew.x[0, MOMENTUM])
    x = slew.x[20] + np.r_[np.zeros(4), 1e-3, -2e-3, 1e-3, np.zeros(4)]
    for k in (0, 200, 450, 600):
        assert np.allclose(c.command(k, x), by_hand.command(k, x), rtol=0, atol=1e-12)


def test_an_unknown_controller_is_refused_by_name(sc, slew):
    with pytest.raises(ValueError, match="controller: expected one of tvlqr, eigenaxis, bang_coast_bang"):
        design_controller(slew, sc, "pid")


def test_a_switched_controller_commands_each_step_with_the_design_in_force(sc, slew):
    """The TV-LQR for steps 0..99, the eigenaxis baseline from 100, the TV-LQR with other torque weights from
    300 (one step grid; the slew has no observation node, so alpha would change nothing): each step's
    command is that design's, and simulate flies it as one controller."""
    from adcs_tracker.controllers import SwitchedController
    laws = [design_controller(slew, sc, "tvlqr", dt=0.1, alpha=10.0), design_controller(slew, sc, "eigenaxis",
            dt=0.1), design_controller(slew, sc, "tvlqr", dt=0.1, R=np.full(4, 1e3))]
    switched = SwitchedController(laws, [0, 100, 300])
    assert switched.N == laws[0].N and switched.t is laws[0].t
    x = simulate(switched, closed_loop=True, plant_spacecraft=sc.perturbed()).x
    for k, law in ((0, 0), (99, 0), (100, 1), (299, 1), (300, 2), (switched.N - 1, 2)):
        assert np.array_equal(switched.command(k, x[k]), laws[law].command(k, x[k]))
        assert np.array_equal(switched.command_info(k, x[k])["torque"], laws[law].command(k, x[k]))
    assert not np.array_equal(laws[0].command(300, x[300]), laws[2].command(300, x[300]))


def test_a_switched_controller_refuses_what_it_cannot_fly(sc, slew):
    from adcs_tracker.controllers import SwitchedController
    a, b = design_tracker(slew, sc, dt=0.1), design_tracker(slew, sc, dt=0.2)
    with pytest.raises(ValueError, match="not on one step grid"):
        SwitchedController([a, b], [0, 5])
    with pytest.raises(ValueError, match="must start at 0 and increase"):
        SwitchedController([a, a], [0, 0])
    with pytest.raises(ValueError, match="must start at 0"):
        SwitchedController([a], [3])
