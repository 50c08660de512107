"""spacecraft_gnc.loop.plant_run: the plant's run without ROS, rule by rule, and whole runs against the
in-process closed loop (adcs_tracker.simulate) and an independent plant stepped by hand."""
from __future__ import annotations

import copy
import functools
import math
from pathlib import Path

import numpy as np
import pytest

from adcs_planner.spacecraft import default_spacecraft
from adcs_planner.state import MOMENTUM, NU
from adcs_tracker.lqr import design_tracker
from adcs_tracker.plant import GyrostatPlant
from adcs_tracker.simulate import simulate
from adcs_tracker.synthetic import synthetic_reference
from spacecraft_gnc.loop.plant_run import (MAX_AHEAD_S, MAX_STEP_NODES, OFFER_PERIOD, STATUS_PERIOD, TIME_LIMIT_S,
                                           PlantRun, plant_class, run_start_ns)

DT = 0.1
SC = default_spacecraft().perturbed()
S = 10**9


@functools.lru_cache(maxsize=None)
def _synthetic(T: float, h: float):
    return synthetic_reference("smooth", T=T, h=h, seed=5)


def reference(T=3.0, h=1.0, converged=True):
    ref = copy.deepcopy(_synthetic(T, h))
    ref.report.converged = converged
    ref.report.status = "converged" if converged else "max iterations"
    return ref


def make_plant(x0, t0, max_duration):
    return GyrostatPlant(SC, x0, DT, t0=t0, max_duration=max_duration)


def start(ref=None, **kw):
    ref = reference() if ref is None else ref
    rid = kw.pop("reference_id", "ref-a")
    args = dict(start_ns=5 * S, now_ns=0, first_run=True, make_plant=make_plant, dt=DT, wall_now=100.0)
    args.update(kw)
    return PlantRun.start(ref, rid, **args)


def command(run, u=(0.01, -0.02, 0.03, -0.04), duration=DT, reference_id=None, run_id=None, step=None, wall=101.0):
    return run.check_command(np.asarray(u, dtype=float), duration, run.reference_id if reference_id is None
                             else reference_id, run.run_id if run_id is None else run_id,
                             run.step if step is None else step, wall)


# -- the start-time rule ---------------------------------------------------------------------------------------
def test_a_run_starts_at_the_references_start_time_or_now_if_that_has_passed():
    assert run_start_ns(7 * S, 2 * S, 30.0, first_run=False) == 7 * S
    assert run_start_ns(2 * S, 7 * S, 30.0, first_run=False) == 7 * S          # time never runs backwards


def test_only_a_first_run_may_start_more_than_a_day_ahead():
    far = int((MAX_AHEAD_S + 10.0) * S)
    assert run_start_ns(far, 0, 30.0, first_run=True) == far
    with pytest.raises(ValueError, match=r"^start_time: .* more than 86400 s after the plant's time"):
        run_start_ns(far, 0, 30.0, first_run=False)
    assert run_start_ns(int(MAX_AHEAD_S * S), 0, 30.0, first_run=False) == int(MAX_AHEAD_S * S)


def test_a_run_must_end_within_int32_seconds():
    horizon = 100.0
    last_ok = int((TIME_LIMIT_S - horizon - 1.0) * S)
    assert run_start_ns(last_ok, 0, horizon, first_run=True) == last_ok
    with pytest.raises(ValueError, match=r"^start_time: the run would end after 2147483647 s"):
        run_start_ns(int((TIME_LIMIT_S - horizon) * S), 0, horizon, first_run=True)


