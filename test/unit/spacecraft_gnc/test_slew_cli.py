import json

from spacecraft_gnc.cli import main

KEYS = ("converged", "tf", "energy", "peak_power", "iterations", "solve_time_s", "final_attitude_error_rad",
        "final_rate_rad_s", "max_abs_torque", "max_abs_momentum")


def test_gnc_slew_json_plot_and_reference(tmp_path, capsys):
    ref = tmp_path / "ref.npz"
    rc = main(["slew", "--axis", "0", "0", "1", "--angle", "30", "--json", "--plot", str(tmp_path / "plots"),
               "--save-reference", str(ref)])
    out = capsys.readouterr().out.strip().splitlines()
    d = json.loads(out[-1])
    assert rc == 0 and all(k in d for k in KEYS) and d["converged"] is True
    assert abs(d["tf"] - 19.7292 * (30 * 3.141592653589793 / 180) ** 0.5) < 0.02 * d["tf"]
    assert d["final_attitude_error_rad"] < 1e-3 and d["final_rate_rad_s"] < 1e-3
    assert len(list((tmp_path / "plots").glob("*.png"))) == 6
    from adcs_planner.reference import ReferenceTrajectory
    r = ReferenceTrajectory.load(ref)
    assert r.K == 30 and abs(r.t[-1] - d["tf"]) < 1e-9


def test_gnc_slew_rejects_bad_input(tmp_path, capsys):
    assert main(["slew", "--axis", "0", "0", "0", "--angle", "30"]) == 2
    bad = tmp_path / "sc.yaml"
    bad.write_text("J: [[1, 0], [0, 1]]\nA_r: [[1, 0, 0, 0]]\nJ_r: 1\nr_max: 1\nu_max: 1\n")
    assert main(["slew", "--axis", "1", "0", "0", "--angle", "30", "--spacecraft", str(bad)]) == 2
    assert "J" in capsys.readouterr().err
