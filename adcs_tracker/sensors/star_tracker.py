"""A star tracker that delivers the body attitude in ``eci``, for B runs at once (ROS-free).

Each measurement is the true attitude turned by a small body rotation whose components in the sensor
frame are independent: ``cross_boresight`` about the two axes across the boresight, ``roll`` about it
(Markley & Crassidis 2014, sec. 4.2: a narrow field of view resolves rotations about the boresight
several times worse). With C_bs the sensor-to-body rotation (its third column the boresight):

    q_meas = q (x) exp(C_bs nu),   nu ~ N(0, R_s),   R_s = diag(s_cb^2, s_cb^2, s_roll^2),

so the noise covariance in the body frame is R_b = C_bs R_s C_bs^T (:meth:`StarTracker.covariance_body`;
the filter uses it). Samples are taken every ``period`` from the loop's start, are valid at their
sample time and delivered ``latency`` later; a sample inside an outage window is lost.
``cross_boresight`` and ``roll`` may also be arrays (B,), one value per run (the Monte Carlo's dispersed
units): ``sigma_sensor`` is then (B, 3) and the covariances (B, 3, 3).
"""
from __future__ import annotations

import numpy as np

from adcs_planner.quaternion import quat_exp, quat_multiply, quat_normalize

from .config import StarTrackerSpec
from .streams import STAR_TRACKER, generators, standard_normal


def sensor_to_body(boresight) -> np.ndarray:
    """A rotation C_bs (3, 3) from the sensor frame to the body frame with the sensor's z axis on the
    boresight (the two cross-boresight axes completed deterministically; the noise is isotropic across
    the boresight, so the completion does not change the covariance)."""
    z = np.asarray(boresight, dtype=float)
    z = z / np.linalg.norm(z)
    helper = np.eye(3)[int(np.argmin(np.abs(z)))]
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


class StarTracker:
    """B star trackers (one per run seed) on one shared sample schedule."""

    def __init__(self, spec: StarTrackerSpec, seeds, stream: int = STAR_TRACKER):
        self.spec = spec
        self.rngs = generators(seeds, stream)
        self.C_bs = sensor_to_body(spec.boresight)
        self.sigma_sensor = np.stack(np.broadcast_arrays(spec.cross_boresight, spec.cross_boresight, spec.roll),
                                     axis=-1).astype(float)

    @property
    def B(self) -> int:
        return len(self.rngs)

    def covariance_sensor(self) -> np.ndarray:
        return self.sigma_sensor[..., None, :] ** 2 * np.eye(3)

    def covariance_body(self) -> np.ndarray:
        """R_b = C_bs R_s C_bs^T (3, 3) [rad^2]: the measurement noise in the body frame."""
        return self.C_bs @ self.covariance_sensor() @ self.C_bs.T

    def in_outage(self, t: float) -> bool:
        return any(a <= t < b for a, b in self.spec.outages)

    def measure(self, q) -> np.ndarray:
        """Noisy body attitudes (B, 4) of the true attitudes q (B, 4) (scalar-last, body -> eci)."""
        q = np.asarray(q, dtype=float)
        if q.shape != (self.B, 4):
            raise ValueError(f"star tracker: q must be (B={self.B}, 4), got {q.shape}")
        nu = standard_normal(self.rngs, (3,)) * self.sigma_sensor          # sensor frame [rad]
        return quat_normalize(quat_multiply(q, quat_exp(nu @ self.C_bs.T)))
