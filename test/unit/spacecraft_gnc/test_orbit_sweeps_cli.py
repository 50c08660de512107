"""Sweeps (Fig. 4 / Fig. 6 machinery), plots, the ``gnc transfer`` CLI and the bench (canonical units)."""
from __future__ import annotations

import json
import os
import sys

import pytest

from orbit_transfer import TransferRequest, solve_transfer
from orbit_transfer import sweeps



def test_grid_covers_the_paper_range():
    pts = sweeps.grid(20, 20)
    assert len(pts) == 400
    assert min(r for r, _ in pts) == pytest.approx(1.1) and max(r for r, _ in pts) == pytest.approx(100.0)
    assert min(s for _, s in pts) == pytest.approx(0.1) and max(s for _, s in pts) == pytest.approx(100.0)


def test_sweep_in_process_and_summary():
    rows = sweeps.run_sweep([(1.525, 1.933), (1.1, 0.3), (1.1, 100.0)], workers=0, show_progress=False)
    by_key = {(r["radius"], r["s"]): r for r in rows}
    bh = by_key[(1.525, 1.933)]
    assert bh["status"] == "converged" and bh["region"] == "elliptic"
    assert bh["accel"] == pytest.approx(0.525 / 1.933 ** 2)
    assert by_key[(1.1, 100.0)]["status"] == "skipped"              # A = 1e-5 < a_min
    summary = sweeps.summarize(rows)
    assert summary["attempted"] == 2 and summary["fraction_converged"] == 1.0
    assert summary["worst"]["iterations"] == max(r["iterations"] for r in rows if r["status"] == "converged")


def test_sweep_process_pool_matches_in_process():
    pts = [(2.0, 0.5), (3.0, 2.0)]
    a = sweeps.run_sweep(pts, workers=0, show_progress=False)
    b = sweeps.run_sweep(pts, workers=2, show_progress=False)
    assert [r["tf"] for r in a] == pytest.approx([r["tf"] for r in b], abs=1e-12)


def test_dask_missing_is_a_clear_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "dask.distributed", None)        # import fails as if not installed
    with pytest.raises(RuntimeError, match="dask.distributed"):
        sweeps.run_sweep([(2.0, 0.5)], dask_address="tcp://127.0.0.1:1", show_progress=False)


def test_dask_cluster_matches_in_process():
    distributed = pytest.importorskip("dask.distributed")
    pts = [(2.0, 0.5), (3.0, 2.0)]
    cluster = distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None)
    try:
        rows = sweeps.run_sweep(pts, dask_address=cluster.scheduler_address, show_progress=False)
    finally:
        cluster.close()
    serial = sweeps.run_sweep(pts, workers=0, show_progress=False)
    assert [r["tf"] for r in rows] == pytest.approx([r["tf"] for r in serial], abs=1e-12)


def test_plots_write_files(tmp_path):
    from orbit_transfer import plots
    sol2 = solve_transfer(TransferRequest(radius=1.525, thrust=0.1405, mdot=-0.07488))
    paths = plots.solution_figures(sol2, str(tmp_path / "bh"))
    rows = sweeps.run_sweep([(1.525, 1.0), (1.525, 2.0), (2.0, 1.5)], workers=0, show_progress=False)
    paths += [plots.plot_locus(rows, str(tmp_path / "fig4.png")),
              plots.plot_iteration_map(rows, str(tmp_path / "fig6.png"))]
    for p in paths:
        assert os.path.getsize(p) > 5000


def _cli(capsys, *argv):
    from spacecraft_gnc.cli import main
    code = main(["transfer", *argv])
    out = capsys.readouterr().out.strip().splitlines()
    return code, out


