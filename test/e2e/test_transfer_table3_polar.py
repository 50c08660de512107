"""Thorne & Hall's Table 3 polar ellipse (i = 90 deg, v_t = 0.4; canonical units) reached without the
paper's 45-deg start and by the paper's own single shooting: continuation-heavy solves of 4-5 s each,
kept out of the unit layer (slow; GNC_SLOW=0 leaves them out; with the compiled shots and the homotopy
they take well under a second now). The 45-deg start itself and the polar
ellipse from it are checked in test/unit/orbit_transfer/test_orbit_transfer.py."""
from __future__ import annotations

import pytest

from orbit_transfer import TransferRequest, solve_transfer

TABLE3 = dict(radius=5.0, thrust=0.1, mdot=-0.05)
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def table3_paper_45():
    return solve_transfer(TransferRequest(**TABLE3, inclination_deg=45.0, formulation="paper"))


def test_table3_polar_elliptical_from_the_models(table3_paper_45):
    """No prior solution: the homotopy in inclination inside the one solve (orbit_transfer.homotopy;
    it took 97 iterates of fallbacks and continuation before) reaches the transfer the paper reached
    from its 45 deg solution."""
    sol = solve_transfer(TransferRequest(**TABLE3, inclination_deg=90.0, tangential_velocity=0.4,
                                         formulation="paper"))
    from_45 = solve_transfer(TransferRequest(**TABLE3, inclination_deg=90.0, tangential_velocity=0.4,
                                             formulation="paper", initial_guess=table3_paper_45))
    assert sol.converged and sol.fallback is None and sol.iterations <= 30
    assert sol.tf == pytest.approx(from_45.tf, abs=1e-8)


def test_table3_polar_elliptical_by_the_papers_single_shooting(table3_paper_45):
    """The paper's method from the same start gets there too (h form stalls, radius form finishes)."""
    sol = solve_transfer(TransferRequest(**TABLE3, inclination_deg=90.0, tangential_velocity=0.4,
                                         formulation="paper", initial_guess=table3_paper_45, method="single"))
    multiple = solve_transfer(TransferRequest(**TABLE3, inclination_deg=90.0, tangential_velocity=0.4,
                                              formulation="paper", initial_guess=table3_paper_45))
    assert sol.converged and sol.method == "single" and sol.iterations > 18
    assert sol.tf == pytest.approx(multiple.tf, abs=1e-9)
    for name in ("lambda_y", "lambda_z", "lambda_ydot", "lambda_zdot"):
        assert sol.costates[name] == pytest.approx(multiple.costates[name], abs=1e-8)
