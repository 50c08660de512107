"""The 3D map (canonical units, mdot = 0, A >= 0.01): the 8 x 8 (R, S) grid of Fig. 6's range at target
inclinations 15-120 deg, from the costate models alone (the homotopy in inclination), each within its
budget (max_iterations 60: 600 iterates). Measured (docs/orbit_transfer.md): optimal formulation
210 / 240, the paper's 177 / 240;
this test holds those floors and that every point, converged or not, is answered within the budget
(the answers themselves are checked against their targets in test/unit/orbit_transfer/test_homotopy.py).
Slow (a process pool, ~60 s a formulation on 2 cores)."""
from __future__ import annotations

import pytest

from orbit_transfer import sweeps
from spacecraft_gnc.cli.parallel import process_map

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("formulation, floor", [("optimal", 210), ("paper", 177)])
def test_3d_map_from_the_models(formulation, floor):
    points = sweeps.grid3d(8, 8, (15.0, 30.0, 60.0, 90.0, 120.0))
    with process_map(None) as map_unordered:
        rows = sweeps.run_sweep(points, max_iterations=60, formulation=formulation, map_unordered=map_unordered)
    summary = sweeps.summarize(rows)
    assert summary["attempted"] == 240
    assert summary["converged"] >= floor, summary["converged"]
    assert all(r["iterations"] <= 600 for r in rows if r["status"] in ("converged", "failed"))
    by_inclination = {}
    for r in rows:
        if r["status"] != "skipped":
            by_inclination.setdefault(r["inclination_deg"], []).append(r["status"] == "converged")
    print(f"\n3D map ({formulation}): {summary['converged']} / 240; by inclination "
          + ", ".join(f"{i:g}: {sum(v)}/{len(v)}" for i, v in sorted(by_inclination.items())))
    assert sum(by_inclination[15.0]) >= 46                       # near-coplanar: nearly everything