def test_cli_json_keys(capsys):
    code, out = _cli(capsys, "--radius", "1.525", "--thrust", "0.1405", "--mdot", "-0.07488", "--json")
    assert code == 0
    data = json.loads(out[-1])
    for key in ("converged", "tf", "costates", "iterations", "initial_guess", "region", "formulation"):
        assert key in data
    assert data["converged"] and abs(data["tf"] - 3.31926) < 5e-5
    assert set(data["costates"]) == {"lambda_r", "lambda_u", "lambda_v"}
    assert data["region"] == "elliptic"


def test_cli_3d_paper_formulation_and_plots(capsys, tmp_path):
    code, out = _cli(capsys, "--radius", "5", "--thrust", "0.1", "--mdot", "-0.05", "--inclination", "45",
                     "--formulation", "paper", "--json", "--plot", str(tmp_path))
    data = json.loads(out[-1])
    assert code == 0 and data["formulation"] == "paper"
    assert set(data["costates"]) == {"lambda_x", "lambda_y", "lambda_z", "lambda_xdot", "lambda_ydot", "lambda_zdot"}
    assert abs(data["tf"] - 10.985076) < 2e-6
    assert len(data["figures"]) == 3 and all(os.path.exists(p) for p in data["figures"])


def test_cli_bad_input_names_the_field(capsys):
    code, out = _cli(capsys, "--radius", "1.0", "--thrust", "0.1", "--json")
    assert code == 2
    assert json.loads(out[-1])["error"].startswith("radius")


def test_bench_runs_both_solvers(capsys):
    import importlib.util
    spec = importlib.util.spec_from_file_location(
        "bench_transfer", os.path.join(os.path.dirname(__file__), "..", "..", "..", "bench", "bench_transfer.py"))
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    assert bench.main(["--repeats", "1", "--json"]) == 0
    data = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    res = data["results"]
    assert res["limited_newton"]["converged"] and res["scipy_root_hybr_jac"]["converged"]
    assert res["limited_newton"]["tf"] == pytest.approx(res["scipy_root_hybr_jac"]["tf"], abs=1e-8)


@pytest.mark.slow
def test_fig6_iteration_map_20x20():
    """Fig. 6 over a 20 x 20 (R, S) grid from the models, no fallbacks, each run capped at 30 iterates.
    Measured: the default (multiple shooting) 316 / 316 attempted (84 with A < 0.01 skipped), median 8,
    worst 26; the paper's single shooting 276 / 316 (87.3 %), worst 27."""
    grid = sweeps.grid(20, 20)
    summary = sweeps.summarize(sweeps.run_sweep(grid, workers=None, show_progress=False))
    assert summary["attempted"] == 316
    assert summary["fraction_converged"] == 1.0, summary["failed"]
    assert summary["max_iterations"] <= 30
    paper = sweeps.summarize(sweeps.run_sweep(grid, method="single", workers=None, show_progress=False))
    assert 0.85 <= paper["fraction_converged"] < 1.0, paper
    assert paper["max_iterations"] <= 30


def test_random_points_cover_the_range_with_a_min():
    pts = sweeps.random_points(200, seed=11, a_min=0.01)
    assert len(pts) == 200 and pts == sweeps.random_points(200, seed=11, a_min=0.01)
    assert all(1.1 <= r <= 100.0 and 0.1 <= s <= 100.0 and (r - 1.0) / s ** 2 >= 0.01 for r, s in pts)
    assert max(s for _, s in pts) > 30.0 and min(s for _, s in pts) < 0.3       # both ends reached


def test_gnc_transfer_sweep_cli(tmp_path, capsys):
    from spacecraft_gnc.cli import main
    out = tmp_path / "map.json"
    code = main(["transfer-sweep", "--n-radius", "2", "--n-s", "3", "--workers", "0",
                 "--out", str(out), "--plot", str(tmp_path)])
    assert code == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    saved = json.loads(out.read_text())
    assert summary["points"] == 6 and saved["summary"]["converged"] == summary["converged"]
    assert {row["method"] for row in saved["rows"] if row["status"] == "converged"} == {"multiple"}
    assert (tmp_path / "fig6_iteration_map.png").stat().st_size > 10000
