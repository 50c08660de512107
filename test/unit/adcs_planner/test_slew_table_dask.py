"""The slew-table runner over a Dask cluster (the CLI's ``--dask`` map; skipped without dask.distributed)."""
from __future__ import annotations

import sys

import pytest

from adcs_planner import slew_table as st
from spacecraft_gnc.cli.parallel import mapper


def test_dask_cluster_runs_and_resumes(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    from test_slew_table import double_integrator_solve
    jobs = st.grid_jobs(3, [-20, 5, 120])
    cluster = distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False, protocol="tcp",
                                       host="127.0.0.1", dashboard_address=None)
    try:
        out = tmp_path / "dask.csv"
        with mapper(dask_address=cluster.scheduler_address) as map_unordered:
            s = st.run_grid(out, jobs[:4], solve_fn=double_integrator_solve, map_unordered=map_unordered)
            assert s.computed == 4
            s = st.run_grid(out, jobs, solve_fn=double_integrator_solve, map_unordered=map_unordered)
            assert (s.skipped, s.computed) == (4, 5)
    finally:
        cluster.close()
    serial = tmp_path / "serial.csv"
    st.run_grid(serial, jobs, solve_fn=double_integrator_solve)
    key = lambda r: st.row_key((r["axis_x"], r["axis_y"], r["axis_z"]), r["angle_deg"])   # noqa: E731
    assert {key(r): r["tf"] for r in st.read_rows(out)} == {key(r): r["tf"] for r in st.read_rows(serial)}


def test_dask_missing_gives_clear_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "dask.distributed", None)        # import fails as if not installed
    with pytest.raises(RuntimeError, match="dask"):
        with mapper(dask_address="tcp://127.0.0.1:1"):
            pass
