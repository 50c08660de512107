"""Monte Carlo campaigns with the estimator in the loop (ROS-free): ``gnc montecarlo --onboard``.

Run S is the plain campaign's run S (:func:`campaign.sample_runs`: plant inertia, wheel axes and torque
scales, actuator quantization and delay, initial errors, disturbances, all from ``config/dispersions.yaml``)
with the onboard sensors of ``config/sensors.yaml`` in place of the plain campaign's white measurement
noise (its ``sensors:`` section): run S's gyro and star tracker are units whose noise is the datasheet's
times :meth:`dispersions.Dispersions.sensor_scales` (S) (the ``onboard_sensors:`` section), their per-unit
errors and noise drawn from seed S's sensor streams, and the MEKF, which keeps the datasheet values, is in
the loop (:func:`onboard_batch.simulate_onboard_batch`, a chunk of runs as one numpy batch).

A row holds the plain campaign's metrics (``batch.METRICS``, :func:`batch.loop_metrics`: Table 5 with
the estimate fed back), the run's estimation figures (:data:`ESTIMATION_METRICS`) and the sampled noise
factors. A chunk also carries each run's NEES per tick and NIS per star-tracker update (float32), which
:func:`consistency` averages over the runs against the 95% chi-square bands of their dimensions
(6 and 3; Bar-Shalom et al. 2001, 5.4.2), as the acceptance test of docs/onboard.md does.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass, replace

import numpy as np

from .batch import METRICS, PlantBatch, loop_metrics
from .campaign import CampaignSetup, make_setup, sample_runs
from .dispersions import ONBOARD_SENSORS
from .mekf import N_ERR
from .onboard import chi2_band, estimation_metrics
from .onboard_batch import simulate_onboard_batch
from .sensors import SensorSuite

ESTIMATION_METRICS = ("nees_mean", "nis_mean", "attitude_error_rms", "attitude_error_max", "bias_error_rms",
                      "updates_used", "updates_rejected")
SCALE_NAMES = ("gyro_arw", "gyro_rrw", "star_tracker_cross_boresight", "star_tracker_roll")
NIS_DOF = 3


@dataclass
class OnboardSetup:
    """The plain campaign's setup and the datasheet sensor suite (picklable: what a worker receives)."""
    base: CampaignSetup
    suite: SensorSuite
    fingerprint: str

    @property
    def tables(self):
        return self.base.tables


def make_onboard_setup(reference, nominal, dispersions, suite: SensorSuite, dt: float | None = 0.1,
                       **design_kw) -> tuple[OnboardSetup, object]:
    """(setup, gains): :func:`campaign.make_setup` (builtin plant) and the suite; the fingerprint adds the
    suite and the ``onboard_sensors`` dispersion to the plain campaign's."""
    base, gains = make_setup(reference, nominal, dispersions, dt=dt, **design_kw)
    whole = lambda a: np.asarray(a).tolist()      # noqa: E731  (numpy fields of the specs)
    text = json.dumps(["onboard", base.fingerprint, dispersions[ONBOARD_SENSORS],
                       dataclasses.asdict(replace(suite, source=""))], sort_keys=True, default=whole)
    return OnboardSetup(base=base, suite=suite, fingerprint=hashlib.sha256(text.encode()).hexdigest()[:16]), gains


def dispersed_units(suite: SensorSuite, scales) -> SensorSuite:
    """The suite of B runs' units: ARW, RRW, cross-boresight and roll noise times ``scales`` (B, 4)
    (per-run arrays the sensor models take; everything else as the datasheet's)."""
    s = np.asarray(scales, dtype=float)
    g, st = suite.gyro, suite.star_tracker
    return replace(suite, gyro=replace(g, arw=g.arw * s[:, 0], rrw=g.rrw * s[:, 1]),
                   star_tracker=replace(st, cross_boresight=st.cross_boresight * s[:, 2], roll=st.roll * s[:, 3]))


def run_onboard_seeds(setup: OnboardSetup, seeds) -> dict:
    """The runs ``seeds`` as one batch: {"seeds", "rows", "q_e", "w_e" (at the reference nodes), "nees"
    (B, n ticks), "nis" (B, m updates), "t", "update_t"} (module docstring)."""
    seeds = [int(s) for s in seeds]
    base, tab = setup.base, setup.base.tables
    if base.backend != "builtin":
        raise ValueError(f"backend: the onboard campaign flies the builtin plant, got {base.backend!r}")
    runs = sample_runs(base, seeds)
    scales = base.dispersions.sensor_scales(seeds)
    res = simulate_onboard_batch(tab, PlantBatch.from_runs(runs), np.stack([r.x0 for r in runs]),
                                 dispersed_units(setup.suite, scales), seeds, filter_gyro=setup.suite.gyro,
                                 filter_star_tracker=setup.suite.star_tracker, torque_lsb=runs[0].torque_lsb,
                                 command_delay=runs[0].delay)
    log = res.estimation
    est = estimation_metrics(log)
    est["updates_used"], est["updates_rejected"] = est.pop("used"), est.pop("rejected")
    rows = []
    for i, (s, run, row) in enumerate(zip(seeds, runs, loop_metrics(res, tab, base.nominal.r_max))):
        sampled = {**run.summary(), "sensor_scales": dict(zip(SCALE_NAMES, scales[i].tolist()))}
        rows.append({"seed": s, "sampled": sampled, **row, **{k: float(est[k][i]) for k in ESTIMATION_METRICS}})
    return {"seeds": seeds, "rows": rows, "q_e": res.q_e[:, tab.node_steps], "w_e": res.w_e[:, tab.node_steps],
            "nees": log.nees.astype(np.float32), "nis": log.nis.astype(np.float32),
            "t": np.broadcast_to(log.t, log.nees.shape), "update_t": np.broadcast_to(log.update_t, log.nis.shape)}


def consistency(nees, nis, probability: float = 0.95) -> dict:
    """NEES (R, n) and NIS (R, m) of R runs averaged over the runs at each tick / update: the mean over
    the run of that average, and the share of ticks / updates inside the two-sided ``probability``
    chi-square band of the R-run mean (dimensions 6 and 3)."""
    out = {"runs": int(len(nees)), "probability": probability}
    for name, v, dof in (("nees", nees, N_ERR), ("nis", nis, NIS_DOF)):
        avg = np.asarray(v, dtype=float).mean(axis=0)
        lo, hi = chi2_band(dof, len(v), probability)
        mean = float(avg.mean()) if avg.size else float("nan")
        out[name] = {"dof": dof, "mean": mean, "band": [lo, hi], "mean_inside": bool(lo <= mean <= hi),
                     "share_inside": float(np.mean((avg >= lo) & (avg <= hi))) if avg.size else float("nan")}
    return out


def stored_consistency(store, seeds) -> dict:
    """:func:`consistency` of the runs ``seeds`` held in a ``campaign.ResultsStore`` (their NEES / NIS
    series), with the updates used and rejected summed over the runs."""
    got, nees, nis = store.series(seeds, names=("nees", "nis"))
    if len(got) == 0:
        raise ValueError(f"{store.dir}: no onboard series stored for these seeds")
    out = consistency(nees, nis)
    rows = [r for r in store.rows() if r["seed"] in set(got.tolist())]
    out["updates_used"] = int(sum(r["updates_used"] for r in rows))
    out["updates_rejected"] = int(sum(r["updates_rejected"] for r in rows))
    return out


def summary_metrics() -> tuple[str, ...]:
    """The metrics an onboard campaign's summary reports: the plain ones, then the estimation's."""
    return METRICS + ESTIMATION_METRICS
