"""A seeded set of 50 random 3D transfers (orbit_transfer.sweeps.random_problems3d, seed 7; no setting
of the indirect solver was chosen on it; its earlier misses, a mesh error of ~1e-5 in the direct
minimum, led to orbit_transfer.mesh_refinement, whose segment tolerance was checked on one of them,
R = 32.6 at 170 deg): raisings over the map's (R, S) range and lowerings, inclinations
to 175 deg at any node, half of the targets eccentric, some with mass flow (canonical units mu = 1,
r0 = 1, m0 = 1). Solved with the direct method as the arbiter and its check at every point
(``fallback="direct", certify=True``): at least 49 of 50 converge, and every converged answer is
certified, its tf equal to the direct method's minimum to 1e-6 (relative), re-simulated onto its
target, with k . L = 0. A campaign (about 1.6 h on 2 shared cores: GNC_CAMPAIGN=1 runs it; the direct check at 50 points, a process pool)."""
from __future__ import annotations

import pytest

from orbit_transfer import sweeps
from spacecraft_gnc.cli.parallel import process_map
from support.transfer_checks import assert_on_target

pytestmark = [pytest.mark.slow, pytest.mark.campaign, pytest.mark.filterwarnings("ignore")]
pytest.importorskip("casadi")

SEED = 7


def test_fifty_random_3d_problems_converge_and_are_certified():
    tasks = [{"fields": fields, "options": {"fallback": "direct", "certify": True}}
             for fields in sweeps.random_problems3d(50, SEED)]
    with process_map(None) as map_unordered:
        rows = list(map_unordered(sweeps.solve_problem, tasks))
    converged = [r for r in rows if r["status"] == "converged"]
    print(f"\n50 random 3D problems (seed {SEED}): {len(converged)} converged, "
          f"{sum(bool(r['direct_check'] and r['direct_check']['agreed']) for r in converged)} certified; "
          f"extremals {sorted({str(r['extremal']) for r in converged})}; worst "
          f"{max((r['seconds'] for r in rows), default=0):.1f} s")
    for r in rows:
        if r["status"] != "converged" or not (r["direct_check"] and r["direct_check"]["agreed"]):
            print("  not certified:", {k: r.get(k) for k in ("radius", "thrust", "inclination_deg", "status",
                                                            "message", "direct_check")})
    assert len(converged) >= 49
    for row in converged:
        check = row["direct_check"]
        assert check is not None and check["agreed"], row
        relative = check["relative_difference"] if check["from"] == "independent start" \
            else (row["tf"] - check["tf_direct_local"]) / check["tf_direct_local"]
        assert abs(relative) <= 1e-6, row
        assert abs(row["transversality"]["k_dot_L0"]) < 1e-8, row
        assert_on_target(row, row["costates"], row["tf"])