# -- the plant ------------------------------------------------------------------------------------------------
def test_the_builtin_plant_is_the_cores_gyrostat_and_basilisk_is_checked():
    assert plant_class("builtin", SC, "perturbed") is GyrostatPlant
    with pytest.raises(ValueError, match="^backend: builtin or basilisk, got 'rk45'"):
        plant_class("rk45", SC, "perturbed")
    from adcs_tracker import basilisk_plant
    if not basilisk_plant.available():
        with pytest.raises(ValueError, match=r"^backend: basilisk is not installed here \(make setup-basilisk\)"):
            plant_class("basilisk", default_spacecraft(), "nominal")
    else:
        assert plant_class("basilisk", default_spacecraft(), "nominal") is basilisk_plant.BasiliskPlant
        with pytest.raises(ValueError, match="^inertia: perturbed: .*triangle inequality"):
            plant_class("basilisk", SC, "perturbed")


# -- starting a run --------------------------------------------------------------------------------------------
def test_a_new_run_holds_the_references_start():
    ref = reference(T=4.0, h=0.5)
    run = start(ref, reference_id="ref-a", start_ns=3 * S, now_ns=1 * S, wall_now=42.0)
    np.testing.assert_array_equal(run.plant.x, make_plant(ref.x[0], 0.0, 1.0).x)   # x0, its quaternion normalized
    np.testing.assert_allclose(run.plant.x, ref.x[0], rtol=0, atol=1e-15)
    assert (run.reference_id, run.schedule_id, run.step, run.started, run.done) == ("ref-a", ref.schedule_id, 0,
                                                                                     False, False)
    assert (run.t0, run.t_end, run.start_ns, run.stamp_ns, run.elapsed) == (0.0, 4.0, 3 * S, 3 * S, 0.0)
    assert run.plant.max_duration == MAX_STEP_NODES * 0.5                       # two node intervals
    assert run.peak_momentum == float(np.max(np.abs(ref.x[0][MOMENTUM])))
    assert run.wall_start == run.wait_since == 42.0 and run.last_duration == DT
    assert len(run.run_id) == 12 and run.run_id != start(ref).run_id            # a new id every run
    assert set(run.counts.as_dict().values()) == {0}


def test_the_step_cap_is_never_below_the_plants_step():
    run = start(reference(T=0.1, h=0.01))
    assert run.plant.max_duration == DT


def test_an_unconverged_reference_is_refused_unless_accepted():
    ref = reference(converged=False)
    with pytest.raises(ValueError, match=r"did not converge \('max iterations'\); set accept_unconverged"):
        start(ref)
    assert start(ref, accept_unconverged=True).reference_id == "ref-a"


def test_a_start_time_or_plant_the_run_cannot_take_is_refused():
    with pytest.raises(ValueError, match="^start_time: "):
        start(start_ns=int((MAX_AHEAD_S + 1) * S), first_run=False)
    ref = reference()
    ref.x[0, 0] = np.nan
    with pytest.raises(ValueError):
        start(ref)


# -- the command gate ------------------------------------------------------------------------------------------
def test_a_command_for_the_current_step_is_applied_and_starts_the_loop():
    run = start()
    verdict = command(run, duration=0.25, wall=123.0)
    assert verdict.applied and verdict.duration == 0.25 and verdict.log == ""
    np.testing.assert_array_equal(verdict.u, [0.01, -0.02, 0.03, -0.04])
    assert run.started and run.wall_start == 123.0 and run.counts.commands == 1
    assert command(run, duration=0.0).duration == DT                             # 0: the plant's dt
    assert run.wall_start == 123.0                                                # from the first command


@pytest.mark.parametrize("u, duration", [((np.nan, 0, 0, 0), DT), ((0, np.inf, 0, 0), DT), ((0, 0, 0, 0), np.nan),
                                         ((0, 0, 0, 0), -np.inf), ((0, 0, 0, 0), np.inf)])
def test_a_non_finite_torque_or_duration_is_counted_as_nan(u, duration):
    run = start()
    verdict = command(run, u=u, duration=duration)
    assert verdict.outcome == "rejected_nan" and verdict.error and "not finite" in verdict.log
    assert (run.counts.rejected_nan, run.counts.rejected_duration, run.counts.commands, run.started) == (1, 0, 0, False)


