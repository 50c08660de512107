"""`gnc demo --realtime`: a short run of the onboard loop at wall-clock rate (plant mode:=realtime with its
sensors, estimator_node, the tracker on the estimate, the planner given the default scenario and a busy process
beside it) ends with its deadline figures. Structure and invariants only: the timing targets live in
bench/bench_realtime.py."""
from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = [pytest.mark.ros, pytest.mark.slow]

SECONDS = 10.0


@pytest.fixture(scope="module")
def realtime_run(tmp_path_factory, domain_id):
    run_dir = tmp_path_factory.mktemp("realtime") / "run"
    gnc = Path(sys.executable).parent / "gnc"
    proc = subprocess.run([str(gnc), "demo", "--realtime", "--seconds", f"{SECONDS:g}", "--run-dir", str(run_dir),
                           "--domain-id", str(domain_id), "--json"], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return run_dir, json.loads(proc.stdout.strip().splitlines()[-1]), proc.stdout


def test_realtime_run_reports_finite_latencies_and_the_counters(realtime_run):
    run_dir, s, stdout = realtime_run
    assert s["ok"] and s["rate_hz"] == 10.0 and s["busy_process"]
    plant = s["plant"]
    assert plant["done"] and plant["steps"] == round(SECONDS * s["rate_hz"])     # the whole reference, by ticks
    assert 0 <= plant["missing"] <= plant["steps"] and 0 <= plant["rejected_step"]
    lat = s["stages"]["latency"]
    assert all(math.isfinite(lat[k]) for k in ("p50_ms", "p99_ms", "max_ms"))
    assert 0.0 <= lat["p50_ms"] <= lat["p99_ms"] <= lat["max_ms"]
    # each step advanced by a fresh torque was answered (steps 1.. are timed; step 0's answer starts the loop),
    # and no step is answered twice
    assert plant["steps"] - plant["missing"] - 1 <= lat["count"] <= plant["steps"]
    assert plant["rejected_step"] <= lat["count"]              # a late torque is timed too
    assert plant["latency_unmatched"] >= 0
    for stage in ("plant_step", "estimator_step", "estimator_filter", "estimator_filter_cpu", "tracker_answer",
                  "tracker_answer_cpu"):
        st = s["stages"][stage]
        assert st["count"] > 0 and 0.0 <= st["p50_ms"] <= st["p99_ms"] <= st["max_ms"], stage
    # the filter's share is inside the estimator's step; its CPU time is not more than its wall time
    assert s["stages"]["estimator_filter"]["p50_ms"] <= s["stages"]["estimator_step"]["max_ms"]
    assert s["stages"]["estimator_filter_cpu"]["max_ms"] <= s["stages"]["estimator_filter"]["max_ms"] * 1.05 + 0.5
    assert len(s["load_average"]) == 3 and s["planner_expected"]
    assert json.loads((run_dir / "summary.json").read_text())["plant"]["steps"] == plant["steps"]
    assert "sample-to-torque latency" in stdout and "without a fresh torque" in stdout
    assert all(code in (0, None) for code in s["exit_codes"].values()), s["exit_codes"]
