"""Caps on what the tracker and the plant take (ROS-free), checked before anything is allocated.

- :data:`MAX_STEPS`: control steps of one tracker design. ``design_tracker`` keeps ~5 KB per step (gains,
  Riccati matrices, the discrete error model) and runs a Python loop over them: 20000 steps took 4.4 s
  and 100 MB here, so the cap of 200000 is ~45 s and ~1 GB. A 1e5-s reference at dt = 0.1 s (1e6 steps)
  is refused by :func:`check_reference_size` before one array is made.
- :data:`DURATION_FACTOR`, :data:`MIN_MAX_DURATION_S`: the plant's default cap on one step's duration,
  max(10 x its dt, 60 s). The floor lets a tracker at the reference's node spacing (``dt: 0``, the paper's
  1-s nodes) drive a plant whose own dt is 0.1 s; the cap keeps a corrupt duration (1e9 s would be 2e10
  RK4 substeps) from hanging the plant.
"""
from __future__ import annotations

import math

MAX_STEPS = 200_000
DURATION_FACTOR = 10.0
MIN_MAX_DURATION_S = 60.0


def check_reference_size(horizon_s: float, dt: float | None, nodes: int = 2) -> int:
    """The number of control steps (about horizon_s / dt; ``nodes - 1`` without a dt) of a reference
    spanning ``horizon_s`` seconds with ``nodes`` nodes; ValueError naming ``node_times`` or ``dt`` when
    an input is not finite and positive or the count is over :data:`MAX_STEPS`."""
    horizon = float(horizon_s)
    if not (math.isfinite(horizon) and horizon > 0.0):
        raise ValueError(f"node_times: a reference must span a finite time > 0 s, got {horizon:g} s")
    if dt is None:
        steps = int(nodes) - 1
        if steps > MAX_STEPS:
            raise ValueError(f"node_times: {int(nodes)} nodes are {steps} control steps, over the cap of "
                             f"{MAX_STEPS}")
        return steps
    dt = float(dt)
    if not (math.isfinite(dt) and dt > 0.0):
        raise ValueError(f"dt: the control step must be finite and > 0 s, got {dt:g}")
    steps = max(round(horizon / dt), int(nodes) - 1)
    if steps > MAX_STEPS:
        raise ValueError(f"node_times/dt: a {horizon:g}-s reference at dt = {dt:g} s is {steps} control "
                         f"steps, over the cap of {MAX_STEPS} (a larger dt or a shorter reference)")
    return steps


def default_max_duration(dt: float) -> float:
    """The plant's default cap on one step's duration [s]: max(DURATION_FACTOR x dt, MIN_MAX_DURATION_S)."""
    return max(DURATION_FACTOR * float(dt), MIN_MAX_DURATION_S)
