"""The direct method's mesh refinement (orbit_transfer.mesh_refinement), canonical units mu = 1, r0 = 1,
m0 = 1: the segment error estimate against the indirect extremal (integrated independently here with
LSODA), the splitting rule, and the re-sampling onto a new mesh."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from orbit_transfer import TransferRequest, dynamics, mesh_refinement, problems, solve_transfer
from orbit_transfer.direct import DirectSolution, Mesh
from orbit_transfer.dynamics import Thrust

pytest.importorskip("casadi")

TABLE3_45 = dict(radius=5.0, thrust=0.1, mdot=-0.05, inclination_deg=45.0)


@pytest.fixture(scope="module")
def extremal_on_mesh():
    """The indirect extremal's states and thrust directions (along lambda_v) at the nodes of a uniform
    mesh of 24 segments of degree 6, as a DirectSolution."""
    sol = solve_transfer(TransferRequest(**TABLE3_45))
    mesh = Mesh(np.linspace(0.0, 1.0, 25), 6)
    tau = mesh.points()
    thrust = Thrust(TABLE3_45["thrust"], TABLE3_45["mdot"])
    z0 = [1, 0, 0, 0, 1, 0] + [sol.costates[name] for name in problems.CARTESIAN_COSTATE_NAMES]
    out = solve_ivp(lambda t, z: dynamics.cartesian_rhs(z, thrust.acceleration(t)), (0.0, sol.tf), z0,
                    method="LSODA", rtol=1e-12, atol=1e-12, t_eval=tau * sol.tf)
    u = out.y[9:12] / np.linalg.norm(out.y[9:12], axis=0)
    return DirectSolution(True, "extremal", sol.tf, tau, out.y[0:6], u, out.y[6:12], 0, 0.0, mesh, "3d")


def test_the_extremal_has_small_segment_errors(extremal_on_mesh):
    errors = mesh_refinement.segment_errors(extremal_on_mesh, TABLE3_45["thrust"], TABLE3_45["mdot"])
    assert errors.shape == (24,)
    assert errors.max() < 1e-8


def test_a_wrong_segment_shows_in_its_own_error_only(extremal_on_mesh):
    """The thrust turned by 0.1 rad over segment 10: its integrated end state is off, the others not."""
    d = extremal_on_mesh.mesh.degree
    u = extremal_on_mesh.u.copy()
    block = u[:, 1 + 10 * d:1 + 11 * d]
    c, s = math.cos(0.1), math.sin(0.1)
    u[:, 1 + 10 * d:1 + 11 * d] = np.vstack([c * block[0] - s * block[1], s * block[0] + c * block[1], block[2]])
    wrong = DirectSolution(**{**extremal_on_mesh.__dict__, "u": u})
    errors = mesh_refinement.segment_errors(wrong, TABLE3_45["thrust"], TABLE3_45["mdot"])
    assert errors[10] > 1e-5
    assert np.delete(errors, 10).max() < 1e-8


def test_split_cuts_only_the_segments_above_the_tolerance():
    mesh = Mesh(np.array([0.0, 0.25, 0.5, 1.0]), 6)
    finer = mesh_refinement.split(mesh, np.array([1e-12, 1e-7, 1.0]), tol=1e-8)
    # 1e-7 / 1e-8 -> 2 pieces (at least 2); 1e8 -> (1e8)^(1/6) = 21.5 pieces, capped at MAX_SPLIT
    expected = np.r_[0.0, 0.25, 0.375, 0.5, np.linspace(0.5, 1.0, mesh_refinement.MAX_SPLIT + 1)[1:]]
    assert finer.breaks == pytest.approx(expected)
    assert finer.degree == 6
    same = mesh_refinement.split(mesh, np.zeros(3), tol=1e-8)
    assert same.breaks == pytest.approx(mesh.breaks)


def test_the_solution_on_a_new_mesh_is_the_same_trajectory(extremal_on_mesh):
    """Sampled on the split mesh, the old nodes keep their states and the Radau points' thrust directions
    are unit vectors within the interpolation error of the old ones."""
    mesh = mesh_refinement.split(extremal_on_mesh.mesh, np.r_[np.zeros(12), np.ones(12)], tol=0.5)
    guess = mesh_refinement.on_mesh(extremal_on_mesh, mesh)
    assert guess.tf == extremal_on_mesh.tf
    old = {round(float(t), 12): k for k, t in enumerate(extremal_on_mesh.t)}
    hits = [(k, old[round(float(t), 12)]) for k, t in enumerate(guess.t) if round(float(t), 12) in old]
    assert len(hits) >= 12 * 6 + 1
    new, was = np.array(hits).T
    assert guess.x[:, new] == pytest.approx(extremal_on_mesh.x[:, was], abs=1e-12)
    assert np.linalg.norm(guess.u, axis=0) == pytest.approx(1.0)
    assert np.abs(guess.u[:, new[1:]] - extremal_on_mesh.u[:, was[1:]]).max() < 1e-12
