"""``gnc montecarlo`` end to end: 20 runs through a Dask LocalCluster on 127.0.0.1 equal the in-process
ones and the serial per-step replays run by run; the CLI's store resumes, and ``gnc track
--dispersion-seed S`` replays the stored row."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

from adcs_tracker.batch import METRICS
from adcs_tracker.campaign import make_setup, replay, run_campaign
from adcs_tracker.dispersions import Dispersions
from adcs_tracker.synthetic import synthetic_reference


@pytest.fixture(scope="module")
def campaign(sc):
    ref = synthetic_reference("smooth", T=30.0, sc=sc, level=0.5)
    return ref, make_setup(ref, sc, Dispersions.load(), dt=0.1)


def _equal(a, b, tol=1e-12):
    return a["seed"] == b["seed"] and a["sampled"] == b["sampled"] and all(abs(a[k] - b[k]) <= tol for k in METRICS)


def test_dask_local_cluster_equals_serial_run_by_run(campaign):
    pytest.importorskip("dask.distributed")
    from spacecraft_gnc.cli.parallel import dask_map
    _, (setup, gains) = campaign
    seeds = list(range(20))
    with dask_map(None, 2) as map_unordered:
        dask_rows = run_campaign(setup, seeds, map_unordered=map_unordered, chunk=5)
    local_rows = run_campaign(setup, seeds, chunk=5)
    assert [r["seed"] for r in dask_rows] == seeds
    for d, l in zip(dask_rows, local_rows):
        assert _equal(d, l, 0.0)                                  # same chunks: bit for bit
        assert _equal(d, replay(gains, setup, d["seed"])[1])      # the serial per-step path: 1e-12


def _gnc(*args, tmp_path):
    out = subprocess.run([str(Path(sys.executable).parent / "gnc"), *args], capture_output=True, text=True,
                         cwd=tmp_path, timeout=600)
    assert out.returncode == 0, out.stderr
    return out.stdout


def test_cli_campaign_resumes_and_track_replays_a_seed(campaign, tmp_path):
    ref, _ = campaign
    ref.save(tmp_path / "ref.npz")
    args = ("montecarlo", "--reference", "ref.npz", "--chunk", "3", "--out", "mc", "--json")
    first = json.loads(_gnc(*args, "--runs", "3", tmp_path=tmp_path).splitlines()[-1])
    assert first["runs"] == 3 and first["new_runs"] == 3
    second = json.loads(_gnc(*args, "--runs", "6", "--plot", "plots", tmp_path=tmp_path).splitlines()[-1])
    assert second["runs"] == 6 and second["new_runs"] == 3        # the first 3 came from the store
    assert sorted(p.name for p in (tmp_path / "plots").iterdir()) == [
        "montecarlo_cdf.png", "montecarlo_envelope.png", "montecarlo_histograms.png"]
    rows = {r["seed"]: r for r in map(json.loads, (tmp_path / "mc" / "runs.jsonl").read_text().splitlines())}
    assert sorted(rows) == list(range(6))
    assert (tmp_path / "mc" / "reference.npz").is_file()          # the reference flown, for replays
    again = json.loads(_gnc("track", "--reference", "ref.npz", "--dt", "0.1", "--dispersion-seed", "4", "--json",
                            tmp_path=tmp_path).splitlines()[-1])
    assert _equal(again, rows[4])


def test_cli_refuses_a_store_of_another_campaign(campaign, tmp_path):
    ref, _ = campaign
    ref.save(tmp_path / "ref.npz")
    _gnc("montecarlo", "--reference", "ref.npz", "--runs", "1", "--out", "mc", tmp_path=tmp_path)
    (tmp_path / "d.yaml").write_text("wheels: {misalignment_deg: 1.0}\n")
    out = subprocess.run([str(Path(sys.executable).parent / "gnc"), "montecarlo", "--reference", "ref.npz", "--runs",
                          "1", "--out", "mc", "--dispersions", "d.yaml"], capture_output=True, text=True,
                         cwd=tmp_path, timeout=600)
    assert out.returncode == 2 and "holds another campaign" in out.stderr, out.stderr
