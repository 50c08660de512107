"""Campaigns (adcs_tracker.campaign): chunking through any map, the resumable results store, summary
statistics against numpy, and the plots."""
import json

import numpy as np
import pytest

from adcs_tracker.batch import METRICS
from adcs_tracker.campaign import ResultsStore, make_setup, run_campaign, summarize
from adcs_tracker.dispersions import Dispersions
from adcs_tracker.synthetic import synthetic_reference


@pytest.fixture(scope="module")
def setup(sc):
    ref = synthetic_reference("smooth", T=10.0, sc=sc, level=0.5)
    return make_setup(ref, sc, Dispersions.load(), dt=0.1)[0]


def test_chunks_do_not_change_rows(setup):
    a = run_campaign(setup, range(5), chunk=5)
    b = run_campaign(setup, range(5), chunk=2)
    assert [r["seed"] for r in a] == list(range(5))
    for x, y in zip(a, b):
        assert x["sampled"] == y["sampled"]
        assert all(abs(x[k] - y[k]) <= 1e-12 for k in METRICS)


def test_store_resumes_after_a_stop(setup, tmp_path):
    full = run_campaign(setup, range(6), chunk=2)
    store = ResultsStore(tmp_path, setup.fingerprint)
    calls = []

    def stopping_map(fn, items):
        for i, item in enumerate(items):
            if i == 1:
                raise KeyboardInterrupt
            calls.append(item)
            yield fn(item)
    with pytest.raises(KeyboardInterrupt):
        run_campaign(setup, range(6), store, map_unordered=stopping_map, chunk=2)
    assert store.done() == {0, 1}
    with open(store.runs_path, "a") as f:
        f.write('{"seed": 5, "cut sh')                          # a crash mid-line: that run is redone
    seen = []

    def counting_map(fn, items):
        for item in items:
            seen.append(item)
            yield fn(item)
    rows = run_campaign(setup, range(6), ResultsStore(tmp_path, setup.fingerprint), map_unordered=counting_map,
                        chunk=2)
    assert seen == [[2, 3], [4, 5]]
    assert [r["seed"] for r in rows] == list(range(6))
    assert all(abs(r[k] - f[k]) <= 1e-12 for r, f in zip(rows, full) for k in METRICS)
    seeds, q_e, _ = ResultsStore(tmp_path, setup.fingerprint).series()
    assert seeds.tolist() == list(range(6)) and q_e.shape[0] == 6


def test_store_refuses_another_campaign(setup, tmp_path):
    ResultsStore(tmp_path, setup.fingerprint)
    with pytest.raises(ValueError, match="another campaign"):
        ResultsStore(tmp_path, "0123456789abcdef")


def test_summary_statistics_and_worst_seeds():
    rng = np.random.default_rng(0)
    rows = [{"seed": s, **{k: float(rng.uniform()) for k in METRICS}} for s in range(50)]
    s = summarize(rows, worst=3, by="q_e_max")
    v = np.array([r["q_e_max"] for r in rows])
    m = s["metrics"]["q_e_max"]
    assert m["p95"] == pytest.approx(np.percentile(v, 95)) and m["p99"] == pytest.approx(np.percentile(v, 99))
    assert m["median"] == pytest.approx(np.median(v)) and m["max"] == v.max() and m["mean"] == pytest.approx(v.mean())
    assert [w["seed"] for w in s["worst"]] == [int(i) for i in np.argsort(-v)[:3]]
    json.dumps(s)


def test_plots_are_written(setup, tmp_path):
    from adcs_tracker.campaign_plots import plot_campaign
    store = ResultsStore(tmp_path / "store", setup.fingerprint)
    rows = run_campaign(setup, range(4), store, chunk=4)
    _, q_e, w_e = store.series()
    paths = plot_campaign(rows, setup.tables.t[setup.tables.node_steps], q_e, w_e, tmp_path / "plots", 0.8)
    assert [p.name for p in paths] == ["montecarlo_histograms.png", "montecarlo_cdf.png", "montecarlo_envelope.png"]
    assert all(p.stat().st_size > 10_000 for p in paths)
