"""Figures like the attitude paper's Figs. 17-19 (and the torques) from a :class:`TrackingRun`."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from adcs_planner.state import QUAT, RATE

from .simulate import TrackingRun, quaternion_error_norm

COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red")


def _figure(nrows=1):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(nrows, 1, figsize=(11, 3.6 * nrows), sharex=True, squeeze=False)
    return plt, fig, ax[:, 0]


def _save(plt, fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_tracking(run: TrackingRun, out_dir: str | Path) -> list[Path]:
    """Write fig17_quaternion.png, fig18_angular_velocity.png, fig19_errors.png, rotor_torque.png."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    g, ol, cl = run.gains, run.open_loop, run.closed_loop
    t = g.t
    nodes = g.node_steps
    obs = nodes[g.observe[nodes]]
    paths = []

    plt, fig, ax = _figure(1)                                                 # Fig. 17
    for i in range(4):
        ax[0].plot(t, cl.x[:, i], color=COLORS[i], lw=1.2, label=f"q{i + 1} closed loop")
        ax[0].plot(t, ol.x[:, i], color=COLORS[i], lw=1.0, ls="--", label=f"q{i + 1} open loop")
        ax[0].plot(t[obs], g.x_ref[obs, i], "o", mfc="none", mec="k", ms=4,
                   label="reference at observations" if i == 0 else None)
    ax[0].set_ylabel("quaternion [-]")
    ax[0].set_xlabel("time [s]")
    ax[0].set_title("LQR closed-loop and open-loop quaternion trajectories")
    ax[0].legend(ncol=5, fontsize=7)
    paths.append(_save(plt, fig, out / "fig17_quaternion.png"))

    plt, fig, ax = _figure(1)                                                 # Fig. 18
    for i, name in enumerate("xyz"):
        ax[0].plot(t, cl.x[:, 4 + i], color=COLORS[i], lw=1.2, label=f"w{name} closed loop")
        ax[0].plot(t, ol.x[:, 4 + i], color=COLORS[i], lw=1.0, ls="--", label=f"w{name} open loop")
        ax[0].plot(t, g.x_ref[:, 4 + i], color="k", lw=0.6, alpha=0.6, label="reference" if i == 0 else None)
    ax[0].set_ylabel("angular velocity [rad/s]")
    ax[0].set_xlabel("time [s]")
    ax[0].set_title("LQR closed-loop and open-loop angular velocity trajectories")
    ax[0].legend(ncol=4, fontsize=7)
    paths.append(_save(plt, fig, out / "fig18_angular_velocity.png"))

    plt, fig, ax = _figure(2)                                                 # Fig. 19
    for sim, ls, name in ((cl, "-", "LQR tracker"), (ol, "--", "open loop")):
        ax[0].plot(t, quaternion_error_norm(g.x_ref[:, QUAT], sim.x[:, QUAT]), ls=ls, label=name)
        ax[1].plot(t, np.linalg.norm(sim.x[:, RATE] - g.x_ref[:, RATE], axis=1), ls=ls, label=name)
    ax[0].set_ylabel(r"$\|\bar q^+ q - q^I\|_2$")
    ax[1].set_ylabel(r"$\|\omega - \bar\omega\|_2$ [rad/s]")
    ax[1].set_xlabel("time [s]")
    ax[0].set_title("Quaternion error (top) and angular velocity error (bottom) w.r.t. the reference")
    for a in ax:
        a.legend(fontsize=8)
        a.grid(alpha=0.3)
    paths.append(_save(plt, fig, out / "fig19_errors.png"))

    plt, fig, ax = _figure(1)
    tm = 0.5 * (t[:-1] + t[1:])
    for i in range(4):
        ax[0].step(t[:-1], cl.u_applied[:, i], where="post", color=COLORS[i], lw=0.9, label=f"u{i + 1} closed loop")
        ax[0].plot(tm, g.u_ff[:, i], color=COLORS[i], lw=0.6, ls=":", label=f"u{i + 1} feed-forward")
    ax[0].axhline(g.u_max, color="k", lw=0.5)
    ax[0].axhline(-g.u_max, color="k", lw=0.5)
    ax[0].set_ylabel("rotor torque [N m]")
    ax[0].set_xlabel("time [s]")
    ax[0].legend(ncol=4, fontsize=7)
    paths.append(_save(plt, fig, out / "rotor_torque.png"))
    return paths
