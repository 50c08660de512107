"""The onboard estimation chain of B runs: sensors sampling the truth, the MEKF, and what the tracker is
fed (ROS-free). Both loops with estimation use it: ``simulate.simulate(..., sensors=...)`` (serial, B = 1)
and ``onboard_batch.simulate_onboard_batch`` (B runs as one numpy batch).

Time runs on one tick grid, the gyro's period (``gyro.sample_rate_hz``): at every tick the plant's new
true state is sampled (gyro: the mean rate over the tick, from the true attitude increment; tachometers
every ``tachometers`` period), the filter propagates, the star tracker samples every ``star_tracker``
period (unless in an outage) and its attitude reaches the filter ``latency`` later, applied at the time
it is valid (:class:`adcs_tracker.mekf.MEKF` rewinds and replays). Periods and the latency must be whole
numbers of ticks (a ValueError names the field otherwise).

At the start (tick 0) the filter holds an initial estimate drawn from its own P0 (the truth turned by
a ~ N(0, initial_attitude^2), bias estimate 0 against the gyro's drawn turn-on bias), so the estimation
error is consistent from the first tick; the gyro's first sample is the rate at x0. The estimate fed to
the tracker is x_hat = [q_hat, w_meas - b_hat, r_meas] (``GyrostatState`` layout, adcs_planner.state).
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np
from scipy.stats import chi2

from adcs_planner.quaternion import quat_conjugate, quat_multiply
from adcs_planner.state import QUAT, make_state

from .mekf import ATT, BIAS, MEKF, MEKFSettings, attitude_error, from_gibbs2
from .sensors import SensorSuite, StarTracker
from .sensors.sampler import SensorSampler, whole_ticks
from .sensors.streams import ESTIMATOR, generators, standard_normal

FEEDBACK = ("truth", "estimate")
MIN_BIAS_SIGMA = 1e-12          # [rad/s] P0's bias floor when the file sets no turn-on bias

__all__ = ["FEEDBACK", "EstimationLog", "Onboard", "initial_filter", "onboard_estimate", "chi2_band",
           "estimation_metrics", "whole_ticks"]


def initial_filter(suite: SensorSuite, seeds, q_prior, max_lag: int = 0, filter_gyro=None,
                   initial_error: bool = True) -> MEKF:
    """The MEKF of B runs (seeds) at the start: the attitude ``q_prior`` (B, 4) turned by a draw
    a ~ N(0, initial_attitude^2) of the seed's estimator stream (a(q_hat0^+ q_prior) = a; with
    ``initial_error`` False, q_prior itself), bias estimate 0, P0 = diag(initial_attitude^2,
    initial_bias^2); ``filter_gyro``: the gyro noise model it assumes (default the suite's: matched)."""
    q_prior = np.array(q_prior, dtype=float, ndmin=2)
    est = suite.estimator
    a0 = est.initial_attitude * standard_normal(generators(seeds, ESTIMATOR), (3,))
    q_hat0 = quat_multiply(q_prior, quat_conjugate(from_gibbs2(a0))) if initial_error else q_prior
    sb = max(suite.gyro.initial_bias, MIN_BIAS_SIGMA)
    P0 = np.diag([est.initial_attitude ** 2] * 3 + [sb ** 2] * 3)
    model = suite.gyro if filter_gyro is None else filter_gyro
    return MEKF(q_hat0, np.zeros(3), P0, MEKFSettings(arw=model.arw, rrw=model.rrw,
                                                      gate_probability=est.gate_probability,
                                                      nis_window=est.nis_window, max_lag=max_lag))


def onboard_estimate(mekf: MEKF, w_meas, r_meas) -> np.ndarray:
    """x_hat (B, 11) = [q_hat, w_meas - b_hat, r_meas] (the GyrostatState layout)."""
    return make_state(mekf.q, mekf.rate(w_meas), r_meas)


@dataclass
class EstimationLog:
    """What the chain saw, per tick (B, n, ...) and per star-tracker update (B, m, ...)."""
    t: np.ndarray                 # (n,) tick times [s]
    attitude_error: np.ndarray    # (B, n, 3) a of the truth w.r.t. the estimate [rad]
    bias_error: np.ndarray        # (B, n, 3) beta - b_hat [rad/s]
    bias: np.ndarray              # (B, n, 3) b_hat [rad/s]
    sigma: np.ndarray             # (B, n, 6) sqrt(diag P)
    nees: np.ndarray              # (B, n) dx^T P^-1 dx (6 dof)
    update_t: np.ndarray          # (m,) times the updates are valid at [s]
    nis: np.ndarray               # (B, m) (3 dof), used or not
    accepted: np.ndarray          # (B, m) bool
    nis_window: np.ndarray        # (B, m) mean NIS over the filter's window after each update
    posterior_sigma: np.ndarray   # (B, m, 6) sqrt(diag P) just after each update, at its time
    posterior_error: np.ndarray   # (B, m, 6) [a, beta - b_hat] just after each update, at its time
    used: np.ndarray              # (B,) updates applied
    rejected: np.ndarray          # (B,) updates the gate refused
    P: np.ndarray | None = None   # (B, n, 6, 6) when logged
    posterior_P: np.ndarray | None = None   # (B, m, 6, 6) just after each update, at its time, when logged


class Onboard:
    """Sensors and MEKF of B runs (seeds), started at the true states x0 (B, 11) at time t0."""

    def __init__(self, suite: SensorSuite, seeds, x0, t0: float = 0.0, log_covariance: bool = False,
                 filter_gyro=None, filter_star_tracker=None):
        """``filter_gyro``: the gyro noise model the filter assumes (a GyroSpec; default the sensor's own,
        the matched filter) - to study a mistuned filter; ``filter_star_tracker``: likewise the star-tracker
        noise its R is made of (a StarTrackerSpec; the Monte Carlo's filter keeps the datasheet values
        while each run's units are dispersed)."""
        self.sensors = SensorSampler(suite, seeds, x0, t0)
        s = self.sensors
        self.suite, self.tick, self.lag = suite, s.tick, s.lag
        self.st_every, self.tach_every = s.st_every, s.tach_every
        self.gyro, self.star_tracker, self.tachometers = s.gyro, s.star_tracker, s.tachometers
        self.R = (self.star_tracker if filter_star_tracker is None
                  else StarTracker(filter_star_tracker, [0])).covariance_body()
        self.filter = initial_filter(suite, seeds, np.array(x0, dtype=float, ndmin=2)[:, QUAT], self.lag,
                                     filter_gyro)
        self.t0 = float(t0)
        self._truth = deque(maxlen=self.lag + 1)              # (q, beta) per tick, for the update log
        self._log_P = log_covariance
        self._ticks, self._updates = [], []
        first = s.first
        self.w_meas, self.r_meas = first.gyro, first.tachometers
        self._after_tick(first)

    @property
    def i(self) -> int:
        return self.sensors.i

    @property
    def q_true(self) -> np.ndarray:
        return self.sensors.q_true

    @property
    def t(self) -> float:
        return self.sensors.t

    def estimate(self) -> np.ndarray:
        """x_hat (B, 11) = [q_hat, w_meas - b_hat, r_meas]."""
        return onboard_estimate(self.filter, self.w_meas, self.r_meas)

    def step(self, x) -> None:
        """One tick: the plant's true states x (B, 11) at t + tick are sampled and filtered."""
        samples = self.sensors.step(x)
        self.w_meas = samples.gyro
        self.filter.propagate(self.w_meas, self.tick)
        if samples.tachometers is not None:
            self.r_meas = samples.tachometers
        self._after_tick(samples)

    def _after_tick(self, samples) -> None:
        self._truth.append((self.q_true, self.gyro.bias.copy()))
        for valid, q_meas in samples.attitude:
            res = self.filter.update(q_meas, self.R, lag=samples.i - valid)
            if res is not None:
                self._log_update(valid, res)
        self._log_tick()

    def _error(self, q_hat, b_hat, q, beta) -> np.ndarray:
        return np.concatenate([attitude_error(q_hat, q), beta - b_hat], axis=-1)

    def _log_tick(self) -> None:
        f = self.filter
        e = self._error(f.q, f.b, self.q_true, self.gyro.bias)
        nees = np.einsum("bi,bi->b", e, np.linalg.solve(f.P, e[..., None])[..., 0])
        self._ticks.append((e, f.b.copy(), f.sigma(), nees, f.P.copy() if self._log_P else None))

    def _log_update(self, valid: int, res) -> None:
        lag = self.i - valid
        q, b, P = self.filter.state_back(lag)
        q_true, beta = self._truth[-1 - lag]
        self._updates.append((self.t0 + valid * self.tick, res.nis, res.accepted, self.filter.nis_window(),
                              np.sqrt(np.diagonal(P, axis1=-2, axis2=-1)), self._error(q, b, q_true, beta),
                              P if self._log_P else None))

    def log(self) -> EstimationLog:
        e, b, s, nees, P = zip(*self._ticks)
        u = list(zip(*self._updates)) if self._updates else [[]] * 7
        st = lambda a, *tail: np.stack(a, axis=1) if len(a) else np.zeros((self.gyro.B, 0) + tail)  # noqa: E731
        return EstimationLog(
            t=self.t0 + self.tick * np.arange(len(self._ticks)), attitude_error=st(e)[..., ATT],
            bias_error=st(e)[..., BIAS], bias=st(b), sigma=st(s), nees=st(nees),
            update_t=np.asarray(u[0], dtype=float), nis=st(u[1]), accepted=st(u[2]).astype(bool),
            nis_window=st(u[3]), posterior_sigma=st(u[4], 6), posterior_error=st(u[5], 6),
            used=self.filter.used.copy(), rejected=self.filter.rejected.copy(),
            P=st(P) if self._log_P else None, posterior_P=st(u[6], 6, 6) if self._log_P else None)


def chi2_band(dof: int, runs: int, probability: float = 0.95) -> tuple[float, float]:
    """The two-sided band of the mean of ``runs`` chi-square(dof) values (Bar-Shalom et al. 2001, 5.4.2)."""
    lo, hi = chi2.ppf([(1 - probability) / 2, (1 + probability) / 2], dof * runs) / runs
    return float(lo), float(hi)


def estimation_metrics(log: EstimationLog, t_from: float = 0.0) -> dict:
    """Per run: RMS and max attitude error [rad] (norm of a), RMS bias error [rad/s], mean NEES and
    NIS, updates used / rejected, from time ``t_from`` on."""
    sel = log.t >= t_from
    att = np.linalg.norm(log.attitude_error[:, sel], axis=-1)
    usel = log.update_t >= t_from
    return {"attitude_error_rms": np.sqrt(np.mean(att ** 2, axis=1)), "attitude_error_max": att.max(axis=1),
            "bias_error_rms": np.sqrt(np.mean(np.sum(log.bias_error[:, sel] ** 2, -1), axis=1)),
            "nees_mean": log.nees[:, sel].mean(axis=1),
            "nis_mean": log.nis[:, usel].mean(axis=1) if usel.any() else np.full(log.nis.shape[0], math.nan),
            "used": log.used, "rejected": log.rejected}
