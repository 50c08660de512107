"""Wheel-fault detection beside the estimator (ROS-free): :class:`WheelMonitor`.

The test is ``adcs_tracker.fault_detection.WheelFaultDetector`` (the rotor-momentum residual against the
torque the wheel was driven with; its threshold from the tachometer noise, docs/onboard_faults.md). This
module feeds it from what an estimator node sees: at each control step of a run the measured rotor
momenta (the tachometers, as the estimate carries them) and the command the plant applied over the step
before (the tracker's ``torque_command`` of that run and step). The command and the next step's
measurement come on different topics, in either order: a measurement waits for its command until
WAIT_STEPS later measurements have come; then it is skipped (the window starts again there) and counted.
The detections are kept per wheel, with their time.
"""
from __future__ import annotations

import math

import numpy as np

from adcs_tracker.fault_detection import DetectorConfig, WheelFaultDetector

KEEP_COMMANDS = 64        # commands kept per run, by step (the monitor is at most a few steps behind)
WAIT_STEPS = 3            # later measurements a measurement waits for its command through


class WheelMonitor:
    """Per run: ``start(run_id, t0, y0)``, then ``command(run_id, step, u, duration)`` as commands come and
    ``measured(run_id, step, t, y)`` at each step (both return a Detection when the step they complete
    isolates a wheel, else None); ``failed`` {wheel: (what, t)} of the detections."""

    def __init__(self, spacecraft, measurement_sigma: float, **config):
        self.spacecraft = spacecraft
        self.config = DetectorConfig(measurement_sigma=float(measurement_sigma), **config)
        self.run_id, self.detector = "", None
        self.commands: dict = {}
        self.failed: dict = {}
        self.skipped = 0
        self._step = -1
        self._queued: list = []       # (step, t, y) measured, waiting for the command of the step before

    def start(self, run_id: str, t0: float, y0) -> None:
        self.run_id, self._step, self._queued = run_id, 0, []
        self.commands = {k: v for k, v in self.commands.items() if k[0] == run_id}
        self.detector = WheelFaultDetector(self.config, self.spacecraft,
                                           monitored={i for i in range(4) if i not in self.failed})
        self.detector.start(float(t0), y0)

    def command(self, run_id: str, step: int, u, duration: float):
        """The command of ``step``; a Detection if the measurement it completes isolates a wheel."""
        self.commands[(run_id, int(step))] = (np.asarray(u, dtype=float), float(duration))
        while len(self.commands) > KEEP_COMMANDS:
            self.commands.pop(next(iter(self.commands)))
        return self._drain() if run_id == self.run_id else None

    def measured(self, run_id: str, step: int, t: float, y):
        """The step's measurement (a step not after the last one is ignored); a Detection as ``command``."""
        last = self._queued[-1][0] if self._queued else self._step
        if self.detector is None or run_id != self.run_id or step != last + 1:
            return None
        self._queued.append((int(step), float(t), np.asarray(y, dtype=float)))
        return self._drain()

    def _drain(self):
        """Test the waiting measurements in step order while their commands are in (or skip one that has
        waited through WAIT_STEPS later ones)."""
        found = None
        while self._queued:
            step, t, y = self._queued[0]
            c = self.commands.get((self.run_id, step - 1))
            if c is None and len(self._queued) <= WAIT_STEPS:
                break
            self._queued.pop(0)
            self._step = step
            self.commands.pop((self.run_id, step - 1), None)
            if c is None or not (math.isfinite(c[1]) and c[1] > 0.0):
                self.skipped += 1
                self.detector.start(t, y)
                continue
            det = self.detector.update(t, y, c[0], c[1])
            if det is not None:
                self.failed[det.wheel] = ("residual", det.t)
                found = found or det
        return found

    def diagnostics(self) -> dict:
        d = self.detector
        ratio = [] if d is None else np.round(d.peak_ratio, 4).tolist()
        return {"wheels_failed": sorted(self.failed), "residual_peak_ratio": ratio,
                "threshold_noise_nms": self.config.noise_threshold, "monitor_skipped_steps": self.skipped}
