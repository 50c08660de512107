"""Attitude tracking core (ROS-free): error-state model, finite-horizon time-varying LQR,
gyrostat plant simulator with perturbed inertia, open/closed-loop simulation and metrics.

What the nodes call (see docs/tracker.md):
- tracker: ``gains = design_tracker(reference, spacecraft, dt, Q, R, alpha)`` once per reference, then
  ``gains.command(k, x)`` (or ``gains.command_info(k, x)``) per state;
- plant: ``plant = GyrostatPlant(spacecraft, x0, dt, disturbance)``, then ``plant.step(u)`` per command;
- metrics: ``tracking_metrics(x, x_ref, mask)`` (eqs. 72-75).
"""
from .lqr import TrackerGains, design_tracker
from .plant import GyrostatPlant
from .simulate import (SimResult, TrackingRun, reference_metrics, simulate, simulate_closed_loop,
                       simulate_open_loop, track_reference, tracking_metrics)

__all__ = ["TrackerGains", "design_tracker", "GyrostatPlant", "SimResult", "TrackingRun", "simulate",
           "simulate_open_loop", "simulate_closed_loop", "track_reference", "tracking_metrics",
           "reference_metrics"]
