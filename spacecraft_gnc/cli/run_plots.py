"""Figures of a recorded closed-loop run, like the attitude paper's Figs. 11-19 (matplotlib, Agg)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from adcs_planner.state import MOMENTUM, QUAT, RATE

from .figures import Figures, bounded_lines


def plot_run(run_dir, out_dir=None, dt: float = 0.1, evaluation=None, data=None) -> list[Path]:
    """Write PNG figures of the run in ``run_dir`` (default into ``run_dir/plots``); return their paths.
    ``evaluation``: the run's :class:`~spacecraft_gnc.bag.analysis.RunEvaluation` if already computed;
    ``data``: the bag as ``bag.read_run`` gives it, if already read. A run with the estimator in the loop
    adds the figures of :func:`plot_estimation`."""
    from adcs_planner.spacecraft import default_spacecraft
    from adcs_tracker.simulate import quaternion_error_norm
    from ..bag.analysis import evaluate_run

    ev = evaluation if evaluation is not None else evaluate_run(run_dir, dt)
    run, gains, open_loop = ev.run, ev.gains, ev.open_loop
    figs = Figures(out_dir if out_dir else Path(run_dir) / "plots", dpi=110)
    plt, save = figs.plt, figs.save
    sc = default_spacecraft()
    t_ref, x_ref = run.reference.t, run.reference.x
    t = gains.t[run.steps]
    x = run.states

    fig, axes = plt.subplots(4, 1, figsize=(9, 8), sharex=True)
    for i, ax in enumerate(axes):
        ax.plot(t_ref, x_ref[:, QUAT][:, i], "k-", lw=1.0, label="reference (PTR)")
        ax.plot(t, x[:, QUAT][:, i], "C0--", lw=1.0, label="closed loop (plant, J~)")
        ax.set_ylabel(f"$q_{i + 1}$")
    axes[0].legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle("Attitude quaternion: reference and closed loop (cf. Figs. 11, 17)")
    save(fig, "attitude.png")

    fig, ax = plt.subplots(figsize=(9, 4))
    for i, name in enumerate("xyz"):
        ax.plot(t_ref, np.degrees(x_ref[:, RATE][:, i]), f"C{i}-", lw=1.0, label=f"$\\omega_{name}$ ref")
        ax.plot(t, np.degrees(x[:, RATE][:, i]), f"C{i}--", lw=0.8)
    ax.set_xlabel("time [s]"), ax.set_ylabel("body rate [deg/s]")
    ax.legend(fontsize=8, ncol=3)
    ax.set_title("Body rates: reference (solid) and closed loop (dashed) (cf. Fig. 12)")
    save(fig, "rates.png")

    wide = {"figsize": (9, 4), "bound_line": {"color": "r", "ls": ":", "lw": 1}, "xlabel": "time [s]",
            "legend": {"fontsize": 8, "ncol": 4}}
    bounded_lines(figs, t, x[:, MOMENTUM], [f"$r_{i + 1}$" for i in range(4)], "rotor_momentum.png",
                  bound=sc.r_max, line={"lw": 1.0}, ylabel="rotor momentum [N m s]",
                  title="Rotor momenta, closed loop, with $\\pm r_{max}$ (cf. Fig. 13)", **wide)
    bounded_lines(figs, gains.t[run.torque_steps], run.torques, [f"$u_{i + 1}$" for i in range(4)], "torque.png",
                  bound=sc.u_max, line={"lw": 0.8}, step=True, ylabel="rotor torque [N m]",
                  title="Commanded rotor torques with $\\pm u_{max}$ (cf. Figs. 14, 19)", **wide)

    fig, ax = plt.subplots(figsize=(9, 4))
    qe_closed = quaternion_error_norm(gains.x_ref[run.steps, QUAT], x[:, QUAT])
    qe_open = quaternion_error_norm(gains.x_ref[:, QUAT], open_loop.x[:, QUAT])
    ax.semilogy(gains.t, np.maximum(qe_open, 1e-9), "C3-", lw=1.0, label="open loop")
    ax.semilogy(t, np.maximum(qe_closed, 1e-9), "C0-", lw=1.0, label="closed loop (TV-LQR)")
    obs = gains.observe[run.steps]
    ax.plot(t[obs], np.maximum(qe_closed[obs], 1e-9), "k.", ms=3, label="observation nodes")
    ax.set_xlabel("time [s]"), ax.set_ylabel(r"$\|\bar q^+ q - q^I\|_2$")
    ax.legend(fontsize=8), ax.set_title("Tracking error w.r.t. the reference, plant with J~ (cf. Fig. 18)")
    save(fig, "tracking_error.png")
    est = _estimation(run_dir, run, data)
    return figs.paths + (plot_estimation(est, gains.t[est.steps], figs.outdir) if est is not None else [])


def _estimation(run_dir, run, data):
    """The run's recorded estimate (``bag.analysis.recorded_estimation``), or None (a plain run)."""
    from ..bag import read_run
    from ..bag.analysis import recorded_estimation
    from ..ros import names
    if data is None:
        data = read_run(run_dir, topics=[names.absolute(rel, run.namespace)
                                         for rel in (names.STATE_ESTIMATE, names.ATTITUDE_ESTIMATE)])
    return recorded_estimation(data, run)


ARCSEC = np.degrees(1.0) * 3600.0          # rad -> arcsec
DEG_PER_H = np.degrees(1.0) * 3600.0       # rad/s -> deg/h


def plot_estimation(est, t, out_dir) -> list[Path]:
    """Write ``estimation_error.png`` (per body axis: the attitude error of the recorded truth w.r.t. the
    recorded estimate with the filter's +-3 sigma from its published covariance) and ``gyro_bias.png``
    (per axis: the bias estimate with its +-3 sigma; the plant publishes no true bias, so none is drawn)
    of an onboard run (``bag.analysis.RecordedEstimation``, at the times t of its steps)."""
    figs = Figures(out_dir, dpi=110)
    plt = figs.plt
    fig, axes = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    for i, (ax, name) in enumerate(zip(axes, "xyz")):
        s = 3.0 * est.sigma[:, i] * ARCSEC
        ax.fill_between(t, -s, s, color="0.85", label=r"$\pm 3\sigma$ (published covariance)")
        ax.plot(t, est.attitude_error[:, i] * ARCSEC, f"C{i}-", lw=0.6, label=f"error {name}")
        ax.set_ylabel(f"$a_{name}$ [arcsec]")
        ax.legend(fontsize=7, loc="upper right")
    axes[-1].set_xlabel("time [s]")
    inside = np.mean(np.abs(est.attitude_error) <= 3.0 * est.sigma[:, :3])
    fig.suptitle(f"Attitude estimation error per body axis (truth w.r.t. estimate) with the filter's "
                 f"3-sigma bound ({100 * inside:.1f}% inside)")
    figs.save(fig, "estimation_error.png")

    fig, axes = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    for i, (ax, name) in enumerate(zip(axes, "xyz")):
        b, s = est.bias[:, i] * DEG_PER_H, 3.0 * est.sigma[:, 3 + i] * DEG_PER_H
        ax.fill_between(t, b - s, b + s, color="0.85", label=r"estimate $\pm 3\sigma$")
        ax.plot(t, b, f"C{i}-", lw=1.0, label=f"bias estimate {name}")
        ax.set_ylabel(f"$b_{name}$ [deg/h]")
        ax.legend(fontsize=7, loc="upper right")
    axes[-1].set_xlabel("time [s]")
    fig.suptitle("Gyro-bias estimate per axis with its 3-sigma (the plant publishes no true bias)")
    figs.save(fig, "gyro_bias.png")
    return figs.paths
