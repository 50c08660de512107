"""The estimator's wheel monitor (spacecraft_gnc.loop.wheel_monitor): fed step by step from commands and
tachometers as the topics give them (commands a step ahead, out of order), it finds what the whole-run
residual test (adcs_tracker.fault_detection.first_detection) finds; a step without its command starts the
window again; the plant's fault requests name their field."""
import numpy as np
import pytest

from adcs_tracker.fault_detection import DetectorConfig, first_detection
from spacecraft_gnc.loop.plant_faults import requested_fault
from spacecraft_gnc.loop.wheel_monitor import WheelMonitor

SIGMA = 1.0e-4


def _run(rng, N, fault, dt=0.1):
    f, phase = rng.uniform(0.05, 0.5, 4), rng.uniform(0.0, 2.0 * np.pi, 4)
    c = 0.02 * np.sin(2.0 * np.pi * f * dt * np.arange(N)[:, None] + phase)
    applied = c.copy()
    applied[fault[1]:, fault[0]] += fault[2]
    r = np.vstack([np.zeros(4), np.cumsum(applied * dt, axis=0)])
    return c, r + SIGMA * rng.standard_normal(r.shape)


def test_the_monitor_finds_what_the_whole_run_test_finds(sc):
    rng = np.random.default_rng(5)
    c, y = _run(rng, 300, (1, 200, 4e-3))
    cfg = DetectorConfig(measurement_sigma=SIGMA)
    whole = first_detection(0.1 * np.arange(301), y, c, np.full(300, 0.1), cfg, sc)
    monitor = WheelMonitor(sc, SIGMA)
    monitor.start("run", 0.0, y[0])
    found = []
    for k in range(300):
        monitor.command("run", k, c[k], 0.1)
        monitor.command("other", k, 0.0 * c[k], 0.1)               # another run's commands: not used
        d = monitor.measured("run", k + 1, 0.1 * (k + 1), y[k + 1])
        found += [d] if d else []
    assert len(found) == 1 and found[0] == whole and whole.name == "rw2" and whole.step > 200
    assert monitor.failed == {1: ("residual", whole.t)} and monitor.skipped == 0


def test_a_step_without_its_command_restarts_the_window(sc):
    rng = np.random.default_rng(6)
    c, y = _run(rng, 60, (0, 1000, 0.0))
    monitor = WheelMonitor(sc, SIGMA)
    monitor.start("run", 0.0, y[0])
    for k in range(60):
        if k != 30:
            monitor.command("run", k, c[k], 0.1)
        assert monitor.measured("run", k + 1, 0.1 * (k + 1), y[k + 1]) is None
    assert monitor.skipped == 1 and not monitor.failed
    assert monitor.measured("run", 5, 0.5, y[5]) is None             # not the next step: ignored


@pytest.mark.parametrize("wheel, kind, magnitude, duration, field", [
    ("rw9", "stuck_zero", 0.0, 0.0, "wheel"), ("4", "lost", 0.0, 0.0, "wheel"),
    ("rw1", "stuck", 0.0, 0.0, "kind"), ("rw1", "friction_spike", 0.0, 1.0, "magnitude"),
    ("rw1", "lost", 0.0, 2.0, "duration")])
def test_a_bad_fault_request_names_its_field(wheel, kind, magnitude, duration, field):
    with pytest.raises(ValueError, match=field):
        requested_fault(wheel, kind, 0.0, magnitude, duration, ["rw1", "rw2", "rw3", "rw4"], 0.0)


def test_a_fault_request_by_name_or_index_and_at_once_when_past():
    names = ["a", "b", "c", "d"]
    assert requested_fault("c", "stuck_zero", 5.0, 0.0, 0.0, names, 2.0).wheel == 2
    f = requested_fault("3", "stuck_torque", 1.0, 0.01, 0.0, names, 7.5)
    assert f.wheel == 3 and f.t == 7.5 and f.magnitude == 0.01


def test_a_measurement_before_its_command_is_tested_when_the_command_comes(sc):
    """The command of step k-1 and the measurement of step k come on different topics: with every command
    a step late (after the next measurement) the monitor finds the same detection at the same step."""
    rng = np.random.default_rng(5)
    c, y = _run(rng, 300, (1, 200, 4e-3))
    whole = first_detection(0.1 * np.arange(301), y, c, np.full(300, 0.1), DetectorConfig(measurement_sigma=SIGMA),
                            sc)
    monitor = WheelMonitor(sc, SIGMA)
    monitor.start("run", 0.0, y[0])
    found = []
    for k in range(300):
        assert monitor.measured("run", k + 1, 0.1 * (k + 1), y[k + 1]) is None    # its command not in yet
        d = monitor.command("run", k, c[k], 0.1)
        found += [d] if d else []
    assert len(found) == 1 and found[0] == whole and monitor.skipped == 0
