"""Unit quaternions, scalar-last ``[x, y, z, w]`` (eq. 5), vectorized over leading dimensions.

Conventions (attitude paper, section II.C):
- ``q`` rotates body-frame vectors into the inertial frame: ``v_I = q (x) [v_B, 0] (x) q^+``.
- Hamilton product :func:`quat_multiply`; the error quaternion of eq. 8 is
  ``error_quaternion(q_bar, q) = quat_multiply(quat_conjugate(q_bar), q)``.
- Kinematics (eq. 10): ``q_dot = 1/2 Omega(w) q = 1/2 q (x) [w, 0]`` with body rates ``w``.
- ``q`` and ``-q`` are one attitude. The sign conventions live here and only here: :func:`quat_positive`
  (the hemisphere q_s >= 0), :func:`quat_align` (the hemisphere of a reference quaternion) and
  :func:`quat_continuous` (sign-continuous along a time axis).
"""
from __future__ import annotations

import numpy as np

IDENTITY = np.array([0.0, 0.0, 0.0, 1.0])          # q^I (eq. 7)


def _arr(a) -> np.ndarray:
    return np.asarray(a, dtype=float)


def quat_normalize(q) -> np.ndarray:
    q = _arr(q)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def quat_positive(q) -> np.ndarray:
    """The same attitude in the hemisphere q_s >= 0 (the shortest rotation from the identity)."""
    q = _arr(q)
    return np.where(q[..., 3:] < 0.0, -q, q)


def quat_align(q, q_ref) -> np.ndarray:
    """The same attitude(s) as ``q`` in the hemisphere of ``q_ref``: sign chosen so that q . q_ref >= 0."""
    q = _arr(q)
    return np.where(np.sum(q * _arr(q_ref), axis=-1, keepdims=True) < 0.0, -q, q)


def quat_conjugate(q) -> np.ndarray:
    """q^+ = [-q_v, q_s] (eq. 6)."""
    q = _arr(q)
    return np.concatenate([-q[..., :3], q[..., 3:]], axis=-1)


def quat_multiply(p, q) -> np.ndarray:
    """Hamilton product p (x) q, scalar-last."""
    p, q = np.broadcast_arrays(_arr(p), _arr(q))
    pv, ps = p[..., :3], p[..., 3:]
    qv, qs = q[..., :3], q[..., 3:]
    v = ps * qv + qs * pv + np.cross(pv, qv)
    s = ps * qs - np.sum(pv * qv, axis=-1, keepdims=True)
    return np.concatenate([v, s], axis=-1)


def error_quaternion(q_bar, q) -> np.ndarray:
    """q^e = q_bar^+ q (eq. 8)."""
    return quat_multiply(quat_conjugate(q_bar), q)


def error_matrix(q_bar) -> np.ndarray:
    """The 4x4 matrix of eq. 8: ``error_quaternion(q_bar, q) == error_matrix(q_bar) @ q`` (linear in q)."""
    b = _arr(q_bar)
    b1, b2, b3, b4 = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    rows = [[b4, b3, -b2, -b1],
            [-b3, b4, b1, -b2],
            [b2, -b1, b4, -b3],
            [b1, b2, b3, b4]]
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def axis_angle_to_quat(axis, angle) -> np.ndarray:
    """Euler axis (normalized here) and angle [rad] -> unit quaternion [sin(a/2) e, cos(a/2)]."""
    axis = _arr(axis)
    axis = axis / np.linalg.norm(axis, axis=-1, keepdims=True)
    half = 0.5 * _arr(angle)[..., None]
    return np.concatenate([np.sin(half) * axis, np.cos(half)], axis=-1)


def quat_to_axis_angle(q) -> tuple[np.ndarray, np.ndarray]:
    """Unit quaternion -> (unit axis, angle in [0, pi]) of the shortest rotation (q and -q are the same).

    For a (near-)identity rotation the axis is returned as +x."""
    q = quat_positive(quat_normalize(q))                 # shortest rotation: q_s >= 0
    s = np.linalg.norm(q[..., :3], axis=-1)
    angle = 2.0 * np.arctan2(s, q[..., 3])
    safe = s > 1e-12
    axis = np.where(safe[..., None], q[..., :3] / np.where(safe, s, 1.0)[..., None],
                    np.array([1.0, 0.0, 0.0]))
    return axis, angle


def quat_log(q) -> np.ndarray:
    """Axis-angle vector phi = angle * axis of the shortest rotation (|phi| <= pi)."""
    q = quat_positive(quat_normalize(q))
    s = np.linalg.norm(q[..., :3], axis=-1, keepdims=True)
    angle = 2.0 * np.arctan2(s, q[..., 3:])
    # angle / s -> 2 as s -> 0 (series of 2*atan2(s, c)/s)
    scale = np.where(s > 1e-12, angle / np.where(s > 1e-12, s, 1.0), 2.0 / np.maximum(q[..., 3:], 1e-300))
    return scale * q[..., :3]


def quat_exp(phi) -> np.ndarray:
    """Inverse of :func:`quat_log`: axis-angle vector -> unit quaternion."""
    phi = _arr(phi)
    angle = np.linalg.norm(phi, axis=-1, keepdims=True)
    half = 0.5 * angle
    sinc = np.where(angle > 1e-12, np.sin(half) / np.where(angle > 1e-12, angle, 1.0), 0.5)
    return np.concatenate([sinc * phi, np.cos(half)], axis=-1)


