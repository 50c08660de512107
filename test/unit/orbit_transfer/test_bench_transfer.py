"""bench/bench_transfer.py runs both of our solvers and scipy's peers on Bryson-Ho (canonical units)."""
from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[3] / "bench" / "bench_transfer.py"


def test_bench_runs_both_solvers(capsys):
    spec = importlib.util.spec_from_file_location("bench_transfer", BENCH)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    assert bench.main(["--repeats", "1", "--json"]) == 0
    data = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    res = data["results"]
    assert res["limited_newton"]["converged"] and res["scipy_root_hybr_jac"]["converged"]
    assert res["limited_newton"]["tf"] == pytest.approx(res["scipy_root_hybr_jac"]["tf"], abs=1e-8)
