"""A dispersed plant through ROS: Monte Carlo run S of config/dispersions.yaml flown by plant_node
(``dispersion_seed``) and tracker_node (``feedback:=measured``) as processes equals ``gnc track
--dispersion-seed S`` (its own process, the in-process serial path) to 1e-9: the plant's states over the
whole run and the run's metrics row (Table 5's q_e / w_e and the rest); the slow one does it for
``gnc demo --dispersion-seed S`` on the default scenario. Bad dispersion parameters are refused by name."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from test_nodes_loop import _collect_loop

pytestmark = pytest.mark.ros

SEED = 11
GNC = Path(sys.executable).parent / "gnc"
ROW_KEYS = ("q_e_max", "q_e_avg", "w_e_max", "w_e_avg", "q_e_max_obs", "q_e_avg_obs", "q_e_max_all_steps",
            "saturated_time_s", "peak_rotor_momentum", "rotor_momentum_ratio")


def gnc_track_row(reference_file, seed: int, dt: float) -> dict:
    """The metrics row ``gnc track --reference FILE --dt DT --dispersion-seed S --json`` prints."""
    proc = subprocess.run([str(GNC), "track", "--reference", str(reference_file), "--dt", str(dt),
                           "--dispersion-seed", str(seed), "--json"], capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


def assert_rows_equal(got: dict, want: dict, tol: float = 1e-9) -> None:
    for key in ROW_KEYS:
        assert abs(got[key] - want[key]) <= tol, (key, got[key], want[key])


def test_dispersed_loop_through_ros_equals_gnc_track(ros_context, node_processes, tmp_path, sc):
    from adcs_tracker.lqr import ALPHA_DEFAULT
    from adcs_tracker.synthetic import synthetic_reference
    from spacecraft_gnc.bag.analysis import DispersedLoops, RecordedRun

    reference = synthetic_reference("smooth", T=30.0, h=1.0, seed=5)
    reference.report.converged = True
    dt = 0.1
    plant = node_processes.start("plant_node", ros_args=["-p", "command_timeout:=30.0", "-p",
                                                         f"dispersion_seed:={SEED}"])
    tracker = node_processes.start("tracker_node", ros_args=["-p", f"dt:={dt}", "-p", "feedback:=measured"])
    states, torques, status = _collect_loop(ros_context, reference)

    loops = DispersedLoops(reference, sc, dt, ALPHA_DEFAULT, {"dispersion_seed": SEED})
    N = loops.gains.N
    assert status.steps == N and status.missing == 0 and status.rejected_step == 0, status
    assert sorted(states) == list(range(N + 1)) and sorted(torques) == list(range(N))
    x = np.array([states[k] for k in range(N + 1)])
    assert np.max(np.abs(x - loops.closed.x)) <= 1e-9          # the dispersed plant, step by step
    # the run is dispersed: not the nominal J~ loop (initial errors alone move step 0)
    assert np.max(np.abs(x[0] - reference.x[0])) > 1e-4
    u = np.array([torques[k].torque for k in range(N)])
    run = RecordedRun(reference=reference, states=x, steps=np.arange(N + 1), torques=u,
                      torque_steps=np.arange(N), counts={}, plant_status=None)
    reference.save(tmp_path / "reference.npz")
    track = gnc_track_row(tmp_path / "reference.npz", SEED, dt)
    assert_rows_equal(loops.recorded_row(run), track)
    assert plant.alive() and tracker.alive()


@pytest.mark.parametrize("params, named", [
    (["dispersion_seed:=3", "sensors:=true"], "parameter dispersion_seed"),
    (["dispersion_seed:=3", "dispersions_file:=/nonexistent/dispersions.yaml"], "parameter dispersions_file"),
    (["dispersion_seed:=3", "disturbance_torque:=[1.0e-5, 0.0, 0.0]"], "parameter disturbance_torque"),
])
def test_plant_refuses_bad_dispersion_parameters(node_processes, params, named):
    from spacecraft_gnc.ros.processes import wait_for
    args = [a for p in params for a in ("-p", p)]
    plant = node_processes.start("plant_node", ros_args=args)
    wait_for(lambda: "configure failed" in plant.log_text() or not plant.alive(), 60,
             what="the plant to refuse its parameters")
    assert named in plant.log_text(), plant.log_text()[-2000:]


def test_plant_refuses_a_bad_dispersions_value(node_processes, tmp_path):
    from spacecraft_gnc.ros.processes import wait_for
    bad = tmp_path / "dispersions.yaml"
    bad.write_text("sensors:\n  rate_noise: -1.0\n")
    plant = node_processes.start("plant_node", ros_args=["-p", "dispersion_seed:=0", "-p",
                                                         f"dispersions_file:={bad}"])
    wait_for(lambda: "configure failed" in plant.log_text() or not plant.alive(), 60,
             what="the plant to refuse its dispersions file")
    text = plant.log_text()
    assert "parameter dispersions_file" in text and "sensors.rate_noise" in text, text[-2000:]


@pytest.mark.slow
def test_demo_dispersed_equals_gnc_track(tmp_path, domain_id):
    """``gnc demo --dispersion-seed S``: the default scenario's 6000 steps through ROS; the metrics row
    from the bag equals ``gnc track --dispersion-seed S`` on the same reference to 1e-9."""
    from spacecraft_gnc.bag.analysis import load_recorded_run
    run_dir = tmp_path / "run"
    proc = subprocess.run([str(GNC), "demo", "--run-dir", str(run_dir), "--domain-id", str(domain_id),
                           "--dispersion-seed", str(SEED), "--no-plots", "--json"],
                          capture_output=True, text=True, timeout=1800)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    s = json.loads(proc.stdout.strip().splitlines()[-1])
    assert s["ok"] and s["lockstep_complete"] and s["messages"]["complete"]
    d = s["dispersion"]
    assert d["seed"] == SEED and d["max_metric_diff"] <= 1e-9
    assert s["transport_max_state_diff"] <= 1e-9
    load_recorded_run(run_dir).reference.save(tmp_path / "reference.npz")
    track = gnc_track_row(tmp_path / "reference.npz", SEED, 0.1)
    assert_rows_equal(d["recorded"], track)
    assert abs(track["peak_torque"] - d["in_process"]["peak_torque"]) <= 1e-12
