"""Figures of the onboard estimator (docs/onboard.md) from an :class:`~adcs_tracker.onboard.EstimationLog`
(ROS-free; matplotlib with the Agg backend, as :mod:`adcs_tracker.plots`)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .onboard import EstimationLog, chi2_band
from .plots import COLORS, _figure, _save
from .sensors import sensor_to_body

ARCSEC = 180.0 * 3600.0 / np.pi          # rad -> arcsec
DEG_PER_H = 180.0 * 3600.0 / np.pi       # rad/s -> deg/h


def plot_estimation_errors(log: EstimationLog, path: str | Path, run: int = 0, title: str = "") -> Path:
    """Attitude error per body axis with its +-3 sigma, and the bias estimate against the true bias."""
    plt, fig, ax = _figure(4)
    t = log.t
    for i, name in enumerate("xyz"):
        s = 3 * log.sigma[run, :, i] * ARCSEC
        ax[i].plot(t, log.attitude_error[run, :, i] * ARCSEC, color=COLORS[i], lw=0.6, label=f"error {name}")
        ax[i].fill_between(t, -s, s, color="0.85", label=r"$\pm 3\sigma$ (filter)")
        ax[i].set_ylabel("[arcsec]")
        ax[i].legend(fontsize=7, loc="upper right")
    for i, name in enumerate("xyz"):
        ax[3].plot(t, log.bias[run, :, i] * DEG_PER_H, color=COLORS[i], lw=1.0, label=f"estimate {name}")
        ax[3].plot(t, (log.bias[run, :, i] + log.bias_error[run, :, i]) * DEG_PER_H, color=COLORS[i], lw=0.8,
                   ls="--", label=f"truth {name}")
    ax[3].set_ylabel("gyro bias [deg/h]")
    ax[3].set_xlabel("time [s]")
    ax[3].legend(ncol=3, fontsize=7)
    ax[0].set_title(title or "MEKF attitude error per body axis with its 3-sigma bound, and the gyro bias")
    return _save(plt, fig, Path(path))


def plot_consistency(log: EstimationLog, path: str | Path, title: str = "") -> Path:
    """NEES (6 dof) and NIS (3 dof) averaged over the runs, with their 95% chi-square bands."""
    return plot_consistency_series(log.t, log.nees, log.update_t, log.nis, path, title)


def plot_stored_consistency(store, seeds, path: str | Path) -> Path:
    """:func:`plot_consistency_series` of an onboard campaign's stored runs (``gnc montecarlo --onboard``)."""
    got, t, nees, ut, nis = store.series(seeds, names=("t", "nees", "update_t", "nis"))
    if len(got) == 0:
        raise ValueError(f"{store.dir}: no onboard series stored for these seeds")
    return plot_consistency_series(t[0], nees, ut[0], nis, path,
                                   f"Filter consistency over {len(got)} dispersed runs (gnc montecarlo --onboard)")


def plot_consistency_series(t, nees, update_t, nis, path: str | Path, title: str = "") -> Path:
    """NEES (B, n) at the ticks t and NIS (B, m) at the updates update_t averaged over the B runs, with
    their 95% chi-square bands (6 and 3 dof)."""
    B = nees.shape[0]
    plt, fig, ax = _figure(2)
    for a, (x, y, dof, name) in zip(ax, ((t, nees, 6, "NEES"), (update_t, nis, 3, "NIS"))):
        lo, hi = chi2_band(dof, B)
        a.plot(x, y.mean(axis=0), lw=0.5, label=f"{name}, mean over {B} runs")
        a.axhspan(lo, hi, color="tab:green", alpha=0.15, label=f"95% band ({lo:.2f}-{hi:.2f})")
        a.axhline(dof, color="k", lw=0.5)
        a.set_ylabel(name)
        a.legend(fontsize=8, loc="upper right")
    ax[1].set_xlabel("time [s]")
    ax[0].set_title(title or "Filter consistency")
    return _save(plt, fig, Path(path))


def plot_outage(log: EstimationLog, boresight, outage, path: str | Path, analytic=None) -> Path:
    """Per star-tracker axis: the filter's sigma (every run), the actual errors, and the analytic growth
    (``analytic``: (t, sigma (n, 3)) or None) around an outage window."""
    C = sensor_to_body(boresight)
    lo, hi = outage
    sel = (log.t >= lo - 20.0) & (log.t <= hi + 20.0)
    t = log.t[sel]
    P = np.einsum("ji,bnjk,kl->bnil", C, log.P[:, sel, :3, :3], C)
    sig = np.sqrt(np.diagonal(P, axis1=-2, axis2=-1)) * ARCSEC
    err = log.attitude_error[:, sel] @ C * ARCSEC
    plt, fig, ax = _figure(3)
    for i, name in enumerate(("cross-boresight 1", "cross-boresight 2", "roll (boresight)")):
        for b in range(err.shape[0]):
            ax[i].plot(t, err[b, :, i], color="0.6", lw=0.4)
        ax[i].plot(t, 3 * sig[0, :, i], color="tab:red", lw=1.0, label=r"$\pm 3\sigma$ filter")
        ax[i].plot(t, -3 * sig[0, :, i], color="tab:red", lw=1.0)
        if analytic is not None:
            ax[i].plot(analytic[0], 3 * analytic[1][:, i], "k--", lw=0.8, label=r"$3\sigma$ analytic (ARW+RRW+bias)")
        ax[i].axvspan(lo, hi, color="tab:orange", alpha=0.1, label="star-tracker outage")
        ax[i].set_ylabel(f"{name} [arcsec]")
        ax[i].legend(fontsize=7, loc="upper left")
    ax[2].set_xlabel("time [s]")
    ax[0].set_title(f"A {hi - lo:g}-s star-tracker outage: errors of {err.shape[0]} runs and the filter's bound")
    return _save(plt, fig, Path(path))


def plot_allan(tau, adev, arw: float, rrw: float, path: str | Path) -> Path:
    """Allan deviation per axis of the simulated gyro with the model's ARW and RRW asymptotes."""
    plt, fig, ax = _figure(1)
    for i, name in enumerate("xyz"):
        ax[0].loglog(tau, adev[i] * DEG_PER_H, color=COLORS[i], lw=1.0, label=f"simulated {name}")
    ax[0].loglog(tau, arw / np.sqrt(tau) * DEG_PER_H, "k--", lw=0.8, label="ARW: sigma_v / sqrt(tau)")
    ax[0].loglog(tau, rrw * np.sqrt(tau / 3) * DEG_PER_H, "k:", lw=0.8, label="RRW: sigma_u sqrt(tau / 3)")
    ax[0].set_xlabel("tau [s]")
    ax[0].set_ylabel("Allan deviation [deg/h]")
    ax[0].grid(alpha=0.3, which="both")
    ax[0].legend(fontsize=8)
    ax[0].set_title("Overlapping Allan deviation of the simulated gyro (config/sensors.yaml)")
    return _save(plt, fig, Path(path))
