"""bench/summary.py: the table's rows from each bench's JSON line, against the targets."""
from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from bench.summary import RUNS, rows_of  # noqa: E402


def test_each_target_is_judged_from_the_figures():
    (slew,) = rows_of("bench_slew", {"ptr_ms": 8.0, "peers_ms": {"ipopt_best_of_two": 30.0},
                                     "ptr_failures": 0, "peer_failures": 1})
    assert slew[1] == "8.0 ms" and "3.75x" in slew[2] and "**not met**" not in slew[3]
    (slew_slow,) = rows_of("bench_slew", {"ptr_ms": 16.0, "peers_ms": {"ipopt": 36.0}})
    assert slew_slow[3].count("**not met**") == 2          # 16 ms > 15 ms, and 2.25x < 2.5x
    (pointing,) = rows_of("bench_pointing", {"wall_s": 0.31})
    assert "**not met**" in pointing[3]
    (side,) = rows_of("bench_pointing", {"wall_s": 0.5, "path": "new", "wall_s_new": 0.5, "wall_s_clarabel": 0.4})
    assert "(new)" in side[0] and side[2] == "clarabel 0.400 s (0.80x)"   # the other paths of the same run
    (grid,) = rows_of("bench_slew_table", {"grid_min": 1.5})
    assert "**not met**" not in grid[3]
    (demo,) = rows_of("bench_demo", {"rtf": 250.0, "ros_ms_per_step": 0.5, "pingpong_ms": 0.2})
    assert "250x" in demo[1] and demo[3].endswith("**not met**")        # 0.5 > 2 x 0.2
    growth = {"K": [151, 2401], "cpu_ms_per_iter": [10.0, 200.0], "iterations": [3, 5], "solver_iterations": [21, 21],
              "fit": [0.5, 0.08], "max_fit_ratio": 1.2, "iteration_spread": 2}
    pointing_growth, slew_growth = rows_of("bench_growth", {"pointing": growth, "slew": dict(growth, max_fit_ratio=2.0)})
    assert "1.20x" in pointing_growth[1] and "**not met**" not in pointing_growth[3]
    assert slew_growth[3] == ""                                         # the slew's growth has no target
    (too_steep,) = rows_of("bench_growth", {"pointing": dict(growth, max_fit_ratio=1.4, iteration_spread=3)})
    assert too_steep[3].count("**not met**") == 2
    (transfer,) = rows_of("bench_transfer", {"results": {"limited_newton": {"median_ms": 4.0},
                                                         "scipy_solve_bvp": {"median_ms": 90.0}}})
    assert "scipy_solve_bvp 90.0 ms" in transfer[2] and "**not met**" not in transfer[3]
    (compare,) = rows_of("bench_compare", {"wall_s": 310.0, "plan_s": 40.0, "runs": 100, "slews": 20,
                                           "workers": 2, "load_before": 1.0, "load_after": 2.0})
    assert compare[1] == "310 s" and "**not met**" in compare[3]
    (constellation,) = rows_of("bench_constellation", {
        "satellites": 12, "scheduler": "greedy", "workers": 2, "wall_s": 244.4, "assign_s": 179.0,
        "pointing_s": 64.0, "total": 1689, "single_name": "gb1", "single": 146, "converged": 12, "planned": 12,
        "table4": 6, "load_before": 1.0, "load_after": 2.0})
    assert "N = 12" in constellation[0] and constellation[1] == "244 s" and "1689 targets (gb1 alone 146)" \
        in constellation[2]
    stat = {"p50": 2.0, "max": 3.5}
    (urgent,) = rows_of("bench_urgent", {"targets": 10, "to_reference": stat, "to_gains": {"p50": 4.0, "max": 6.0},
                                         "schedule": stat, "replan": stat, "design": stat, "observed": 9,
                                         "converged": 10, "lead_s": 20, "within_lead": 10, "load_before": 1.0,
                                         "load_after": 1.5})
    assert urgent[1] == "2.0 / 3.5 s" and "-> new gains 4.0 / 6.0 s" in urgent[2] and "observed 9/10" in urgent[2]
    nan = {"p50": float("nan"), "max": float("nan")}              # bench_urgent --no-gains
    (untimed,) = rows_of("bench_urgent", {"targets": 10, "to_reference": stat, "to_gains": nan, "schedule": stat,
                                          "replan": stat, "design": nan, "observed": 9, "converged": 10, "lead_s": 20,
                                          "within_lead": 10, "load_before": 1.0, "load_after": 1.5})
    assert "gains not timed" in untimed[2] and "nan" not in untimed[2]


def test_every_bench_it_runs_exists_and_takes_json():
    bench = Path(__file__).resolve().parents[2] / "bench"
    for name in RUNS:
        text = (bench / f"{name}.py").read_text()
        assert '"--json"' in text, name