def slerp(q0, q1, s) -> np.ndarray:
    """Spherical linear interpolation from q0 (s=0) to q1 (s=1) along the shortest arc.

    ``s`` may be an array; the result has shape ``s.shape + (4,)`` for single quaternions q0, q1."""
    q0, q1 = quat_normalize(q0), quat_normalize(q1)
    s = _arr(s)
    q1 = quat_align(q1, q0)                              # shortest arc
    phi = quat_log(quat_multiply(quat_conjugate(q0), q1))
    return quat_multiply(q0, quat_exp(s[..., None] * phi))


def skew(w) -> np.ndarray:
    """w^x of eq. 4: skew(a) @ b == cross(a, b)."""
    w = _arr(w)
    S = np.zeros(w.shape[:-1] + (3, 3))
    S[..., 0, 1], S[..., 0, 2] = -w[..., 2], w[..., 1]
    S[..., 1, 0], S[..., 1, 2] = w[..., 2], -w[..., 0]
    S[..., 2, 0], S[..., 2, 1] = -w[..., 1], w[..., 0]
    return S


def Omega(w) -> np.ndarray:
    """Omega of eq. 4, so that q_dot = 1/2 Omega(w) q (eq. 10)."""
    w = _arr(w)
    z = np.zeros(w.shape[:-1])
    wx, wy, wz = w[..., 0], w[..., 1], w[..., 2]
    return np.stack([np.stack([z, wz, -wy, wx], -1),
                     np.stack([-wz, z, wx, wy], -1),
                     np.stack([wy, -wx, z, wz], -1),
                     np.stack([-wx, -wy, -wz, z], -1)], axis=-2)


def Xi(q) -> np.ndarray:
    """4x3 matrix with q_dot = 1/2 Xi(q) w (the rate Jacobian of eq. 10)."""
    q = _arr(q)
    qv, qs = q[..., :3], q[..., 3]
    top = qs[..., None, None] * np.eye(3) + skew(qv)
    return np.concatenate([top, -qv[..., None, :]], axis=-2)


def quat_to_dcm(q) -> np.ndarray:
    """Rotation matrix R(q) with v_I = R v_B (body to inertial)."""
    q = quat_normalize(q)
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1)], axis=-2)


def rotate(q, v) -> np.ndarray:
    """Body vector v -> inertial: R(q) v."""
    return np.einsum("...ij,...j->...i", quat_to_dcm(q), _arr(v))


def quat_angle(q_bar, q) -> np.ndarray:
    """Rotation angle [rad] between two attitudes (0..pi), sign-insensitive."""
    qe = error_quaternion(q_bar, q)
    return 2.0 * np.arctan2(np.linalg.norm(qe[..., :3], axis=-1), np.abs(qe[..., 3]))


def dcm_to_quat(R) -> np.ndarray:
    """Rotation matrices (..., 3, 3) (body -> inertial, columns = body axes in ECI) -> unit quaternions,
    scalar-last, the inverse of :func:`quat_to_dcm` (Shepperd's method), in the hemisphere q_s >= 0."""
    R = np.asarray(R, dtype=float)
    tr = np.trace(R, axis1=-2, axis2=-1)
    d = np.stack([R[..., 0, 0], R[..., 1, 1], R[..., 2, 2], tr], axis=-1)
    which = np.argmax(d, axis=-1)
    q = np.empty(R.shape[:-2] + (4,))
    # four candidate formulas; pick the numerically largest pivot per matrix
    cands = []
    s = np.sqrt(np.maximum(1.0 + 2.0 * R[..., 0, 0] - tr, 1e-300)) * 2.0      # 4 x
    cands.append(np.stack([s / 4, (R[..., 0, 1] + R[..., 1, 0]) / s, (R[..., 0, 2] + R[..., 2, 0]) / s,
                           (R[..., 2, 1] - R[..., 1, 2]) / s], -1))
    s = np.sqrt(np.maximum(1.0 + 2.0 * R[..., 1, 1] - tr, 1e-300)) * 2.0      # 4 y
    cands.append(np.stack([(R[..., 0, 1] + R[..., 1, 0]) / s, s / 4, (R[..., 1, 2] + R[..., 2, 1]) / s,
                           (R[..., 0, 2] - R[..., 2, 0]) / s], -1))
    s = np.sqrt(np.maximum(1.0 + 2.0 * R[..., 2, 2] - tr, 1e-300)) * 2.0      # 4 z
    cands.append(np.stack([(R[..., 0, 2] + R[..., 2, 0]) / s, (R[..., 1, 2] + R[..., 2, 1]) / s, s / 4,
                           (R[..., 1, 0] - R[..., 0, 1]) / s], -1))
    s = np.sqrt(np.maximum(1.0 + tr, 1e-300)) * 2.0                            # 4 w
    cands.append(np.stack([(R[..., 2, 1] - R[..., 1, 2]) / s, (R[..., 0, 2] - R[..., 2, 0]) / s,
                           (R[..., 1, 0] - R[..., 0, 1]) / s, s / 4], -1))
    cands = np.stack(cands, axis=-2)                                           # (..., 4 formulas, 4)
    q = np.take_along_axis(cands, which[..., None, None], axis=-2)[..., 0, :]
    return quat_positive(quat_normalize(q))


def quat_continuous(q, axis: int = -2) -> np.ndarray:
    """Flip signs along ``axis`` (a time axis) so consecutive quaternions have a non-negative dot product."""
    q = np.moveaxis(np.array(q, dtype=float), axis, 0)
    for k in range(1, len(q)):
        q[k] = quat_align(q[k], q[k - 1])
    return np.moveaxis(q, 0, axis)