@pytest.mark.parametrize("duration", [-1e-9, -0.5, 2.0 + 1e-9, 1e9])
def test_a_negative_or_over_long_duration_is_counted_as_its_own_reason(duration):
    run = start()                                   # nodes 1 s apart: at most 2 s
    verdict = command(run, duration=duration)
    assert verdict.outcome == "rejected_duration" and verdict.error
    assert ("negative" if duration < 0 else "above max 2 s (2 node intervals)") in verdict.log
    assert (run.counts.rejected_duration, run.counts.rejected_nan, run.counts.commands) == (1, 0, 0)
    assert command(run, duration=2.0).applied       # the cap itself is allowed


def test_a_command_of_another_reference_or_run_is_counted_and_logged_three_times():
    run = start()
    verdicts = [command(run, reference_id="other") for _ in range(3)] + [command(run, run_id="r0")]
    assert [v.outcome for v in verdicts] == ["rejected_reference"] * 4
    assert [bool(v.log) for v in verdicts] == [True, True, True, False]
    assert not verdicts[0].error and "the plant runs 'ref-a'" in verdicts[0].log
    assert run.counts.rejected_reference == 4 and run.rejected == 4 and not run.started


def test_a_command_for_another_step_is_counted():
    run = start()
    verdict = command(run, step=1)
    assert verdict.outcome == "rejected_step" and "the plant is at step 0" in verdict.log
    assert (run.counts.rejected_step, run.counts.commands) == (1, 0)


def test_the_reasons_are_checked_in_order():
    """A command wrong in several ways is counted once, under the first reason of the gate."""
    run = start()
    assert command(run, u=(np.nan, 0, 0, 0), duration=-1.0, reference_id="x", step=9).outcome == "rejected_nan"
    assert command(run, duration=-1.0, reference_id="x", step=9).outcome == "rejected_duration"
    assert command(run, reference_id="x", step=9).outcome == "rejected_reference"
    assert sum(run.counts.as_dict().values()) == 3


def test_a_torque_of_the_wrong_size_is_an_error_naming_it():
    with pytest.raises(ValueError, match=r"^torque: 4 values"):
        command(start(), u=(0.0, 0.0, 0.0))


# -- stepping and the missing-command rule ---------------------------------------------------------------------
def test_advancing_keeps_the_books():
    ref = reference(T=2.0, h=1.0)
    run = start(ref)
    mirror = make_plant(ref.x[0], 0.0, 2.0)
    torques = [np.array([0.05, -0.05, 0.05, -0.05]) * (k + 1) for k in range(20)]
    peak = float(np.max(np.abs(ref.x[0][MOMENTUM])))
    for k, u in enumerate(torques):
        verdict = command(run, u=u, duration=DT)
        done = run.advance(verdict.u, verdict.duration, wall_now=200.0 + k)
        x = mirror.step(u, dt=DT)
        peak = max(peak, float(np.max(np.abs(x[MOMENTUM]))))
        np.testing.assert_array_equal(run.plant.x, x)
        np.testing.assert_array_equal(run.last_u, mirror.last_applied)
        assert (run.step, run.counts.steps, run.wait_since, run.last_duration) == (k + 1, k + 1, 200.0 + k, DT)
        assert run.stamp_ns == 5 * S + int(round(mirror.t * 1e9))
        assert done == (k == 19) == run.done
    assert run.peak_momentum == peak
    assert command(run).outcome == "ignored" and run.counts.commands == 20      # a done run takes nothing


def test_the_missing_command_rule_holds_the_last_applied_torque_or_zero():
    run = start()
    verdict = command(run, u=(0.1, 0.2, -0.1, 0.0), duration=0.3)
    run.advance(verdict.u, verdict.duration, wall_now=0.0)
    u, duration = run.missing_command("hold")
    np.testing.assert_array_equal(u, run.plant.last_applied)
    assert duration == 0.3
    u, duration = run.missing_command("zero")
    np.testing.assert_array_equal(u, np.zeros(NU))
    assert duration == 0.3 and run.counts.missing == 2
    with pytest.raises(ValueError, match="^missing_command: one of hold, zero"):
        run.missing_command("bogus")


