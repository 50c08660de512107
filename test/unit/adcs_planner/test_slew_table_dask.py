"""The Dask path of the slew-table runner (optional: skipped without dask.distributed)."""
from __future__ import annotations

import sys

import pytest

from adcs_planner import slew_table as st


def test_dask_cluster_runs_and_resumes(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    from test_slew_table import double_integrator_solve
    jobs = st.grid_jobs(3, [-20, 5, 120])
    cluster = distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                       dashboard_address=None)
    try:
        out = tmp_path / "dask.csv"
        s = st.run_grid(out, jobs[:4], solve_fn=double_integrator_solve, dask_address=cluster.scheduler_address,
                        show_progress=False)
        assert s.computed == 4 and str(s.workers).startswith("dask")
        s = st.run_grid(out, jobs, solve_fn=double_integrator_solve, dask_address=cluster.scheduler_address,
                        show_progress=False)
        assert (s.skipped, s.computed) == (4, 5)
    finally:
        cluster.close()
    serial = tmp_path / "serial.csv"
    st.run_grid(serial, jobs, solve_fn=double_integrator_solve, workers=0, show_progress=False)
    key = lambda r: st.row_key((r["axis_x"], r["axis_y"], r["axis_z"]), r["angle_deg"])   # noqa: E731
    assert {key(r): r["tf"] for r in st.read_rows(out)} == {key(r): r["tf"] for r in st.read_rows(serial)}


def test_dask_missing_gives_clear_error(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "dask.distributed", None)        # import fails as if not installed
    with pytest.raises(RuntimeError, match="dask"):
        st.run_grid(tmp_path / "x.csv", st.grid_jobs(1, [10]), dask_address="tcp://127.0.0.1:1",
                    show_progress=False)
