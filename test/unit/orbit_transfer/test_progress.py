"""Per-iterate progress of a solve (orbit_transfer.progress): one report per counted iterate, in order,
equal to the solution's own history; and the worker-process pool carries it back before the result."""
from __future__ import annotations

import math

import pytest

from orbit_transfer import progress, solve_transfer
from spacecraft_gnc.service.transfer_request import Limits, core_request, validate_request

BRYSON_HO = dict(final_radius=1.525, thrust=0.1405, mass_flow_rate=-0.07488)
CASES = {   # each path of the driver: multiple shooting (+ polish), single shooting, lowering, 3D homotopy
    "bryson-ho, multiple shooting": BRYSON_HO,
    "bryson-ho, single shooting (paper)": {**BRYSON_HO, "formulation": "paper"},
    "R = 4, low thrust (polish)": dict(final_radius=4.0, thrust=0.01, mass_flow_rate=-0.001),
    "lowering": dict(final_radius=0.7, thrust=0.1405, mass_flow_rate=-0.07488),
    "3D, 17 deg (homotopy)": {**BRYSON_HO, "inclination": 0.3},
    "3D, 45.8 deg, unconverged (homotopy stops)": dict(final_radius=8.0, thrust=0.003, mass_flow_rate=-0.0005,
                                                       inclination=0.8, max_iterations=60),
}


def observed(fields):
    got = []
    with progress.observing(got.append):
        solution = solve_transfer(core_request(validate_request(fields)))
    return solution, got


@pytest.mark.parametrize("name", list(CASES))
def test_one_report_per_counted_iterate_equal_to_the_history(name):
    solution, got = observed(CASES[name])
    assert [p.iteration for p in got] == list(range(1, solution.iterations + 1))
    for p, row in zip(got, solution.history):
        assert p.residual_norm == row["residual_norm"] or (math.isinf(p.residual_norm) and math.isinf(row["residual_norm"]))
        assert p.rejected == bool(row.get("rejected", False))
    assert got[0].stage == progress.MODEL_GUESS and got[0].limiter_factor == 0.0
    assert {p.stage for p in got} <= set(progress.STAGES)


def test_the_direct_stage_reports_one_per_row_too():
    """3D with the direct arbiter (the service's direct_budget): the coplanar start's own solve is one row
    and one report, every walk step and direct solve one each, so the reports still number the solution's
    iterations (they did not: 9 reports of the coplanar solve, 3 walk rows unreported)."""
    pytest.importorskip("casadi")
    fields = CASES["3D, 45.8 deg, unconverged (homotopy stops)"]
    got = []
    with progress.observing(got.append):
        solution = solve_transfer(core_request(validate_request(fields, Limits(direct_budget=3.0))))
    assert solution.request.fallback == "direct"
    assert [p.iteration for p in got] == list(range(1, solution.iterations + 1))
    direct = [(p, row) for p, row in zip(got, solution.history) if row["stage"].startswith("direct ")]
    assert direct and direct[0][1]["stage"].startswith("direct coplanar start")
    assert all(p.stage == progress.FALLBACK and p.detail.startswith("direct method: ") for p, _ in direct)


def test_bryson_ho_stages_factors_and_times():
    solution, got = observed(BRYSON_HO)
    assert solution.converged and solution.tf == pytest.approx(3.31926, abs=5e-5)       # Table 2
    assert [p.stage for p in got[1:]] == [progress.MULTIPLE_SHOOTING] * (len(got) - 1)
    assert [p.limiter_factor for p in got[1:]] == [row["scale"] for row in solution.history[:-1]]
    assert [p.time_of_flight for p in got] == pytest.approx([row["tf"] for row in solution.history], rel=1e-12)
    assert all(b.elapsed >= a.elapsed for a, b in zip(got, got[1:]))


def test_no_observer_no_reports_and_a_broken_observer_does_not_break_the_solve():
    plain = solve_transfer(core_request(validate_request(BRYSON_HO)))

    def broken(_):
        raise RuntimeError("watcher bug")
    with progress.observing(broken):
        watched = solve_transfer(core_request(validate_request(BRYSON_HO)))
    assert watched.tf == plain.tf and watched.iterations == plain.iterations


def test_the_process_pool_delivers_progress_before_the_result():
    from spacecraft_gnc.service.process_pool import ProcessWorkers
    from spacecraft_gnc.service.workers import run_solver_observed
    seen, order = [], []
    pool = ProcessWorkers(1)
    try:
        future = pool.submit_observed(seen.append, run_solver_observed, "spacecraft_gnc.service.transfer_request:solve_request",
                                      validate_request(BRYSON_HO))
        future.add_done_callback(lambda f: order.append(len(seen)))
        result = future.result(timeout=120)
    finally:
        pool.shutdown()
    assert result["success"] and order == [result["iterations"]]
    assert [p.iteration for p in seen] == list(range(1, result["iterations"] + 1))
