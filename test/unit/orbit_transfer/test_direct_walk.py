"""The direct method's walks and meshes (orbit_transfer.direct_walk), canonical units mu = 1, r0 = 1, m0 = 1:
mesh refinement until tf settles, against the indirect extremal (multiple shooting, an independent
computation of the same minimum)."""
from __future__ import annotations

import math
import time

import pytest

from orbit_transfer import TransferRequest, direct_guess, direct_walk, mesh_refinement, solve_transfer

pytest.importorskip("casadi")

TABLE3_45 = dict(radius=5.0, thrust=0.1, mdot=-0.05, inclination_deg=45.0)


def test_resolve_refines_the_mesh_until_tf_settles():
    """From a coarse direct minimum (8 segments of degree 4, tf off the extremal's), the refinement
    where the segments' error is large brings tf to the indirect extremal's within 1e-7, every segment
    within the tolerance or tf settled, and the reported error estimate bounds what is left (down to the
    NLP's tolerance)."""
    req = TransferRequest(**TABLE3_45)
    indirect = solve_transfer(req).tf
    coarse = direct_guess.solve_direct(req, direct_guess.naive_guess(req, 12.6), min_segments=8, per_rev=4, degree=4)
    assert coarse.success and abs(coarse.tf - indirect) > 1e-7 * indirect      # coarse: visibly off
    fine, error = direct_walk.resolve(req, coarse, 20.0, time.monotonic() + 600.0)
    assert fine.success and fine.mesh.segments > coarse.mesh.segments and fine.mesh.degree == coarse.mesh.degree
    assert abs(fine.tf - indirect) <= 1e-7 * indirect
    errors = mesh_refinement.segment_errors(fine, req.thrust, req.mdot)
    assert errors.max() <= mesh_refinement.SEGMENT_TOL or error <= mesh_refinement.SETTLED
    # the estimate is not optimistic, down to the NLP's own floor (constraint violation ~1e-8)
    assert abs(fine.tf - indirect) / indirect <= max(error, 1e-8)


def test_resolve_stops_at_the_deadline():
    req = TransferRequest(**TABLE3_45)
    coarse = direct_guess.solve_direct(req, direct_guess.naive_guess(req, 12.6), min_segments=8, per_rev=4, degree=4)
    same, error = direct_walk.resolve(req, coarse, 20.0, time.monotonic() - 1.0)
    assert same is coarse and math.isnan(error)
