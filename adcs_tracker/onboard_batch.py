"""B closed loops with the onboard estimation chain stepped as one numpy batch (ROS-free).

The batch counterpart of ``simulate.simulate(gains, sensors=..., feedback=...)``: the runs share the
reference, the gains (``batch.LoopTables``) and the sensor suite, and differ by their plants
(``batch.PlantBatch``: inertia, rotor axes, torque scales, constant torques) and their seeds (the sensors'
and the filter's noise). Per control step: the tracker answers the estimate x_hat (or the truth),
u = sat(u_ff_k - K_k dx), held ``command_delay`` (0 or 1) steps and driven through the motors
(``dispersions.actuate``: quantization ``torque_lsb``, the plants' torque scales), and for every gyro
tick of the step the plant's saturation and momentum cut
(``plant.limit_torque``) and RK4 (``adcs_planner.propagate.rk4``, the plant's substeps) on
``PlantBatch.rhs``, then ``onboard.Onboard.step``. Run b equals the serial loop with seed b and the
same plant (test_onboard_batch), only faster: the 50-run consistency campaign of docs/onboard.md.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adcs_planner.propagate import DEFAULT_MAX_SUBSTEP, n_substeps, rk4
from adcs_planner.quaternion import quat_normalize
from adcs_planner.state import MOMENTUM, QUAT, RATE

from .batch import LoopTables, PlantBatch
from .dispersions import actuate
from .error_model import error_state, quaternion_error_norm
from .onboard import FEEDBACK, EstimationLog, Onboard, whole_ticks
from .plant import limit_torque
from .sensors import SensorSuite


@dataclass
class OnboardBatchResult:
    """Per run what ``batch.loop_metrics`` reads of a ``batch.BatchResult``, plus the estimation."""
    q_e: np.ndarray               # (B, N+1) ||q_bar^+ q - q_I|| of the true attitude (eq. 72's summand)
    w_e: np.ndarray               # (B, N+1) ||w - w_bar|| [rad/s]
    x: np.ndarray | None          # (B, N+1, 11) true states when recorded
    x_hat: np.ndarray | None      # (B, N+1, 11) estimates when recorded
    estimation: EstimationLog
    peak_torque: np.ndarray       # (B,) max |applied rotor torque| [N m]
    saturated_time: np.ndarray    # (B,) time with a command at u_max [s]
    peak_momentum: np.ndarray     # (B,) max |r_i| [N m s]


def simulate_onboard_batch(tables: LoopTables, plants: PlantBatch, x0, suite: SensorSuite, seeds,
                           feedback: str = "estimate", max_substep: float = DEFAULT_MAX_SUBSTEP,
                           momentum_limit: bool = True, record: bool = False,
                           log_covariance: bool = False, filter_gyro=None, filter_star_tracker=None,
                           torque_lsb: float = 0.0, command_delay: int = 0) -> OnboardBatchResult:
    """The closed loops of B runs with estimation (module docstring); ``seeds`` (B,), x0 (B, 11);
    ``filter_gyro``, ``filter_star_tracker`` as :class:`onboard.Onboard`."""
    if feedback not in FEEDBACK:
        raise ValueError(f"feedback: expected one of {FEEDBACK}, got {feedback!r}")
    X = np.array(x0, dtype=float)
    B, N = X.shape[0], tables.N
    tick = suite.gyro.period
    ticks = [whole_ticks(float(dt), tick, "control step (gyro.sample_rate_hz)") for dt in tables.dt_steps]
    chain = Onboard(suite, seeds, X, t0=float(tables.t[0]), log_covariance=log_covariance, filter_gyro=filter_gyro,
                    filter_star_tracker=filter_star_tracker)
    qe, we = np.empty((B, N + 1)), np.empty((B, N + 1))
    peak_u, sat_t, peak_r = np.zeros(B), np.zeros(B), np.abs(X[:, MOMENTUM]).max(axis=1)
    held = None
    Xs = np.empty((B, N + 1, 11)) if record else None
    Xh = np.empty((B, N + 1, 11)) if record else None
    n_sub = n_substeps(tick, max_substep)
    t = float(tables.t[0])
    for k in range(N + 1):
        qe[:, k] = quaternion_error_norm(tables.x_ref[k, QUAT], X[:, QUAT])
        we[:, k] = np.linalg.norm(X[:, RATE] - tables.x_ref[k, RATE], axis=1)
        y = chain.estimate()
        if record:
            Xs[:, k], Xh[:, k] = X, y
        if k == N:
            break
        dx = error_state(y if feedback == "estimate" else X, tables.x_ref[k])
        c = np.clip(tables.u_ff[k] - dx @ tables.K[k].T, -tables.u_max, tables.u_max)
        if command_delay:
            c, held = (c if held is None else held), c
        sat_t += float(tables.dt_steps[k]) * np.any(np.abs(c) >= tables.u_max, axis=1)
        u = actuate(c, plants.torque_scale, torque_lsb)
        for _ in range(ticks[k]):
            ua = limit_torque(u, X[:, MOMENTUM], plants.limits, tick, momentum_limit)
            X = rk4(plants.rhs(ua), t, X, tick / n_sub, n_sub)
            X[:, QUAT] = quat_normalize(X[:, QUAT])
            t += tick
            chain.step(X)
            np.maximum(peak_u, np.abs(ua).max(axis=1), out=peak_u)
            np.maximum(peak_r, np.abs(X[:, MOMENTUM]).max(axis=1), out=peak_r)
    return OnboardBatchResult(q_e=qe, w_e=we, x=Xs, x_hat=Xh, estimation=chain.log(), peak_torque=peak_u,
                              saturated_time=sat_t, peak_momentum=peak_r)
