"""Bags holding several satellites' runs (one namespace each): the analysis, ``gnc plot`` and
``gnc bag-info`` find the namespaces, ``--namespace`` picks one, and a bag without a run is one line and
exit code 2, never a traceback. The bags are written here with the suite's own messages (rclpy's
serialization, no ROS process): each satellite's reference, the in-process closed loop on it and its design
(``tracker_design``, as the tracker records it)."""
from __future__ import annotations

import numpy as np
import pytest

from spacecraft_gnc import bag as B
from spacecraft_gnc.cli import main as gnc
from spacecraft_gnc.ros import names

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")   # J~ is not a physical rigid body (eq. 76)


def _write_run(writer, namespace: str, seed: int) -> np.ndarray:
    """One satellite's reference, states and torques under ``namespace``; the states it flew."""
    from rclpy.serialization import serialize_message
    from adcs_planner.spacecraft import default_spacecraft
    from adcs_tracker.lqr import design_tracker
    from adcs_tracker.simulate import simulate
    from adcs_tracker.synthetic import synthetic_reference
    from adcs_tracker.lqr import ALPHA_DEFAULT
    from spacecraft_gnc.ros.conversions import LoopMessages, design_msg, reference_msg, state_msg
    sc = default_spacecraft()
    ref = synthetic_reference("smooth", T=10.0, h=1.0, seed=seed, sc=sc)
    gains = design_tracker(ref, sc, dt=0.1)
    sim = simulate(gains, closed_loop=True, plant_spacecraft=sc.perturbed())
    topics = {rel: names.absolute(rel, namespace)
              for rel in (names.REFERENCE, names.STATE, names.TORQUE, names.TRACKER_DESIGN)}
    qos = [B.make_qos(1, 1, 1, 1, 1, None, None, None)]
    for rel, topic in topics.items():
        writer.add_topic(topic, names.TOPIC_TYPES[rel], qos)
    rid, run_id = ref.schedule_id, f"run-{seed}"
    loop = LoopMessages()
    writer.write(topics[names.REFERENCE], 1, serialize_message(reference_msg(ref, reference_id=rid)))
    for k, x in enumerate(sim.x):
        state = state_msg(x, k, float(gains.t[k] - gains.t[0]), reference_id=rid, run_id=run_id)
        writer.write(topics[names.STATE], 10 + 2 * k, serialize_message(state))
        if k < len(sim.u_cmd):
            info = {"torque": sim.u_cmd[k], "feedforward": np.zeros(4), "saturated": False}
            writer.write(topics[names.TORQUE], 11 + 2 * k, serialize_message(loop.torque(info, k, 0.1, state)))
        if k == 0:
            options = {"controller": "tvlqr", "dt": 0.1, "alpha": ALPHA_DEFAULT, "Q": None, "R": None}
            design = design_msg(rid, 1, "new reference", options, 0.5, state.header.stamp)
            writer.write(topics[names.TRACKER_DESIGN], 12, serialize_message(design))
    return sim.x


@pytest.fixture(scope="module")
def two_satellites(tmp_path_factory):
    path = tmp_path_factory.mktemp("two") / "bag"
    with B.BagWriter(path) as w:
        flown = {ns: _write_run(w, ns, seed) for ns, seed in (("/sat1", 0), ("/sat2", 1))}
    return path, flown


def test_the_analysis_finds_each_satellites_run(two_satellites):
    from spacecraft_gnc.bag.analysis import evaluate_run, run_namespaces
    path, flown = two_satellites
    data = B.read_run(path)
    assert run_namespaces(data) == ["/sat1", "/sat2"]
    for ns, x in flown.items():
        ev = evaluate_run(path, namespace=ns, data=data)
        assert ev.summary["namespace"] == ns and ev.summary["lockstep_complete"]
        assert np.array_equal(ev.run.states, x)                     # this satellite's states, not the other's
        assert ev.summary["transport_max_state_diff"] == 0.0
    with pytest.raises(ValueError, match=r"2 namespaces recorded \(/sat1, /sat2\).*--namespace"):
        evaluate_run(path, data=data)
    with pytest.raises(ValueError, match="recorded are under /sat1, /sat2"):
        evaluate_run(path, namespace="/gnc", data=data)


def test_gnc_plot_plots_every_satellite_or_the_one_asked_for(two_satellites, tmp_path, capsys):
    path, _ = two_satellites
    assert gnc(["plot", str(path), "--plot", str(tmp_path / "all")]) == 0
    for sat in ("sat1", "sat2"):
        assert (tmp_path / "all" / sat / "tracking_error.png").stat().st_size > 1000
    assert gnc(["plot", str(path), "--namespace", "sat2", "--plot", str(tmp_path / "one")]) == 0
    assert (tmp_path / "one" / "attitude.png").is_file() and not (tmp_path / "one" / "sat1").exists()
    capsys.readouterr()
    assert gnc(["plot", str(path), "--namespace", "/sat3", "--plot", str(tmp_path / "none")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("gnc plot: ") and "/sat1, /sat2" in err and "Traceback" not in err


def test_gnc_bag_info_names_the_runs_and_filters_by_namespace(two_satellites, capsys):
    path, _ = two_satellites
    assert gnc(["bag-info", str(path)]) == 0
    out = capsys.readouterr().out
    assert "runs:     /sat1, /sat2" in out and "/sat2/state" in out
    assert gnc(["bag-info", str(path), "--namespace", "/sat1"]) == 0
    out = capsys.readouterr().out
    assert "/sat1/state" in out and "/sat2/state" not in out


def test_a_bag_without_a_run_is_one_line_and_exit_2(tmp_path, capsys):
    from rclpy.serialization import serialize_message
    from spacecraft_gnc.ros.conversions import state_msg
    path = tmp_path / "bag"
    with B.BagWriter(path) as w:
        w.add_topic("/gnc/state", names.TOPIC_TYPES[names.STATE], [B.make_qos(1, 1, 1, 1, 1, None, None, None)])
        w.write("/gnc/state", 1, serialize_message(state_msg(np.r_[0, 0, 0, 1.0, np.zeros(7)])))
    assert gnc(["plot", str(path)]) == 2
    err = capsys.readouterr().err
    assert "no run recorded" in err and "Traceback" not in err
    assert gnc(["bag-info", str(path)]) == 0
    assert "runs:     none" in capsys.readouterr().out
