"""The gyrostat state layout, defined once (attitude paper, eqs. 1-2).

``x`` (..., 11) = [q (4): attitude quaternion, scalar-last (x, y, z, w), body -> ECI (eq. 5);
                   w (3): body rates in the body frame [rad/s];
                   r (4): rotor momenta [N m s]]
``u`` (..., 4) = rotor torques [N m] (eq. 2).

Everything that reads or builds a state goes through the names below (``x[..., QUAT]``, not
``x[..., 0:4]``), so planner, tracker, plant, conversions and tests share one layout.
"""
from __future__ import annotations

import numpy as np

N_QUAT, N_RATE, N_MOMENTUM = 4, 3, 4
NX = N_QUAT + N_RATE + N_MOMENTUM      # 11 (eq. 1)
NU = 4                                 # one torque per rotor (eq. 2)

QUAT = slice(0, N_QUAT)                              # q, scalar-last
RATE = slice(N_QUAT, N_QUAT + N_RATE)                # w [rad/s]
MOMENTUM = slice(N_QUAT + N_RATE, NX)                # r [N m s]
QUAT_SCALAR = N_QUAT - 1                             # index of q_s (the w component)

IDENTITY_QUAT = (0.0, 0.0, 0.0, 1.0)


def make_state(q=IDENTITY_QUAT, w=None, r=None) -> np.ndarray:
    """A state (..., 11) from its parts, broadcasting over leading dimensions; w and r default to zero."""
    q = np.asarray(q, dtype=float)
    w = np.zeros(N_RATE) if w is None else np.asarray(w, dtype=float)
    r = np.zeros(N_MOMENTUM) if r is None else np.asarray(r, dtype=float)
    lead = np.broadcast_shapes(q.shape[:-1], w.shape[:-1], r.shape[:-1])
    return np.concatenate([np.broadcast_to(q, lead + (N_QUAT,)), np.broadcast_to(w, lead + (N_RATE,)),
                           np.broadcast_to(r, lead + (N_MOMENTUM,))], axis=-1)


def as_state(x, name: str = "x") -> np.ndarray:
    """``x`` as one float state (11,), or a ValueError naming ``name`` and the shape it had."""
    x = np.asarray(x, dtype=float)
    if x.size != NX:
        raise ValueError(f"{name}: expected {NX} values [q(4), w(3), r(4)], got shape {x.shape}")
    return x.reshape(NX).copy()
