"""Deadlines of the real-time loop (ROS-free): wall durations and their statistics.

* :func:`latency_stats`: count, p50, p99 and max [ms] of a set of wall durations [s] (NaN when empty).
* :class:`Durations`: a run's durations, added one by one, reported as :func:`latency_stats` under a prefix
  (the key-values a node puts on ``/diagnostics``).
* :class:`StageTimes`: the durations of a node's stages for the current run.
* :class:`StepLatency`: the sensor-to-torque latency of the plant in real time. The plant notes the wall
  time at which it publishes the samples of each step (``published``); a torque names the step it answers
  (RotorTorque.step, the step of the state the samples end at), so its arrival (``answered``) closes that
  step's latency. A step answered twice counts once; a late answer (after the next tick, refused by the plant
  for its step) still closes its latency, so late answers show in the tail.

docs/onboard.md (Deadlines at wall-clock rate) gives the measurement and its figures' place.
"""
from __future__ import annotations

import math
from collections import OrderedDict

import numpy as np

KEEP_STEPS = 8192       # published steps still waiting for their answer (older ones are dropped: 164 s at
                        # 50 Hz, so a loop far behind still has its tail timed)
MAX_DURATIONS = 1_000_000   # durations kept per run (a 50-Hz run of 5.5 h)


def latency_stats(seconds) -> dict[str, float]:
    """``count`` and ``p50_ms``, ``p99_ms``, ``max_ms`` of the wall durations ``seconds`` [s] (percentiles by
    linear interpolation between order statistics, numpy's default); NaN figures for no durations.
    ValueError when a duration is negative or not finite."""
    d = np.asarray(seconds, dtype=float).ravel()
    if d.size and not (np.all(np.isfinite(d)) and np.all(d >= 0.0)):
        raise ValueError("durations: finite and >= 0 [s]")
    if not d.size:
        return {"count": 0, "p50_ms": math.nan, "p99_ms": math.nan, "max_ms": math.nan}
    p50, p99 = np.percentile(d, [50.0, 99.0])
    return {"count": int(d.size), "p50_ms": 1e3 * float(p50), "p99_ms": 1e3 * float(p99),
            "max_ms": 1e3 * float(d.max())}


class Durations:
    """Wall durations [s] of one kind, reported under ``prefix`` (``<prefix>_p50_ms`` ...)."""

    def __init__(self, prefix: str):
        self.prefix = prefix
        self.values: list[float] = []

    def add(self, seconds: float) -> None:
        if len(self.values) < MAX_DURATIONS:
            self.values.append(max(0.0, float(seconds)))

    def clear(self) -> None:
        self.values = []

    def stats(self) -> dict[str, float]:
        return latency_stats(self.values)

    def diagnostics(self) -> dict[str, float]:
        """The statistics as key-values, rounded to the microsecond (``<prefix>_count`` ...)."""
        return {f"{self.prefix}_{k}": (v if k == "count" or math.isnan(v) else round(v, 3))
                for k, v in self.stats().items()}


class StageTimes:
    """The durations of several stages (one :class:`Durations` each, by prefix) for one run at a time: a
    duration of another run starts them all afresh."""

    def __init__(self, *prefixes: str):
        self.stages = {p: Durations(p) for p in prefixes}
        self.run_id: str | None = None

    def add(self, run_id: str, **seconds: float) -> None:
        """Durations [s] of run ``run_id`` by stage prefix (KeyError for a stage not named at construction)."""
        if run_id != self.run_id:
            self.run_id = run_id
            for d in self.stages.values():
                d.clear()
        for prefix, value in seconds.items():
            self.stages[prefix].add(value)

    def diagnostics(self) -> dict[str, float]:
        return {k: v for d in self.stages.values() for k, v in d.diagnostics().items()}


class StepLatency:
    """Sample-to-answer latency per control step (module docstring)."""

    def __init__(self, prefix: str = "latency"):
        self.latency = Durations(prefix)
        self._sent: OrderedDict[tuple, float] = OrderedDict()   # (run, step) -> wall time of its samples
        self.unknown = 0        # answers for a step not published (or answered already, or dropped)

    def published(self, run_id: str, step: int, wall: float) -> None:
        """The samples ending at ``step`` of run ``run_id`` went out at wall time ``wall`` [s]."""
        self._sent[(run_id, int(step))] = float(wall)
        while len(self._sent) > KEEP_STEPS:
            self._sent.popitem(last=False)

    def answered(self, run_id: str, step: int, wall: float) -> float | None:
        """A torque for ``step`` arrived at ``wall`` [s]: its latency [s], or None (counted in ``unknown``)
        when that step was not published, or was answered already."""
        sent = self._sent.pop((run_id, int(step)), None)
        if sent is None:
            self.unknown += 1
            return None
        latency = max(0.0, float(wall) - sent)
        self.latency.add(latency)
        return latency

    def clear(self) -> None:
        """A new run: no latencies, nothing waiting."""
        self.latency.clear()
        self._sent.clear()
        self.unknown = 0

    def diagnostics(self) -> dict[str, float]:
        return {**self.latency.diagnostics(), f"{self.latency.prefix}_unmatched": self.unknown}
