import numpy as np
import pytest

from adcs_planner.quaternion import (IDENTITY, Omega, Xi, axis_angle_to_quat, error_matrix, error_quaternion,
                                     quat_angle, quat_conjugate, quat_exp, quat_log, quat_multiply,
                                     quat_normalize, quat_to_axis_angle, quat_to_dcm, rotate, skew, slerp)

rng = np.random.default_rng(1)


def rand_q(n):
    return quat_normalize(rng.normal(size=(n, 4)))


def test_error_quaternion_matches_eq8_matrix():
    qb, q = rand_q(20), rand_q(20)
    np.testing.assert_allclose(error_quaternion(qb, q), np.einsum("nij,nj->ni", error_matrix(qb), q), atol=1e-15)
    np.testing.assert_allclose(error_quaternion(q, q), np.tile(IDENTITY, (20, 1)), atol=1e-15)


def test_hamilton_product_rotation_composition():
    p, q = rand_q(10), rand_q(10)
    np.testing.assert_allclose(quat_to_dcm(quat_multiply(p, q)), quat_to_dcm(p) @ quat_to_dcm(q), atol=1e-12)
    np.testing.assert_allclose(quat_multiply(p, quat_conjugate(p)), np.tile(IDENTITY, (10, 1)), atol=1e-15)
    # 90 deg about z takes body x to inertial y
    np.testing.assert_allclose(rotate(axis_angle_to_quat([0, 0, 1], np.pi / 2), [1, 0, 0]), [0, 1, 0], atol=1e-15)


def test_kinematics_omega_forms_agree():
    q, w = rand_q(7), rng.normal(size=(7, 3))
    wq = np.concatenate([w, np.zeros((7, 1))], axis=1)
    a = 0.5 * np.einsum("nij,nj->ni", Omega(w), q)                     # eq. 10
    np.testing.assert_allclose(a, 0.5 * quat_multiply(q, wq), atol=1e-15)
    np.testing.assert_allclose(a, 0.5 * np.einsum("nij,nj->ni", Xi(q), w), atol=1e-15)
    np.testing.assert_allclose(np.einsum("nij,nj->ni", skew(w), q[:, :3]), np.cross(w, q[:, :3]), atol=1e-15)


def test_axis_angle_roundtrip_and_log():
    axis = rng.normal(size=(30, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    angle = rng.uniform(0.0, np.pi, 30)
    q = axis_angle_to_quat(axis, angle)
    a2, th2 = quat_to_axis_angle(q)
    np.testing.assert_allclose(th2, angle, atol=1e-12)
    np.testing.assert_allclose(a2, axis, atol=1e-9)
    np.testing.assert_allclose(quat_log(q), axis * angle[:, None], atol=1e-12)
    np.testing.assert_allclose(quat_log(-q), axis * angle[:, None], atol=1e-12)   # sign-insensitive
    np.testing.assert_allclose(quat_exp(quat_log(q)), q, atol=1e-12)
    np.testing.assert_allclose(quat_log(IDENTITY), 0.0, atol=1e-15)


def test_slerp_endpoints_and_constant_rate():
    q0, q1 = axis_angle_to_quat([1, 2, 3], 0.3), axis_angle_to_quat([-1, 0, 2], 2.5)
    s = np.linspace(0, 1, 11)
    qs = slerp(q0, q1, s)
    np.testing.assert_allclose(qs[0], q0, atol=1e-14)
    assert quat_angle(qs[-1], q1) < 1e-12
    steps = quat_angle(qs[:-1], qs[1:])
    np.testing.assert_allclose(steps, steps[0], atol=1e-12)
    np.testing.assert_allclose(steps.sum(), quat_angle(q0, q1), atol=1e-12)
    assert steps[0] > 0.0


from hypothesis import given, settings, strategies as st

_unit = st.tuples(*[st.floats(-1, 1, allow_nan=False)] * 4).filter(lambda v: np.linalg.norm(v) > 1e-3)


@settings(max_examples=200, deadline=None)
@given(_unit, _unit, st.floats(0.0, 1.0))
def test_properties_random_quaternions(a, b, s):
    p, q = quat_normalize(np.array(a)), quat_normalize(np.array(b))
    # eq. 8 error is the relative rotation: p (x) e = q, and it is sign-insensitive in angle
    e = error_quaternion(p, q)
    np.testing.assert_allclose(quat_multiply(p, e), q, atol=1e-12)
    assert abs(quat_angle(p, q) - quat_angle(p, -q)) < 1e-9
    # log/exp round trip with |phi| <= pi
    phi = quat_log(q)
    assert np.linalg.norm(phi) <= np.pi + 1e-12
    assert quat_angle(quat_exp(phi), q) < 1e-9
    # slerp stays on the unit sphere and on the geodesic: angle(p, slerp) = s * angle(p, q)
    m = slerp(p, q, s)
    assert abs(np.linalg.norm(m) - 1.0) < 1e-12
    assert abs(quat_angle(p, m) - s * quat_angle(p, q)) < 1e-7
