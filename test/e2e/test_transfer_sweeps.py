"""The slow orbit-transfer checks (minutes; GNC_SLOW=0 leaves them out): the Fig. 6 iteration map over
the 20 x 20 (R, S) grid in a process pool, and the R = 100 thrust continuation (canonical units)."""
from __future__ import annotations

import pytest

from orbit_transfer import TransferRequest, solve_transfer, sweeps
from spacecraft_gnc.cli.parallel import process_map


@pytest.mark.slow
def test_fig6_iteration_map_20x20():
    """Fig. 6 over a 20 x 20 (R, S) grid from the models, no fallbacks, each run capped at 30 iterates.
    Measured: the default (multiple shooting) 316 / 316 attempted (84 with A < 0.01 skipped), median 8,
    worst 26; the paper's single shooting 276 / 316 (87.3 %), worst 27."""
    grid = sweeps.grid(20, 20)
    with process_map(None) as map_unordered:
        summary = sweeps.summarize(sweeps.run_sweep(grid, map_unordered=map_unordered))
        paper = sweeps.summarize(sweeps.run_sweep(grid, method="single", map_unordered=map_unordered))
    assert summary["attempted"] == 316
    assert summary["fraction_converged"] == 1.0, summary["failed"]
    assert summary["max_iterations"] <= 30
    assert 0.85 <= paper["fraction_converged"] < 1.0, paper
    assert paper["max_iterations"] <= 30


@pytest.mark.slow
def test_thrust_continuation_fallback_far_low_thrust():
    """R = 100, A = 0.01: eq. (17) says tf = 90, the answer is ~239; plain (18) needs ~160 iterates. The
    thrust continuation takes ~2,100 iterates: beyond the default budget (10 x max_iterations), so the
    budget is given."""
    sol = solve_transfer(TransferRequest(radius=100.0, thrust=0.01, mdot=0.0, max_iterations=30, spiral_tf="paper",
                                         method="single", budget=5000))
    assert sol.converged and sol.fallback == "thrust-continuation"
    assert sol.tf > 2 * 90.0
    assert sol.tf == pytest.approx(239.4958, abs=1e-3)
