"""``gnc montecarlo --onboard`` in process on a few short runs: the summary's Table 5 metrics, estimation
metrics and consistency are those of the stored rows and series, the store resumes, ``--plot`` adds the
consistency figure, and options that do not go together are one line and exit code 2."""
from __future__ import annotations

import json

import numpy as np
import pytest

from spacecraft_gnc.cli import main as gnc

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")


@pytest.fixture(scope="module")
def reference_file(tmp_path_factory, sc):
    from adcs_tracker.synthetic import synthetic_reference
    path = tmp_path_factory.mktemp("mc") / "ref.npz"
    synthetic_reference("smooth", T=5.0, sc=sc, level=0.5).save(path)
    return path


def _json(capsys) -> dict:
    return json.loads(capsys.readouterr().out.strip().splitlines()[-1])


def test_onboard_campaign_reports_consistency_and_resumes(reference_file, tmp_path, capsys):
    from adcs_tracker.campaign import ResultsStore
    from adcs_tracker.onboard import chi2_band
    from adcs_tracker.onboard_campaign import consistency
    args = ["montecarlo", "--onboard", "--reference", str(reference_file), "--out", str(tmp_path / "mc"),
            "--chunk", "2", "--json"]
    assert gnc(args + ["--runs", "2"]) == 0
    first = _json(capsys)
    assert first["new_runs"] == 2 and first["consistency"]["runs"] == 2
    assert gnc(args + ["--runs", "3", "--plot", str(tmp_path / "plots")]) == 0
    out = capsys.readouterr().out
    s = json.loads(out.strip().splitlines()[-1])
    assert s["runs"] == 3 and s["new_runs"] == 1                       # two came from the store
    assert "NEES (6 dof) averaged over 3 runs" in out and "NIS (3 dof)" in out
    c = s["consistency"]
    assert c["nees"]["band"] == pytest.approx(list(chi2_band(6, 3))) and c["nis"]["dof"] == 3
    store = ResultsStore(tmp_path / "mc", json.loads((tmp_path / "mc" / "meta.json").read_text())["fingerprint"])
    _, nees, nis = store.series(range(3), names=("nees", "nis"))
    again = consistency(nees, nis)
    assert c["nees"]["mean"] == pytest.approx(again["nees"]["mean"]) and c["nis"]["mean"] == pytest.approx(
        again["nis"]["mean"])
    rows = store.rows()
    assert c["updates_used"] == sum(r["updates_used"] for r in rows) > 0
    assert s["metrics"]["nees_mean"]["max"] == pytest.approx(max(r["nees_mean"] for r in rows))
    assert s["metrics"]["q_e_max"]["max"] == pytest.approx(max(r["q_e_max"] for r in rows))
    assert np.isfinite(s["metrics"]["attitude_error_rms"]["mean"])
    assert (tmp_path / "plots" / "montecarlo_consistency.png").stat().st_size > 5000


def test_a_plain_store_is_not_an_onboard_one(reference_file, tmp_path, capsys):
    base = ["montecarlo", "--reference", str(reference_file), "--out", str(tmp_path / "mc"), "--runs", "1"]
    assert gnc(base) == 0
    capsys.readouterr()
    assert gnc(base + ["--onboard"]) == 2
    assert "holds another campaign" in capsys.readouterr().err


@pytest.mark.parametrize("extra, says", [(["--sensors", "x.yaml"], "--sensors needs --onboard"),
                                         (["--onboard", "--backend", "basilisk"], "builtin plant"),
                                         (["--onboard", "--worst-by", "nope"], "nees_mean")])
def test_options_that_do_not_go_together(reference_file, tmp_path, capsys, extra, says):
    assert gnc(["montecarlo", "--reference", str(reference_file), "--out", str(tmp_path / "mc")] + extra) == 2
    err = capsys.readouterr().err
    assert err.startswith("gnc montecarlo: ") and says in err and "Traceback" not in err