def test_a_command_is_overdue_only_once_the_loop_has_started():
    run = start(wall_now=0.0)
    assert not run.overdue(1e6, timeout=1.0)                     # before the first command: wait forever
    verdict = command(run, wall=10.0)
    run.advance(verdict.u, verdict.duration, wall_now=10.0)
    assert not run.overdue(11.0, timeout=1.0) and run.overdue(11.001, timeout=1.0)


def test_real_time_steps_with_the_command_taken_since_the_last_tick_else_the_rule():
    run = start()
    verdict = command(run, u=(0.1, 0, 0, 0), duration=DT)
    run.pending = (verdict.u, verdict.duration)
    u, duration = run.take_pending("zero")
    np.testing.assert_array_equal(u, [0.1, 0, 0, 0])
    assert run.pending is None and run.counts.missing == 0
    run.advance(u, duration, wall_now=0.0)
    u, duration = run.take_pending("hold")
    np.testing.assert_array_equal(u, run.plant.last_applied)
    assert run.counts.missing == 1


# -- offers and reports ----------------------------------------------------------------------------------------
def test_the_state_is_offered_to_each_new_subscriber_and_again_every_offer_period():
    run = start(wall_now=0.0)
    assert not run.offer_due(0, 0.0)                     # nobody listens
    assert run.offer_due(1, 0.1) and not run.offer_due(1, 0.2)
    assert run.offer_due(2, 0.3)                         # a new subscriber
    assert not run.offer_due(1, 0.3 + OFFER_PERIOD - 0.01) and run.offer_due(1, 0.3 + OFFER_PERIOD)
    command(run)
    assert not run.offer_due(5, 1e6)                     # the loop runs: no more offers


def test_progress_is_due_every_status_period_once_the_loop_runs():
    run = start(wall_now=0.0)
    assert not run.status_due(10.0)
    command(run, wall=10.0)
    assert run.status_due(10.0) and not run.status_due(10.0 + STATUS_PERIOD - 0.01)
    assert run.status_due(10.0 + STATUS_PERIOD)


def test_the_status_names_plantstatus_fields():
    run = start(wall_now=0.0)
    for k in range(5):
        verdict = command(run, wall=1.0)
        run.advance(verdict.u, verdict.duration, wall_now=1.0)
    command(run, duration=-1.0)
    status = run.status(wall_now=3.0)
    assert (status["step"], status["steps"], status["commands"], status["rejected_duration"]) == (5, 5, 5, 1)
    assert status["wall_time"] == 2.0 and math.isclose(status["sim_time"], 0.5, rel_tol=1e-12)
    assert status["real_time_factor"] == status["sim_time"] / 2.0 and status["sim_time_end"] == 3.0
    assert run.status(wall_now=1.0)["real_time_factor"] == math.inf
    msg = (Path(__file__).resolve().parents[3] / "msg_defs" / "msg" / "PlantStatus.msg").read_text()
    fields = {line.split()[1] for line in msg.splitlines() if line.strip() and not line.startswith("#")}
    assert set(status) <= fields                               # every value is a PlantStatus field


# -- whole runs without ROS ------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def loop():
    """A 3-s reference and its tracker's gains (one design for the module's whole runs)."""
    ref = reference(T=3.0, h=1.0)
    return ref, design_tracker(ref, default_spacecraft(), dt=DT)


