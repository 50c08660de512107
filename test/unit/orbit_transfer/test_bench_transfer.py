"""bench/bench_transfer.py runs our solvers (compiled and scipy engines), scipy's peers and heyoka on
Bryson-Ho (canonical units)."""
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
    # the compiled shots and the scipy engine (the method before them): the same answer, iterate for iterate
    assert res["limited_newton_scipy"]["tf"] == pytest.approx(res["limited_newton"]["tf"], abs=1e-9)
    assert res["limited_newton_scipy"]["iterations"] == res["limited_newton"]["iterations"]
    # the peer (heyoka's Taylor integrator, a different method): the same transfer
    if "missing" not in res["heyoka_taylor"]:
        assert res["heyoka_taylor"]["converged"]
        assert res["heyoka_taylor"]["tf"] == pytest.approx(res["limited_newton"]["tf"], abs=1e-9)
