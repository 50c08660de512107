"""The whole 3D map with the direct method as the arbiter (``fallback="direct"``; canonical units mu = 1,
r0 = 1, m0 = 1, mdot = 0, A >= 0.01): the 8 x 8 (R, S) grid of Fig. 6's range at target inclinations
15-175 deg and the non-circular targets of sweeps.grid3d_noncircular, at both formulations, from the
costate models. Every point converges within its stated budget (iterates: 4 x 10 x max_iterations over
the homotopies, the walk between the formulations and the hand-over; IPOPT: a few thousand iterations;
wall: ``budget_s``); the optimal formulation's tf is at most the paper formulation's at every point
(the paper's transfer is feasible for the same target: a longer optimal answer would not be the
minimum); where the direct method ran, the optimal answer's tf equals the direct minimum to 1e-6.
The rows are computed here, nothing stored. A campaign (hours: GNC_CAMPAIGN=1 runs it; a process pool)."""
from __future__ import annotations

import pytest

from orbit_transfer import sweeps
from spacecraft_gnc.cli.parallel import process_map

pytestmark = [pytest.mark.slow, pytest.mark.campaign, pytest.mark.filterwarnings("ignore")]
pytest.importorskip("casadi")

INCLINATIONS = (15.0, 30.0, 60.0, 90.0, 120.0, 150.0, 175.0)
MAX_ITERATIONS = 60
ITERATE_BUDGET = 4 * 10 * MAX_ITERATIONS


def _key(row):
    return (row["radius"], row["s"], row["inclination_deg"], row["tangential_velocity"], row["radial_velocity"])


@pytest.fixture(scope="module")
def maps():
    """Both formulations of each point in one task (a direct minimum is then solved once for both)."""
    points = sweeps.grid3d(8, 8, INCLINATIONS) + sweeps.grid3d_noncircular(8)
    with process_map(None) as map_unordered:
        rows = sweeps.run_sweep(points, max_iterations=MAX_ITERATIONS, formulation="both", fallback="direct",
                                map_unordered=map_unordered)
    return {formulation: [r for r in rows if r["requested_formulation"] == formulation]
            for formulation in ("optimal", "paper")}


@pytest.mark.parametrize("formulation", ["optimal", "paper"])
def test_every_point_converges_within_its_budget(maps, formulation):
    rows = maps[formulation]
    summary = sweeps.summarize(rows)
    print(f"\n3D map ({formulation}, direct arbiter): {summary['converged']} / {summary['attempted']}; "
          + ", ".join(f"{i:g}: {v['converged']}/{v['attempted']}" for i, v in summary["by_inclination"].items())
          + f"; direct method's answers {sum(r.get('stage') == 'direct method' for r in rows)}")
    circular = [r for r in rows if not r["tangential_velocity"]]
    assert sum(r["status"] != "skipped" for r in circular) == 7 * 48
    assert summary["attempted"] > 7 * 48 + 100                  # and the non-circular targets
    assert summary["converged"] == summary["attempted"], summary["failed"]
    assert all(r["iterations"] <= ITERATE_BUDGET for r in rows if r["status"] != "skipped")


def test_optimal_never_longer_than_the_papers_transfer(maps):
    paper = {_key(r): r for r in maps["paper"]}
    pairs = [(r, paper[_key(r)]) for r in maps["optimal"] if r["status"] == "converged"
             and paper[_key(r)]["status"] == "converged"]
    assert len(pairs) == sum(r["status"] != "skipped" for r in maps["optimal"])
    longer = [(_key(o), o["tf"], p["tf"]) for o, p in pairs if o["tf"] > p["tf"] * (1.0 + 1e-9)]
    assert not longer


def test_where_the_direct_method_ran_it_agrees(maps):
    ran = [r for r in maps["optimal"] if r["direct_check"] is not None]
    print(f"\nthe direct method ran at {len(ran)} points of the optimal map")
    for row in ran:
        check = row["direct_check"]
        assert check["agreed"], row
        reference = check["tf_direct"] if check["from"] == "independent start" else check["tf_direct_local"]
        assert abs(row["tf"] - reference) <= 1e-6 * row["tf"], row