def test_growth_and_floor_tables():
    from bench.summary import detail_tables
    growth = {"K": [151, 301], "cpu_ms_per_iter": [10.0, 21.0], "iterations": [3, 4], "solver_iterations": [21, 22],
              "fit": [-1.0, 0.073], "max_fit_ratio": 1.05, "iteration_spread": 1}
    kernels = {"K": 30, "factor_flops": 7.3e5, "factor_gflops": 3.5, "solve_flops": 9.5e4, "solve_gflops": 2.2,
               "peak_gflops": 39.1, "paths": {"slew riccati": {"newton_kflop": 923.0, "ptr_iterations": 5,
                                                               "ipm_iterations": 18.0, "kernel_ms": 26.7,
                                                               "floor_ms": 2.1}}}
    lines = detail_tables({"bench_growth": {"pointing": growth}, "bench_kernels": kernels})
    assert "| pointing | 301 | 21.00 | 20.97 | 1.00 | 4 | 22.0 |" in lines
    assert "| slew riccati | 923 | 5 x 18.0 | 26.70 | 2.100 |" in lines
    assert detail_tables({"bench_growth": None}) == []                 # a failed bench: no table


def _realtime_rate(p99: float, missing: int, rate: float = 10.0, priority: str = "") -> dict:
    stage = {"count": 1200.0, "p50_ms": 1.0, "p99_ms": 2.0, "max_ms": 3.0}
    stages = {k: stage for k in ("plant_step", "estimator_step", "estimator_filter", "estimator_filter_cpu",
                                 "tracker_answer", "tracker_answer_cpu")}
    return {"latency": {"count": 1199.0, "p50_ms": 5.0, "p99_ms": p99, "max_ms": 40.0}, "missing": missing,
            "steps": 1200, "late": missing, "stages": stages, "load_average": [3.0, 2.0, 1.0],
            "planner": {"state": "converged", "solve_start_s": 10.0, "solve_wall_s": 4.5, "solved_in_run": True},
            "rate_hz": rate, "loop_priority": priority}


def test_realtime_rows_judge_10_hz_only():
    ten, fifty, niced = rows_of("bench_realtime", {"seconds": 120.0, "rates": {
        "10": _realtime_rate(12.0, 0), "50": _realtime_rate(30.0, 7, 50.0), "10 fifo:10": _realtime_rate(3.0, 0, priority="fifo:10")}})
    assert "10 Hz" in ten[0] and ten[1] == "5.0 / 12.0 / 40.0 ms" and "**not met**" not in ten[3]
    assert "no fresh torque 0 of 1200" in ten[2] and "planner solved in 4.5 s" in ten[2]
    assert "50 Hz" in fifty[0] and fifty[3] == ""                     # 50 Hz: reported, no target
    assert "fifo:10" in niced[0] and niced[3] == ""                  # the priority run: a floor, no target
    (late,) = rows_of("bench_realtime", {"seconds": 120.0, "rates": {"10": _realtime_rate(25.0, 2)}})
    assert late[3].count("**not met**") == 2                           # 2 missing steps, p99 25 ms > 20 ms


def test_only_replaces_just_the_rows_and_tables_it_ran():
    from bench.summary import detail_tables, merged_summary, parse_summary
    growth = {"K": [151, 301], "cpu_ms_per_iter": [10.0, 21.0], "iterations": [3, 4], "solver_iterations": [21, 22],
              "fit": [-1.0, 0.073], "max_fit_ratio": 1.05, "iteration_spread": 1}
    old = "\n".join(["# Bench summary", "", "Started A; ended B.", "",
                     "| figure | value | peer or floor (same run) | target |", "|---|---|---|---|",
                     "| slew (`bench_slew`, 3 s) | 1 ms | | |", "| grid (`bench_growth`, 9 s) | 1.1x | | |",
                     "| bench_milp | FAILED | exit code 1 | |", *detail_tables({"bench_growth": {"pointing": growth}}),
                     ""])
    new = merged_summary(old, ["bench_milp"], [("bench_milp", "| milp (`bench_milp`, 50 s) | 275 | | |")], [],
                         "Rows of bench_milp (`--only`): started C; ended D.")
    parsed = parse_summary(new)
    assert [name for name, _ in parsed["rows"]] == ["bench_slew", "bench_milp", "bench_growth"]   # RUNS order
    assert "| milp (`bench_milp`, 50 s) | 275 | | |" in new and "FAILED" not in new
    assert parsed["dates"] == ["Started A; ended B.", "Rows of bench_milp (`--only`): started C; ended D."]
    assert "| pointing | 301 | 21.00 | 20.97 | 1.00 | 4 | 22.0 |" in new          # another bench's table stays
    again = merged_summary(new, ["bench_milp"], [("bench_milp", "| milp (`bench_milp`, 51 s) | 276 | | |")], [],
                           "Rows of bench_milp (`--only`): started E; ended F.")
    assert parse_summary(again)["dates"] == ["Started A; ended B.", "Rows of bench_milp (`--only`): started E; ended F."]
    assert again.count("bench_milp`,") == 1
    unchanged = merged_summary(old, [], [], [], "Rows of  (`--only`): started; ended.")
    assert sorted(parse_summary(unchanged)["rows"]) == sorted(parse_summary(old)["rows"])   # (in RUNS order)
    assert parse_summary(unchanged)["sections"] == parse_summary(old)["sections"]
