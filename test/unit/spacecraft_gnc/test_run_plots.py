"""``gnc plot`` of a run with the estimator in the loop: a bag written here with the suite's own messages
(rclpy's serialization, no ROS process) from a short in-process onboard run (``simulate(...,
feedback="estimate")``): the recorded estimate joined to the recorded truth equals the in-process chain's
error and covariance step by step, the two estimation figures are drawn, and a plain run's bag plots
exactly the figures it did before."""
from __future__ import annotations

import numpy as np
import pytest

from spacecraft_gnc import bag as B
from spacecraft_gnc.cli import main as gnc
from spacecraft_gnc.ros import names

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")   # J~ is not a physical rigid body (eq. 76)

PLAIN_FIGURES = ["attitude.png", "rates.png", "rotor_momentum.png", "torque.png", "tracking_error.png"]
ONBOARD_FIGURES = ["estimation_error.png", "gyro_bias.png"]


def _write(path, onboard: bool):
    """A 10-s run under /gnc (reference, states, torques; with ``onboard`` the estimate feeding the
    tracker and its covariance, as estimator_node publishes them); returns the in-process run."""
    from rclpy.serialization import serialize_message
    from adcs_planner.spacecraft import default_spacecraft
    from adcs_tracker.lqr import design_tracker
    from adcs_tracker.sensors import SensorSuite
    from adcs_tracker.simulate import simulate
    from adcs_tracker.synthetic import synthetic_reference
    from spacecraft_gnc.ros.conversions import LoopMessages, reference_msg, state_msg
    from spacecraft_gnc.ros.sensor_conversions import estimate_msgs
    sc = default_spacecraft()
    ref = synthetic_reference("smooth", T=10.0, h=1.0, seed=3, sc=sc)
    gains = design_tracker(ref, sc, dt=0.1)
    kw = {"feedback": "estimate", "sensors": SensorSuite.load(), "seed": 4, "log_covariance": True} if onboard else {}
    sim = simulate(gains, plant_spacecraft=sc.perturbed(), **kw)
    rels = (names.REFERENCE, names.STATE, names.TORQUE) + ((names.STATE_ESTIMATE, names.ATTITUDE_ESTIMATE)
                                                           if onboard else ())
    topic = {rel: names.absolute(rel, "/gnc") for rel in rels}
    with B.BagWriter(path) as w:
        for rel in rels:
            w.add_topic(topic[rel], names.TOPIC_TYPES[rel], [B.make_qos(1, 1, 1, 1, 1, None, None, None)])
        rid, run_id, loop = ref.schedule_id, "run-7", LoopMessages()
        w.write(topic[names.REFERENCE], 1, serialize_message(reference_msg(ref, reference_id=rid)))
        for k, x in enumerate(sim.x):
            tk = float(gains.t[k] - gains.t[0])
            state = state_msg(x, k, tk, reference_id=rid, run_id=run_id)
            w.write(topic[names.STATE], 10 + 3 * k, serialize_message(state))
            if onboard:
                log = sim.estimation
                for m, rel in zip(estimate_msgs(sim.x_hat[k], log.P[0, k], log.bias[0, k], tk, "body", rid, run_id,
                                                k, tk, 0, 0, False), (names.STATE_ESTIMATE, names.ATTITUDE_ESTIMATE)):
                    w.write(topic[rel], 11 + 3 * k, serialize_message(m))
            if k < len(sim.u_cmd):
                info = {"torque": sim.u_cmd[k], "feedforward": np.zeros(4), "saturated": False}
                w.write(topic[names.TORQUE], 12 + 3 * k, serialize_message(loop.torque(info, k, 0.1, state)))
    return sim


@pytest.fixture(scope="module")
def onboard_bag(tmp_path_factory):
    path = tmp_path_factory.mktemp("onboard") / "bag"
    return path, _write(path, onboard=True)


def test_the_recorded_estimate_is_the_chains_error_and_covariance(onboard_bag):
    from spacecraft_gnc.bag.analysis import load_recorded_run, recorded_estimation
    path, sim = onboard_bag
    data = B.read_run(path)
    est = recorded_estimation(data, load_recorded_run(path, data=data))
    log = sim.estimation
    n = len(sim.x)
    assert np.array_equal(est.steps, np.arange(n))
    # the chain's own log: its error and sigma at every tick (the gyro at the 10-Hz control rate)
    np.testing.assert_allclose(est.attitude_error, log.attitude_error[0, :n], atol=1e-12)
    np.testing.assert_allclose(est.sigma, log.sigma[0, :n], rtol=1e-12)
    np.testing.assert_allclose(est.bias, log.bias[0, :n], rtol=1e-12)
    assert np.all(np.abs(est.attitude_error).max(axis=0) > 1e-7)       # a real error, not the truth twice


def test_gnc_plot_draws_the_estimation_of_an_onboard_run(onboard_bag, tmp_path, capsys):
    path, _ = onboard_bag
    assert gnc(["plot", str(path), "--plot", str(tmp_path / "figs")]) == 0
    printed = [line.rsplit("/", 1)[-1] for line in capsys.readouterr().out.split()]
    assert printed == PLAIN_FIGURES + ONBOARD_FIGURES
    for name in ONBOARD_FIGURES:
        assert (tmp_path / "figs" / name).stat().st_size > 5000


def test_the_demos_call_reads_the_estimate_itself(onboard_bag, tmp_path):
    """``gnc demo`` calls plot_run with its evaluation and no bag contents: the estimate is read from the bag."""
    from spacecraft_gnc.bag.analysis import evaluate_run
    from spacecraft_gnc.cli.run_plots import plot_run
    path, _ = onboard_bag
    paths = plot_run(path, tmp_path / "demo", evaluation=evaluate_run(path))
    assert [p.name for p in paths] == PLAIN_FIGURES + ONBOARD_FIGURES


def test_a_plain_run_plots_as_before(tmp_path, capsys):
    from spacecraft_gnc.bag.analysis import load_recorded_run, recorded_estimation
    path = tmp_path / "bag"
    _write(path, onboard=False)
    data = B.read_run(path)
    assert recorded_estimation(data, load_recorded_run(path, data=data)) is None
    assert gnc(["plot", str(path), "--plot", str(tmp_path / "figs")]) == 0
    assert sorted(p.name for p in (tmp_path / "figs").iterdir()) == PLAIN_FIGURES