def test_a_whole_run_driven_by_the_tracker_equals_the_in_process_closed_loop(loop):
    """The lock-step loop through the run's rules (commands from TrackerGains.command_info answering each
    state, as tracker_node does) flies the same states as adcs_tracker.simulate, bit for bit."""
    ref, gains = loop
    expected = simulate(gains, closed_loop=True, plant_spacecraft=SC)
    run = start(ref)
    states = [run.plant.x.copy()]
    while not run.done:
        k = run.step
        info = gains.command_info(k, run.plant.x)
        verdict = command(run, u=info["torque"], duration=gains.dt_steps[k])
        assert verdict.applied
        run.advance(verdict.u, verdict.duration, wall_now=0.0)
        states.append(run.plant.x.copy())
    np.testing.assert_array_equal(np.array(states), expected.x)
    assert (run.step, run.counts.steps, run.counts.commands, run.counts.missing) == (gains.N,) * 3 + (0,)
    assert run.peak_momentum == float(np.max(np.abs(expected.x[:, MOMENTUM])))


@pytest.mark.parametrize("rule", ["hold", "zero"])
def test_a_whole_run_with_lost_and_bad_commands_follows_the_rules(loop, rule):
    """Every third command is lost (the rule steps instead), every fifth step first gets a bad one (counted,
    nothing applied): the run ends on time with the counts adding up, and the states equal an independent
    plant stepped with what the rules say it gets."""
    ref, gains = loop
    run = start(ref)
    mirror = make_plant(ref.x[0], 0.0, 2.0)
    lost = bad = 0
    while not run.done:
        k = run.step
        if k % 5 == 4:
            bad += 1
            assert not command(run, u=(np.nan, 0, 0, 0)).applied
        if k % 3 == 2:
            lost += 1
            u, duration = run.missing_command(rule)
            expected_u = mirror.last_applied if rule == "hold" else np.zeros(NU)
        else:
            verdict = command(run, u=gains.command_info(k, run.plant.x)["torque"], duration=gains.dt_steps[k])
            u, duration, expected_u = verdict.u, verdict.duration, verdict.u
        run.advance(u, duration, wall_now=0.0)
        np.testing.assert_array_equal(run.plant.x, mirror.step(expected_u, dt=duration))
    c = run.counts
    assert run.step == c.steps == gains.N == c.commands + c.missing
    assert (c.missing, c.rejected_nan, run.rejected) == (lost, bad, bad)
    assert math.isclose(run.elapsed, 3.0, abs_tol=1e-9)


# -- continuation (a replan of the rest) ----------------------------------------------------------------------
def _tail(ref, j):
    tail = copy.deepcopy(ref)
    tail.t, tail.x, tail.u, tail.observe = ref.t[j:], ref.x[j:], ref.u[j:], ref.observe[j:]
    return tail


def test_a_reference_continuing_the_run_at_the_plants_now_is_handed_over():
    ref = reference(T=5.0)
    run = start(ref)
    assert run.continuation(_tail(ref, 2), 5 * S) is None                  # not started: a run of its own
    for _ in range(20):                                                  # to t = 2 s, a node
        assert command(run).applied
        run.advance(np.zeros(NU), DT, 101.0)
    x, step, run_id = run.plant.x.copy(), run.step, run.run_id
    assert run.continuation(_tail(ref, 2), 5 * S) == ""                   # node 2 at the plant's now, stamp 7 s
    assert "plant is at t = 2" in run.continuation(_tail(ref, 3), 5 * S)   # too early: refused, says why
    assert "stamp" in run.continuation(_tail(ref, 2), 6 * S)               # another clock: refused
    assert run.continuation(reference(T=9.0), 5 * S) is None               # starts at t0: a run of its own
    run.hand_over(_tail(ref, 2), "ref-b")
    assert (run.reference_id, run.run_id, run.step, run.handovers) == ("ref-b", run_id, step, 1)
    assert np.array_equal(run.plant.x, x) and run.t_end == 5.0
    assert command(run, reference_id="ref-a").outcome == "rejected_reference"
    assert command(run).applied                                           # the same step, the new reference
