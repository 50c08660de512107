"""What an estimator node does with the plant's sensor messages (ROS-free): :class:`EstimatorFeed`.

The filter is ``adcs_tracker.mekf.MEKF`` (set up as the in-process chain sets it up,
``adcs_tracker.onboard.initial_filter``); this module only orders its inputs. Messages come on separate
topics, and DDS orders messages within a topic, not across topics, so the samples are kept in the order
they came (:meth:`EstimatorFeed.add`) and taken when the control step's marker comes (the plant's state
message, of which only the stamp, ids and step are read: :meth:`EstimatorFeed.marker`):

* a gyro sample stamped after the filter's time propagates the filter by the difference (a whole number of
  gyro periods) on that sample (O1, O2); one stamped at the filter's time (tick 0, offered again) sets
  the measured rate only;
* a tachometer sample sets the measured rotor momenta;
* a star-tracker attitude is an update at the time it is valid (stamp), ``lag`` propagations back (O9:
  the filter rewinds and replays its stored gyro samples); one older than the stored propagations, or
  for a time the filter never was at, is dropped and counted;
* the marker at time T takes the samples in their order until the first gyro or tachometer sample
  stamped after T (kept for the next step); the estimate x_hat = [q_hat, w_meas - b_hat, r_meas] is given
  once the filter is at T and the tachometer sample due at or before T is in (else the marker waits for
  them: they always come), and, when a star-tracker sample is due for delivery at T (the tracker's
  period and latency), once it is in or the marker has waited ``attitude_wait`` [s] for it (an outage
  sends none). A sample that comes later still is an exact lagged update at the next step.

The same step offered again gets the same estimate (naming the reference the marker names: a run that
continues with a new reference at a step offers that step again, docs/onboard.md).
A marker with step 0 and a new run id starts the filter again: prior attitude the reference's first node
turned by the seeded initial error (as ``adcs_tracker.onboard.Onboard``), so with the same seeds the
estimate equals the in-process chain's. Times are the plant's [ns]. docs/onboard.md gives the topics.
"""
from __future__ import annotations

from collections import deque
from typing import NamedTuple

import numpy as np

from adcs_tracker.onboard import initial_filter, onboard_estimate
from adcs_tracker.sensors import SensorSuite
from adcs_tracker.sensors.sampler import whole_ticks

GYRO, ATTITUDE, TACHOMETERS = "gyro", "attitude", "tachometers"
STAMP_TOL_NS = 1000          # [ns] a star-tracker stamp matches a propagation's time within this
LAG_MARGIN = 5               # propagations kept beyond the star tracker's latency (a late message still fits)


class Estimate(NamedTuple):
    run_id: str
    reference_id: str
    step: int
    stamp_ns: int
    time_from_start: float
    x_hat: np.ndarray         # (11,) the GyrostatState layout
    P: np.ndarray             # (6, 6)
    bias: np.ndarray          # (3,) [rad/s]


