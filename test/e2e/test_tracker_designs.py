"""A live parameter change mid-run, recorded and analysed: plant_node, tracker_node and recorder_node
processes fly a reference, ``alpha`` is set to 50 through SetParameters (what ``ros2 param set`` calls) while
the run is under way, and the analysis of the bag (``evaluate_run``, ``gnc plot``) flies the two designs the
tracker recorded on ``tracker_design`` in order: the in-process loop equals the recorded one (to 1e-12), the
switch is at the step the tracker's commands changed, and the recorded commands before and after it are
the two designs' own.

The redesign of the whole horizon takes longer than the rest of a short lock-step run on a loaded machine,
so the plant process is paused (SIGSTOP) while the tracker redesigns and resumed (SIGCONT) once the new
gains are installed: the change then lands mid-run on every machine. Lock-step waits for each command
(command_timeout 300 s), so the pause changes no step."""
from __future__ import annotations

import re
import signal
import time

import numpy as np
import pytest

from support.contract import ContractClient

pytestmark = [pytest.mark.ros, pytest.mark.filterwarnings("ignore::UserWarning")]

DT, RID = 0.1, "live-alpha"


def _reference():
    from adcs_tracker.synthetic import synthetic_reference
    ref = synthetic_reference("smooth", T=30.0, h=1.0, seed=5)
    ref.report.converged = True
    return ref


def _wait_log(proc, pattern: str, timeout: float):
    deadline = time.monotonic() + timeout
    while not re.search(pattern, proc.log_text()):
        assert proc.alive() and time.monotonic() < deadline, f"no {pattern!r} in:\n{proc.log_text()[-3000:]}"
        time.sleep(0.1)


def _fly_with_a_live_alpha_change(ros_context, node_processes, bag, reference):
    """The run, alpha 10 -> 50 after step 30; returns the step count N."""
    from spacecraft_gnc.nodes.recorder_node import recorder_ros_args
    from spacecraft_gnc.ros import names
    from spacecraft_gnc.ros.conversions import reference_msg
    from spacecraft_gnc.ros.processes import ros_args
    recorder = node_processes.start("recorder_node", ros_args=recorder_ros_args(bag, log_period=0.5))
    _wait_log(recorder, r"ready: \d+ of \d+ topics subscribed", 60)
    plant = node_processes.start("plant_node", ros_args=ros_args(command_timeout=300.0))
    node_processes.start("tracker_node", ros_args=ros_args(dt=DT))
    client = ContractClient(ros_context)
    try:
        client.ref_pub.publish(reference_msg(reference, 0.0, reference_id=RID))
        client.spin_until(lambda: len(client.states) >= 30, 180, "30 steps of the run")
        plant.signal(signal.SIGSTOP)
        try:
            assert len(client.states) < 250, "the run got too far before the pause"
            ok = client.set_parameter("tracker_node", "alpha", 50.0)
            assert ok.successful, ok.reason
            client.spin_until(lambda: client.values("tracker_node").get("designs") == "2", 300,
                              "the redesign with alpha 50")
        finally:
            plant.signal(signal.SIGCONT)
        client.spin_until(lambda: any(s.done for s in client.plant_status), 300, "the end of the run")
        n = client.plant_status[-1].steps
    finally:
        client.close()
    design_topic = names.absolute(names.TRACKER_DESIGN)
    _wait_log(recorder, rf"{re.escape(design_topic)}: 2\b", 30)
    _wait_log(recorder, rf"{re.escape(names.absolute(names.TORQUE))}: {n}\b", 60)   # (a state may come twice)
    assert recorder.stop() == 0, recorder.log_text()[-3000:]
    return int(n)


@pytest.mark.slow
def test_a_live_alpha_change_is_recorded_and_flown_again_exactly(ros_context, node_processes, tmp_path, capsys):
    from adcs_planner.spacecraft import default_spacecraft
    from adcs_tracker.lqr import design_tracker
    from adcs_tracker.simulate import simulate
    from spacecraft_gnc.bag.analysis import evaluate_run
    from spacecraft_gnc.cli import main as gnc
    reference, bag = _reference(), tmp_path / "bag"
    N = _fly_with_a_live_alpha_change(ros_context, node_processes, bag, reference)

    ev = evaluate_run(bag, dt=DT)
    s = ev.summary
    flown = s["designs"]["flown"]
    assert [(d["design"], d["alpha"], d["reason"]) for d in flown] == \
        [(1, 10.0, "new reference"), (2, 50.0, "alpha changed")], s["designs"]
    switch = flown[1]["first_step"]
    assert 20 <= switch < N and s["steps"] == N and s["lockstep_complete"], s
    assert s["transport_max_state_diff"] <= 1e-12 and s["transport_max_metric_diff"] <= 1e-12

    # independently of the analysis: the recorded commands are alpha 10's up to the switch, alpha 50's after
    sc = default_spacecraft()
    first, second = design_tracker(reference, sc, dt=DT, alpha=10.0), design_tracker(reference, sc, dt=DT,
                                                                                      alpha=50.0)
    x, u, steps = ev.run.states, ev.run.torques, ev.run.torque_steps
    assert np.array_equal(steps, np.arange(N))
    for k in (0, switch - 1, switch, N - 1):
        law = first if k < switch else second
        assert np.max(np.abs(u[k] - law.command(k, x[k]))) <= 1e-12, k
    # what the analysis reported before it read the designs: alpha 10 throughout, a difference
    single = simulate(first, closed_loop=True, plant_spacecraft=sc.perturbed())
    assert np.max(np.abs(single.x - x)) > 1e-9

    capsys.readouterr()
    assert gnc(["plot", str(bag), "--plot", str(tmp_path / "plots")]) == 0
    err = capsys.readouterr().err
    assert f"design 2 (tvlqr, alpha 50, alpha changed) from step {switch}" in err, err
