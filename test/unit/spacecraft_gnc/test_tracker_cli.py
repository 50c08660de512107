"""``gnc track``: the subcommand end to end on a small synthetic reference file."""
import json

import pytest

from adcs_tracker.synthetic import synthetic_reference
from spacecraft_gnc.cli import main


@pytest.fixture(scope="module")
def ref_file(tmp_path_factory):
    return synthetic_reference("smooth", T=30.0, seed=2).save(tmp_path_factory.mktemp("ref") / "ref.npz")


def test_track_json_last_line(ref_file, capsys, tmp_path):
    assert main(["track", "--reference", str(ref_file), "--dt", "0.5", "--json", "--plot", str(tmp_path)]) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    d = json.loads(last)
    for loop in ("open_loop", "closed_loop"):
        assert set(d[loop]) >= {"q_e_max", "q_e_avg", "w_e_max", "w_e_avg"}
    assert 0.0 < d["max_abs_torque"] <= 0.06
    assert d["dt"] == pytest.approx(0.5) and d["steps"] == 60
    assert d["closed_loop"]["q_e_max"] < d["open_loop"]["q_e_max"]
    assert {p.name for p in tmp_path.iterdir()} >= {"fig17_quaternion.png", "fig18_angular_velocity.png",
                                                    "fig19_errors.png"}


def test_track_bad_input_is_a_clear_error(tmp_path, capsys):
    bad = tmp_path / "missing.npz"
    assert main(["track", "--reference", str(bad)]) == 2
    assert "cannot read" in capsys.readouterr().err


def test_track_needs_an_input():
    with pytest.raises(SystemExit):
        main(["track"])
