"""The analysis of a run whose tracker parameters changed during it: the bag's designs (``tracker_design``,
stamped with the first state each one answered) are redone and flown in order, so the in-process loop is
the recorded one exactly; a bag without designs, or whose designs start after the run, is reported as such
and gets no transport comparison. The bags are written here with rclpy's serialization (no ROS process)."""
from __future__ import annotations

import numpy as np
import pytest

from spacecraft_gnc import bag as B
from spacecraft_gnc.ros import names

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")   # J~ is not a physical rigid body (eq. 76)

DT, SWITCH, RID = 0.1, 80, "ref-live"


@pytest.fixture(scope="module")
def live_change():
    """A run flown with alpha 10 for steps 0..79 and alpha 50 from step 80 (what the tracker does when
    alpha is set live), by hand: each torque is the design's in force, then the plant steps."""
    from adcs_planner.spacecraft import default_spacecraft
    from adcs_tracker.lqr import design_tracker
    from adcs_tracker.plant import GyrostatPlant
    from adcs_tracker.synthetic import synthetic_reference
    sc = default_spacecraft()
    ref = synthetic_reference("smooth", T=20.0, h=1.0, seed=5, sc=sc)
    ref.report.converged = True
    first, second = design_tracker(ref, sc, dt=DT, alpha=10.0), design_tracker(ref, sc, dt=DT, alpha=50.0)
    plant = GyrostatPlant(sc.perturbed(), ref.x[0], DT, t0=float(first.t[0]),
                          max_duration=float(first.dt_steps.max()))
    x, u = [plant.x.copy()], []
    for k in range(first.N):
        u.append((first if k < SWITCH else second).command(k, x[-1]))
        x.append(plant.step(u[-1], dt=first.dt_steps[k]).copy())
    return ref, first, np.array(x), np.array(u)


def _write(path, ref, x, u, designs):
    """The bag the suite records of that run: reference, states (stamped T0 + k dt), torques and ``designs``
    ([(alpha, reason, stamp [ns], reference id)], or None for a bag without the topic)."""
    from rclpy.serialization import serialize_message
    from spacecraft_gnc.ros.conversions import LoopMessages, design_msg, reference_msg, state_msg
    topics = {rel: names.absolute(rel) for rel in (names.REFERENCE, names.STATE, names.TORQUE)
              + ((names.TRACKER_DESIGN,) if designs is not None else ())}
    loop = LoopMessages()
    with B.BagWriter(path) as w:
        for rel, topic in topics.items():
            w.add_topic(topic, names.TOPIC_TYPES[rel], [B.make_qos(1, 1, 1, 1, 1, None, None, None)])
        w.write(topics[names.REFERENCE], 1, serialize_message(reference_msg(ref, reference_id=RID)))
        for seq, (alpha, reason, stamp, rid) in enumerate(designs or (), start=1):
            options = {"controller": "tvlqr", "dt": DT, "alpha": alpha, "Q": None, "R": None}
            w.write(topics[names.TRACKER_DESIGN], 2 + seq,
                    serialize_message(design_msg(rid, seq, reason, options, 0.3, _time(stamp))))
        for k, xk in enumerate(x):
            stamp = _at(k)
            state = state_msg(xk, k, k * DT, stamp_time=_time(stamp), reference_id=RID, run_id="run-1")
            w.write(topics[names.STATE], stamp, serialize_message(state))
            if k < len(u):
                info = {"torque": u[k], "feedforward": np.zeros(4), "saturated": False}
                w.write(topics[names.TORQUE], stamp + 1, serialize_message(loop.torque(info, k, DT, state)))


def _time(ns: int):
    from builtin_interfaces.msg import Time
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


T0 = 1_000_000_000_000


def _at(k: float) -> int:
    return T0 + int(round(k * DT * 1e9))


def test_a_live_alpha_change_is_flown_again_exactly(live_change, tmp_path):
    from spacecraft_gnc.bag.analysis import evaluate_run
    ref, first, x, u = live_change
    # the second design's first answer is state 80's; a stamp between states 79 and 80 means the same
    _write(tmp_path / "bag", ref, x, u, [(10.0, "new reference", _at(0), RID),
                                              (50.0, "alpha changed", _at(SWITCH - 0.5), RID)])
    ev = evaluate_run(tmp_path / "bag", dt=DT)
    s = ev.summary
    assert [(d["alpha"], d["first_step"], d["reason"]) for d in s["designs"]["flown"]] == \
        [(10.0, 0, "new reference"), (50.0, SWITCH, "alpha changed")]
    assert s["designs"]["recorded"] == 2 and s["designs"]["problem"] == ""
    assert s["lockstep_complete"] and s["transport_max_state_diff"] == 0.0
    assert np.array_equal(ev.closed_loop.u_cmd, u)
    # what the analysis reported before it read the designs: one design of the given alpha, a difference
    from adcs_tracker.simulate import simulate
    from adcs_planner.spacecraft import default_spacecraft
    single = simulate(first, closed_loop=True, plant_spacecraft=default_spacecraft().perturbed())
    assert np.max(np.abs(single.x - x)) > 1e-6


def test_designs_of_a_run_flown_with_one_design_are_that_one(live_change, tmp_path):
    """alpha set after the run: the second design answered nothing, so the tracker never sent it; a design
    for another reference is not this run's."""
    from spacecraft_gnc.bag.analysis import evaluate_run
    ref, _, x, u = live_change
    _write(tmp_path / "bag", ref, x, u, [(10.0, "new reference", _at(0), "other"),
                                              (50.0, "new reference", _at(0), RID)])
    s = evaluate_run(tmp_path / "bag", dt=DT).summary
    assert [(d["alpha"], d["first_step"]) for d in s["designs"]["flown"]] == [(50.0, 0)]
    assert s["transport_max_state_diff"] > 1e-6          # that run was not flown with alpha 50 throughout


def test_a_bag_without_designs_says_so_and_compares_nothing(live_change, tmp_path, capsys):
    from spacecraft_gnc.bag.analysis import evaluate_run
    from spacecraft_gnc.cli import main as gnc
    ref, _, x, u = live_change
    _write(tmp_path / "old", ref, x, u, None)
    s = evaluate_run(tmp_path / "old", dt=DT).summary
    assert "transport_max_state_diff" not in s and "transport_max_metric_diff" not in s
    assert "no gain design recorded on /gnc/tracker_design (no such topic" in s["designs"]["problem"]
    assert s["problem"].startswith("not compared with the in-process loop: no gain design recorded")
    assert s["closed_loop"] is not None and s["lockstep_complete"]     # the recording's own metrics stand
    assert gnc(["plot", str(tmp_path / "old"), "--plot", str(tmp_path / "plots")]) == 0
    err = capsys.readouterr().err
    assert "gnc plot: /gnc: no gain design recorded" in err and "not compared with the recording" in err


def test_designs_that_start_after_the_run_start_are_not_guessed(live_change, tmp_path):
    from spacecraft_gnc.bag.analysis import evaluate_run
    ref, _, x, u = live_change
    _write(tmp_path / "late", ref, x, u, [(50.0, "alpha changed", _at(SWITCH), RID)])
    s = evaluate_run(tmp_path / "late", dt=DT).summary
    assert "transport_max_state_diff" not in s
    assert s["designs"]["problem"] == "no design on /gnc/tracker_design stamped at or before step 0's state"
