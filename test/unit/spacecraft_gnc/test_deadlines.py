"""spacecraft_gnc.loop.deadlines: latency statistics against an independent computation, and the per-step
matching of samples to the torques that answer them."""
from __future__ import annotations

import math
import statistics

import numpy as np
import pytest

from spacecraft_gnc.loop.deadlines import KEEP_STEPS, Durations, StepLatency, latency_stats


def _quantile(values, q: float) -> float:
    """Linear interpolation between order statistics written out (numpy's default method, independently)."""
    s = sorted(values)
    pos = q * (len(s) - 1)
    lo = math.floor(pos)
    hi = min(lo + 1, len(s) - 1)
    return s[lo] + (pos - lo) * (s[hi] - s[lo])


def test_stats_match_order_statistics_of_a_random_sample():
    rng = np.random.default_rng(4)
    d = rng.exponential(0.01, size=997)                   # [s], a long tail as latencies have
    st = latency_stats(d)
    assert st["count"] == 997
    assert st["p50_ms"] == pytest.approx(1e3 * statistics.median(d), rel=1e-12)
    assert st["p99_ms"] == pytest.approx(1e3 * _quantile(d, 0.99), rel=1e-12)
    assert st["max_ms"] == pytest.approx(1e3 * max(d), rel=1e-12)
    assert st["p50_ms"] <= st["p99_ms"] <= st["max_ms"]


def test_stats_of_one_and_of_none():
    assert latency_stats([0.004]) == {"count": 1, "p50_ms": 4.0, "p99_ms": 4.0, "max_ms": 4.0}
    empty = latency_stats([])
    assert empty["count"] == 0 and all(math.isnan(empty[k]) for k in ("p50_ms", "p99_ms", "max_ms"))


@pytest.mark.parametrize("bad", [[0.1, -0.001], [float("nan")], [float("inf")]])
def test_stats_refuse_impossible_durations(bad):
    with pytest.raises(ValueError, match="durations"):
        latency_stats(bad)


def test_durations_report_under_their_prefix():
    d = Durations("tracker_answer")
    for s in (0.001, 0.002, 0.003):
        d.add(s)
    diag = d.diagnostics()
    assert set(diag) == {"tracker_answer_count", "tracker_answer_p50_ms", "tracker_answer_p99_ms",
                         "tracker_answer_max_ms"}
    assert diag["tracker_answer_count"] == 3 and diag["tracker_answer_p50_ms"] == 2.0
    assert diag["tracker_answer_max_ms"] == 3.0
    d.clear()
    assert d.diagnostics()["tracker_answer_count"] == 0


def test_step_latency_pairs_each_answer_with_its_step():
    lat = StepLatency()
    for step in range(1, 6):
        lat.published("r", step, 10.0 * step)
    # answers out of order, one twice, one for another run, one for a step never published
    assert lat.answered("r", 3, 30.007) == pytest.approx(0.007)
    assert lat.answered("r", 1, 10.002) == pytest.approx(0.002)
    assert lat.answered("r", 1, 10.009) is None            # answered already: counts once
    assert lat.answered("other", 2, 20.001) is None
    assert lat.answered("r", 99, 1.0) is None
    assert lat.answered("r", 5, 50.150) == pytest.approx(0.150)   # late (after the next tick): in the tail
    st = lat.latency.stats()
    assert st["count"] == 3 and st["max_ms"] == pytest.approx(150.0)
    assert lat.unknown == 3
    diag = lat.diagnostics()
    assert diag["latency_unmatched"] == 3 and diag["latency_count"] == 3


def test_step_latency_keeps_a_bounded_window_and_clears_per_run():
    lat = StepLatency()
    for step in range(KEEP_STEPS + 10):
        lat.published("r", step, float(step))
    assert lat.answered("r", 0, 100.0) is None              # dropped: older than the window
    assert lat.answered("r", KEEP_STEPS + 9, KEEP_STEPS + 9.5) == pytest.approx(0.5)
    lat.clear()
    assert lat.latency.stats()["count"] == 0 and lat.unknown == 0
    assert lat.answered("r", KEEP_STEPS + 8, 1e6) is None


def test_stage_times_start_afresh_with_each_run():
    from spacecraft_gnc.loop.deadlines import StageTimes
    t = StageTimes("tracker_answer", "tracker_answer_cpu")
    t.add("run-a", tracker_answer=0.004, tracker_answer_cpu=0.001)
    t.add("run-a", tracker_answer=0.002)
    d = t.diagnostics()
    assert d["tracker_answer_count"] == 2 and d["tracker_answer_max_ms"] == 4.0 and d["tracker_answer_cpu_count"] == 1
    t.add("run-b", tracker_answer_cpu=0.003)                  # another run: both stages start again
    d = t.diagnostics()
    assert d["tracker_answer_count"] == 0 and d["tracker_answer_cpu_count"] == 1
    assert d["tracker_answer_cpu_p50_ms"] == 3.0
    with pytest.raises(KeyError):
        t.add("run-b", estimator_step=0.001)
