"""Margin on the Fig. 6 map (Thorne & Hall; canonical units, mdot = 0, A >= 0.01): the default solve from
the models takes at most 20 iterates on every point of the 20 x 20 grid and on 3,000 random points
(seeds 6-8, not used to set the guess rules), with no fallback; the paper's method alone stays what
``method="single"`` maps. Slow (a process pool; about half a minute on 2 cores)."""
from __future__ import annotations

import pytest

from orbit_transfer import sweeps
from spacecraft_gnc.cli.parallel import process_map

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def map_unordered():
    with process_map(None) as pool_map:
        yield pool_map


def test_fig6_grid_within_20_iterates(map_unordered):
    summary = sweeps.summarize(sweeps.run_sweep(sweeps.grid(20, 20), max_iterations=20, map_unordered=map_unordered))
    assert summary["attempted"] == 316
    assert summary["converged"] == 316, summary["failed"]
    assert summary["max_iterations"] <= 20 and summary["median_iterations"] <= 9
    print(f"\nFig. 6 grid: 316 / 316 within 20, median {summary['median_iterations']}, "
          f"worst {summary['worst']}")


@pytest.mark.parametrize("seed", [6, 7, 8])
def test_random_points_within_20_iterates(map_unordered, seed):
    rows = sweeps.run_sweep(sweeps.random_points(1000, seed=seed), max_iterations=20, map_unordered=map_unordered)
    summary = sweeps.summarize(rows)
    assert summary["converged"] == 1000, summary["failed"][:5]
    assert summary["max_iterations"] <= 20
    assert all(row["fallback"] is None for row in rows)
    print(f"\nseed {seed}: 1000 / 1000 within 20, median {summary['median_iterations']}, worst {summary['worst']}")


def test_the_papers_method_is_still_the_papers(map_unordered):
    """``method="single"``: single shooting from the paper's models with (18), unchanged (276 / 316 within 30)."""
    summary = sweeps.summarize(sweeps.run_sweep(sweeps.grid(20, 20), method="single", map_unordered=map_unordered))
    assert summary["converged"] == 276
