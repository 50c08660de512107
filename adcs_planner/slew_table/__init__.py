"""Slew tables (attitude paper, sections V.A, VI.A, Table 3, Fig. 10), one module per concept:

- :mod:`.grid` -- the 100 Fibonacci axes x 88 angles = 8,800 Minimum-Time Slews from the identity;
- :mod:`.store` -- the CSV file: rows appended as they arrive, resume, compaction; the table as arrays;
- :mod:`.runner` -- one job -> one row, and the resumable runner over a caller's ``map_unordered``;
- :mod:`.fits` -- the per-axis fits ``T = a theta^b``, ``E = c theta + d`` of Table 3;
- :mod:`.estimator` -- minimum time and energy for any rotation (the ``EstimateSlew`` service);
- :mod:`.plots` -- Fig. 10 and Fig. 1.

``from adcs_planner import slew_table as st`` gives every public name below. No rclpy, no process pools
here: the CLI (``gnc slew-table``) fills the runner's ``map_unordered`` and ``progress``.
"""
from .estimator import (SlewEstimate, SlewEstimator, default_estimator, default_table_path, estimate_slew,
                        relative_rotation)
from .fits import AxisFit, fit_axis, fit_linear, fit_power_law, fit_table, summarize_fits, write_fits
from .grid import PRINCIPAL_AXES, SlewJob, fibonacci_axes, grid_jobs, paper_angles_deg, row_key
from .plots import plot_table
from .runner import RunSummary, default_solve, run_grid, run_job
from .store import (COLUMNS, FITS_FILE, PRINCIPAL_FILE, TABLE_FILE, SlewTable, TableWriter, compact_table,
                    latest_rows, pending_jobs, read_rows)

__all__ = [
    "AxisFit", "COLUMNS", "FITS_FILE", "PRINCIPAL_AXES", "PRINCIPAL_FILE", "RunSummary", "SlewEstimate",
    "SlewEstimator", "SlewJob", "SlewTable", "TABLE_FILE", "TableWriter", "compact_table", "default_estimator",
    "default_solve", "default_table_path", "estimate_slew", "fibonacci_axes", "fit_axis", "fit_linear",
    "fit_power_law", "fit_table", "grid_jobs", "latest_rows", "paper_angles_deg", "pending_jobs", "plot_table",
    "read_rows", "relative_rotation", "row_key", "run_grid", "run_job", "summarize_fits", "write_fits",
]
