"""bench/summary.py: the table's rows from each bench's JSON line, against the issue-18 targets."""
from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from bench.summary import RUNS, rows_of  # noqa: E402


def test_each_target_is_judged_from_the_figures():
    (slew,) = rows_of("bench_slew", {"ptr_ms": 8.0, "peers_ms": {"ipopt_best_of_two": 30.0},
                                     "ptr_failures": 0, "peer_failures": 1})
    assert slew[1] == "8.0 ms" and "3.75x" in slew[2] and "**not met**" not in slew[3]
    (slew_slow,) = rows_of("bench_slew", {"ptr_ms": 12.0, "peers_ms": {"ipopt": 30.0}})
    assert slew_slow[3].count("**not met**") == 2          # 12 ms > 10 ms, and 2.5x < 3x
    (pointing,) = rows_of("bench_pointing", {"wall_s": 0.3})
    assert "**not met**" in pointing[3]
    (grid,) = rows_of("bench_slew_table", {"grid_min": 1.5})
    assert "**not met**" not in grid[3]
    (demo,) = rows_of("bench_demo", {"rtf": 250.0, "ros_ms_per_step": 0.5, "pingpong_ms": 0.2})
    assert "250x" in demo[1] and demo[3].endswith("**not met**")        # 0.5 > 2 x 0.2
    (transfer,) = rows_of("bench_transfer", {"results": {"limited_newton": {"median_ms": 4.0},
                                                         "scipy_solve_bvp": {"median_ms": 90.0}}})
    assert "scipy_solve_bvp 90.0 ms" in transfer[2] and "**not met**" not in transfer[3]


def test_every_bench_it_runs_exists_and_takes_json():
    bench = Path(__file__).resolve().parents[2] / "bench"
    for name in RUNS:
        text = (bench / f"{name}.py").read_text()
        assert '"--json"' in text, name
