"""spacecraft_gnc.loop.reconfiguration: the hand-over rules after a wheel fault, without ROS: the replan's
node, the run step a continuing reference starts at, the planner's watch (which state, when, which
wheels), the tracker's hold of the hand-over state and its books (the failed wheel's torque exactly 0)."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from adcs_planner.spacecraft import default_spacecraft
from spacecraft_gnc.loop.reconfiguration import (DROP, EXPIRED, HOLD, HandoverHold, ReplanWatch, TrackerWheels,
                                                 continuation_step, handover_time)

NODES = np.arange(0.0, 11.0)              # a reference's node times, 1 s apart
STEPS = np.round(np.arange(0.0, 10.05, 0.1), 10)   # its gains' step times, 0.1 s apart


def test_the_handover_node_is_the_first_node_strictly_after_the_detection():
    assert handover_time(NODES, 3.3) == 4.0
    assert handover_time(NODES, 4.0) == 5.0          # the detection's own step may be answered already
    assert handover_time(NODES, 9.2) is None          # the last node: nothing left to replan
    assert handover_time(NODES, -1.0) == 0.0


def test_a_continuing_reference_starts_at_the_run_step_of_its_first_node():
    assert continuation_step(STEPS, 0, 4.0) == 40
    assert continuation_step(STEPS[40:], 40, 7.0) == 70          # a second continuation, from step 40
    assert continuation_step(STEPS, 0, 0.0) is None              # the first node: a run of its own
    assert continuation_step(STEPS, 0, 4.05) is None             # not a step of the flown gains
    assert continuation_step(STEPS, 0, 12.0) is None


def _watch():
    watch = ReplanWatch(default_spacecraft().A_r)
    watch.flying("schedule", SimpleNamespace(t=NODES))
    return watch


def _x(v):
    return np.full(11, float(v))


def test_the_replan_waits_for_the_estimate_at_the_handover_node():
    watch = _watch()
    assert watch.state("truth", "run", 3.0, _x(1), 3 * 10**9) is None       # nothing due yet
    watch.state("estimate", "run", 3.0, _x(2), 3 * 10**9)
    assert watch.wheels("run", {1: ("residual", 3.3)}) is None              # due at t = 4 s
    assert watch.state("truth", "run", 4.0, _x(3), 4 * 10**9) is None        # an estimator runs: its state
    replan = watch.state("estimate", "run", 4.0, _x(4), 4 * 10**9 + 5)
    assert replan is not None and replan.t_start == 4.0 and replan.source == "estimate"
    assert np.array_equal(replan.x_start, _x(4)) and replan.failed == (1,) and replan.stamp_ns == 4 * 10**9 + 5
    assert replan.schedule == "schedule" and replan.previous.t is NODES and replan.run_id == "run"
    assert watch.state("estimate", "run", 4.0, _x(4), 4 * 10**9) is None      # one replan per news
    assert watch.wheels("run", {1: ("residual", 3.3)}) is None and watch.due is None   # the same news again


def test_without_an_estimator_the_plants_state_and_a_state_that_came_first():
    watch = _watch()
    watch.state("truth", "run", 6.0, _x(6), 6 * 10**9)                      # before the news
    replan = watch.wheels("run", {2: ("residual", 5.4)})
    assert replan is not None and replan.source == "truth" and np.array_equal(replan.x_start, _x(6))


def test_no_replan_without_three_axes_or_a_schedule_or_a_node_left():
    watch = _watch()
    watch.wheels("run", {0: ("residual", 2.0)})
    assert watch.wheels("run", {0: ("residual", 2.0), 2: ("residual", 3.0)}) is None
    assert "three axes" in watch.note and watch.due is None
    idle = ReplanWatch(default_spacecraft().A_r)
    assert idle.wheels("run", {1: ("", 2.0)}) is None and "no schedule" in idle.note
    late = _watch()
    assert late.wheels("run", {1: ("", 9.5)}) is None and "no node" in late.note


def test_the_hold_holds_the_handover_state_until_the_replan_or_the_wait():
    hold = HandoverHold(2.0)
    hold.expect("run", "ref-a", 4.0)
    assert hold.verdict("run", "ref-a", 3.9, 100.0) == ""          # before the node: answered
    assert hold.verdict("run", "ref-a", 4.0, 100.0) == HOLD
    assert hold.verdict("run", "ref-a", 4.0, 101.9) == HOLD
    assert hold.verdict("run", "ref-a", 4.0, 102.0) == EXPIRED     # the wait is over: flies on
    assert hold.verdict("run", "ref-a", 4.0, 103.0) == ""
    hold.expect("run", "ref-a", 4.0)
    assert hold.active("run") and not hold.active("other")
    assert hold.verdict("run", "ref-a", 4.0, 200.0) == HOLD
    hold.hand_over("ref-b")
    assert hold.verdict("run", "ref-a", 4.0, 201.0) == DROP        # the plant offers it again, as ref-b
    assert hold.verdict("run", "ref-b", 4.0, 201.0) == "" and not hold.active("run")


def test_the_trackers_books():
    wheels = TrackerWheels()
    flown = ("ref-a", SimpleNamespace(t=NODES))
    assert wheels.report({}, [], "run", flown, 5.0) == ""
    assert wheels.report({1: ("residual", 3.3)}, ["a", "b", "c", "d"], "run", flown, 5.0) == "b"
    assert wheels.failed == (1,) and wheels.redesigns == 1 and wheels.in_use() == ["a", "c", "d"]
    assert wheels.hold.at == ("run", "ref-a", 4.0)
    assert wheels.report({1: ("residual", 3.3)}, ["a", "b", "c", "d"], "run", flown, 5.0) == ""   # again
    u = np.array([0.01, -0.02, 0.03, 0.04])
    wheels.mask(u)
    assert u[1] == 0.0 and np.array_equal(u[[0, 2, 3]], [0.01, 0.03, 0.04])
    assert wheels.continues(STEPS, 0, "ref-b", 4.0) == 40 and wheels.handovers == 1 and wheels.hold.handed
    assert wheels.continues(STEPS, 0, "ref-c", 0.0) == 0 and wheels.handovers == 1
    state = SimpleNamespace(run_id="run", reference_id="ref-a", step=40)
    assert wheels.verdict(state, STEPS, 0, 0.0) == DROP
    no_wait = TrackerWheels()
    no_wait.report({3: ("residual", 3.3)}, [], "run", flown, 0.0)
    assert no_wait.hold.at is None and no_wait.names == ["rw1", "rw2", "rw3", "rw4"]
