"""A three-axis rate-integrating gyro, the Farrenkopf model, for B runs at once (ROS-free).

Continuous model (Farrenkopf 1978; Markley & Crassidis 2014, sec. 4.7; Crassidis & Junkins 2012, sec. 7.2):

    w_meas = (I + E) w + beta + eta_v,      beta_dot = eta_u,

eta_v, eta_u white with spectral densities sigma_v^2 (ARW) and sigma_u^2 (RRW). E holds the per-axis
scale-factor errors on its diagonal and the misalignment / non-orthogonality angles off it, drawn once per
run, as is the turn-on bias beta_0. Each sample is the mean rate over one period dt (what a
rate-integrating gyro delivers: its angle increment / dt), simulated exactly in discrete time
(Markley & Crassidis 2014, sec. 4.7, the discrete simulation of the model):

    beta_{k+1} = beta_k + sigma_u sqrt(dt) N_u
    w_meas_{k+1} = (I + E) w_mean_{k+1} + (beta_{k+1} + beta_k) / 2 + sqrt(sigma_v^2 / dt + sigma_u^2 dt / 12) N_v

whose overlapping Allan variance is sigma_v^2 / tau + sigma_u^2 tau / 3 at tau = m dt
(:mod:`.allan`; tested). ``w_mean`` is the true mean body rate over the period (``mean_rate``).

``spec.arw`` and ``spec.rrw`` may also be arrays (B,), one value per run: the Monte Carlo's dispersed
units (``adcs_tracker.onboard_campaign``).
"""
from __future__ import annotations

import numpy as np

from adcs_planner.quaternion import error_quaternion, quat_log

from .config import GyroSpec
from .streams import GYRO, generators, standard_normal

_OFF_DIAGONAL = ((0, 1), (0, 2), (1, 0), (1, 2), (2, 0), (2, 1))


def mean_rate(q0, q1, dt: float) -> np.ndarray:
    """The mean body rate (..., 3) [rad/s] that turns q0 into q1 in dt (constant rate: q1 = q0 (x) exp(w dt))."""
    return quat_log(error_quaternion(q0, q1)) / dt


def _per_run(v):
    """A scalar as is, a per-run array (B,) as (B, 1, 1) against (B, n, 3) samples."""
    v = np.asarray(v, dtype=float)
    return v if v.ndim == 0 else v[:, None, None]


class RateGyro:
    """B gyros (one per run seed); ``measure`` gives the next sample of each, ``measure_block`` the next n."""

    def __init__(self, spec: GyroSpec, seeds, stream: int = GYRO):
        self.spec = spec
        self.dt = spec.period
        self.rngs = generators(seeds, stream)
        unit = standard_normal(self.rngs, (12,))                     # per-unit errors, drawn first
        self.bias = spec.initial_bias * unit[:, 0:3]                  # beta_0 (B, 3) [rad/s]
        B = len(self.rngs)
        E = np.zeros((B, 3, 3))
        E[:, [0, 1, 2], [0, 1, 2]] = spec.scale_factor * unit[:, 3:6]
        for n, (i, j) in enumerate(_OFF_DIAGONAL):
            E[:, i, j] = spec.misalignment * unit[:, 6 + n]
        self.errors = E                                               # E (B, 3, 3)
        self.gain = np.eye(3) + E                                     # I + E

    @property
    def B(self) -> int:
        return len(self.rngs)

    @property
    def white_sigma(self):
        """The per-sample white-noise sigma sqrt(sigma_v^2 / dt + sigma_u^2 dt / 12) [rad/s] (a float, or
        (B,) for per-run noise parameters)."""
        s = self.spec
        w = np.sqrt(np.asarray(s.arw) ** 2 / self.dt + np.asarray(s.rrw) ** 2 * self.dt / 12.0)
        return float(w) if w.ndim == 0 else w

    def measure_block(self, w_mean) -> np.ndarray:
        """The next n samples (B, n, 3) [rad/s] for the true mean rates w_mean (B, n, 3) of their periods;
        the bias advances n periods. Drawing n at once gives the numbers of n single draws."""
        w_mean = np.asarray(w_mean, dtype=float)
        if w_mean.ndim != 3 or w_mean.shape[0] != self.B or w_mean.shape[2] != 3:
            raise ValueError(f"gyro: w_mean must be (B={self.B}, n, 3), got {w_mean.shape}")
        n = w_mean.shape[1]
        z = standard_normal(self.rngs, (n, 2, 3))                    # per period: N_u, then N_v
        steps = _per_run(self.spec.rrw) * np.sqrt(self.dt) * z[:, :, 0]
        path = self.bias[:, None, :] + np.cumsum(steps, axis=1)      # beta_{k+1}
        before = np.concatenate([self.bias[:, None, :], path[:, :-1]], axis=1)   # beta_k
        out = (np.einsum("bij,bnj->bni", self.gain, w_mean) + 0.5 * (path + before)
               + _per_run(self.white_sigma) * z[:, :, 1])
        self.bias = path[:, -1].copy()
        return out

    def measure(self, w_mean) -> np.ndarray:
        """The next sample (B, 3) [rad/s] for the true mean rates w_mean (B, 3) of the period."""
        return self.measure_block(np.asarray(w_mean, dtype=float)[:, None, :])[:, 0]