class EstimatorFeed:
    """The samples of one plant, in, and its estimates at the control steps, out (module docstring)."""

    def __init__(self, suite: SensorSuite, seed: int = 0, initial_error: bool = True,
                 outage_after: float = 1.0, attitude_wait: float = 0.0):
        self.suite, self.seed, self.initial_error = suite, int(seed), bool(initial_error)
        self.tick_ns = int(round(suite.gyro.period * 1e9))
        self.max_lag = whole_ticks(suite.star_tracker.latency, suite.gyro.period, "star_tracker.latency_s",
                                   allow_zero=True) + LAG_MARGIN
        self.outage_after_ns = int(round(outage_after * 1e9))
        self.attitude_wait = float(attitude_wait)
        self.tach_ns = int(round(suite.tachometers.period * 1e9))
        self.st_ns = int(round(suite.star_tracker.period * 1e9))
        self.latency_ns = int(round(suite.star_tracker.latency * 1e9))
        self._attitude_stamps: set = set()      # stamps of the star-tracker samples that came in this run
        self.r_stamp = None
        self.filter = None
        self.run_id = ""
        self.last: Estimate | None = None
        self._buffer: list = []                 # (kind, stamp_ns, value) in the order they came
        self._seen: set = set()                 # (run_id, sample) of the star-tracker samples taken
        self.counts = {"attitude_dropped": 0, "gyro_stale": 0, "gyro_gaps": 0, "runs": 0}

    # -- in --------------------------------------------------------------------------------------------------
    def add(self, kind: str, stamp_ns: int, value, key=None) -> None:
        """One sample: GYRO (3,) [rad/s], TACHOMETERS (4,) [N m s], ATTITUDE (q_body (4,), R_body (3, 3));
        ``key``: the star-tracker sample's (run_id, sample) (a sample offered again is taken once)."""
        if key is not None:
            if key in self._seen:
                return
            self._seen.add(key)
            self._attitude_stamps.add(int(stamp_ns))
        self._buffer.append((kind, int(stamp_ns), value))

    def marker(self, run_id: str, reference_id: str, step: int, stamp_ns: int, time_from_start: float,
               prior=None, waited: float = float("inf")) -> Estimate | None:
        """The estimate for the plant's step (None: not yet, its samples have not all come). ``prior``: the
        attitude (4,) a new run's filter starts from (the reference's first node); None when unknown;
        ``waited`` [s]: how long the marker has waited (for a star-tracker sample due now)."""
        stamp_ns = int(stamp_ns)
        if self.last is not None and (self.last.run_id, self.last.step) == (run_id, step):
            if self.last.reference_id != reference_id:   # a run continued with a new reference here
                self.last = self.last._replace(reference_id=reference_id)
            return self.last                    # the same step offered again
        if run_id != self.run_id:
            if step != 0 or prior is None:
                return None                     # joined in mid-run, or the reference is not known yet
            self._start(run_id, stamp_ns, prior)
        self._take_until(stamp_ns)
        if self._stamps[-1] != stamp_ns or self.w_meas is None or not self._tachometers_in(stamp_ns):
            return None
        if waited < self.attitude_wait and self._attitude_due(stamp_ns):
            return None
        self._attitude_stamps = {t for t in self._attitude_stamps if t >= stamp_ns - self.latency_ns - self.st_ns}
        x_hat = onboard_estimate(self.filter, self.w_meas[None], self.r_meas[None])[0]
        self.last = Estimate(run_id, reference_id, int(step), stamp_ns, float(time_from_start), x_hat,
                             self.filter.P[0].copy(), self.filter.b[0].copy())
        return self.last

    def _tachometers_in(self, stamp_ns: int) -> bool:
        due = self.t0_ns + (stamp_ns - self.t0_ns) // self.tach_ns * self.tach_ns
        return self.r_stamp is not None and self.r_stamp >= due - STAMP_TOL_NS

    def _attitude_due(self, stamp_ns: int) -> bool:
        """A star-tracker sample is due for delivery at ``stamp_ns`` and has not come."""
        valid = stamp_ns - self.latency_ns
        if valid < self.t0_ns or (valid - self.t0_ns + STAMP_TOL_NS) % self.st_ns > 2 * STAMP_TOL_NS:
            return False
        return not any(abs(t - valid) <= STAMP_TOL_NS for t in self._attitude_stamps)

    # -- the filter ------------------------------------------------------------------------------------------
    def _start(self, run_id: str, t0_ns: int, prior) -> None:
        q = np.asarray(prior, dtype=float)[None]
        self.filter = initial_filter(self.suite, [self.seed], q, self.max_lag, initial_error=self.initial_error)
        self.run_id, self.last, self.t0_ns = run_id, None, t0_ns
        self._stamps = deque([t0_ns], maxlen=self.max_lag + 1)     # the time of each stored filter state
        self.w_meas = self.r_meas = self.r_stamp = None
        self._attitude_stamps = {t for t in self._attitude_stamps if t >= t0_ns}
        self.last_update_ns = t0_ns
        self._buffer = [s for s in self._buffer if s[1] >= t0_ns]
        self._seen = {k for k in self._seen if k[0] == run_id}
        self.counts["runs"] += 1

    def _take_until(self, stamp_ns: int) -> None:
        for n, (kind, t, value) in enumerate(self._buffer):
            if kind != ATTITUDE and t > stamp_ns:
                self._buffer = self._buffer[n:]
                return
            getattr(self, "_" + kind)(t, value)
        self._buffer = []

    def _gyro(self, t: int, w) -> None:
        w = np.asarray(w, dtype=float)
        gap = t - self._stamps[-1]
        if gap < 0:
            self.counts["gyro_stale"] += 1
            return
        if gap > 0:
            ticks = max(1, int(round(gap / self.tick_ns)))
            self.counts["gyro_gaps"] += ticks > 1
            self.filter.propagate(w[None], ticks * self.suite.gyro.period)
            self._stamps.append(t)
        self.w_meas = w

    def _tachometers(self, t: int, r) -> None:
        self.r_meas, self.r_stamp = np.asarray(r, dtype=float), t

    def _attitude(self, t: int, value) -> None:
        q_body, R = value
        lag = next((L for L in range(len(self._stamps)) if abs(self._stamps[-1 - L] - t) <= STAMP_TOL_NS), None)
        res = None if lag is None else self.filter.update(np.asarray(q_body, dtype=float)[None], R, lag=lag)
        if res is None:
            self.counts["attitude_dropped"] += 1
        elif res.accepted[0]:
            self.last_update_ns = max(self.last_update_ns, t)

    # -- what it reports -------------------------------------------------------------------------------------
    def outage(self, now_ns: int) -> bool:
        """No accepted star-tracker update for longer than ``outage_after``."""
        return self.filter is not None and now_ns - self.last_update_ns > self.outage_after_ns

    def diagnostics(self, now_ns: int) -> dict:
        """Plain values for /diagnostics: the windowed NIS and its 95% band, the updates, the outage."""
        if self.filter is None:
            return {"run_id": "", **self.counts}
        f = self.filter
        lo, hi = f.nis_band()
        sigma = f.sigma()[0]
        return {"run_id": self.run_id, "nis_window": float(f.nis_window()[0]), "nis_band_low": lo,
                "nis_band_high": hi, "updates_used": int(f.used[0]), "updates_rejected": int(f.rejected[0]),
                "gate": f.settings.gate, "star_tracker_outage": self.outage(now_ns),
                "sigma_attitude_arcsec": (np.degrees(sigma[:3]) * 3600).round(3).tolist(), **self.counts}
