"""Figures of a Monte Carlo campaign (``adcs_tracker.campaign``): metric histograms, the CDF of q_e^max,
and the error envelopes over time at the reference nodes."""
from __future__ import annotations

from pathlib import Path

import numpy as np


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def plot_campaign(rows: list[dict], t_nodes, q_e, w_e, out_dir, r_max: float) -> list[Path]:
    """Write ``montecarlo_histograms.png``, ``montecarlo_cdf.png`` and ``montecarlo_envelope.png``
    (q_e, w_e at the reference nodes t_nodes: (n_runs, K) each) into ``out_dir``; returns the paths."""
    plt = _plt()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    n = len(rows)
    paths = []
    fig, axes = plt.subplots(2, 2, figsize=(11, 7))
    for ax, (key, label) in zip(axes.flat, (("q_e_max", "q_e^max at the nodes (eq. 72)"),
                                            ("q_e_avg", "q_e^avg at the nodes (eq. 73)"),
                                            ("peak_rotor_momentum", "peak |r_i| [N m s]"),
                                            ("saturated_time_s", "time at u_max [s]"))):
        v = np.array([r[key] for r in rows])
        ax.hist(v, bins=40, color="tab:blue", alpha=0.8)
        for p, ls in ((95, "--"), (99, ":")):
            ax.axvline(np.percentile(v, p), color="k", ls=ls, lw=1, label=f"p{p} {np.percentile(v, p):.4g}")
        if key == "peak_rotor_momentum":
            ax.axvline(r_max, color="tab:red", lw=1.5, label=f"r_max {r_max:g}")
        ax.set_xlabel(label)
        ax.set_ylabel("runs")
        ax.legend(fontsize=8)
    fig.suptitle(f"{n} dispersed closed loops")
    paths.append(_save(plt, fig, out / "montecarlo_histograms.png"))

    fig, ax = plt.subplots(figsize=(8, 4.5))
    v = np.sort([r["q_e_max"] for r in rows])
    ax.plot(v, np.arange(1, n + 1) / n, color="tab:blue")
    ax.set_xlabel("q_e^max at the reference nodes")
    ax.set_ylabel("fraction of runs <=")
    ax.grid(alpha=0.3)
    paths.append(_save(plt, fig, out / "montecarlo_cdf.png"))

    fig, axes = plt.subplots(2, 1, figsize=(11, 7), sharex=True)
    for ax, e, label in ((axes[0], q_e, "q_e (eq. 72)"), (axes[1], w_e, "w_e [rad/s] (eq. 74)")):
        if len(e):
            ax.fill_between(t_nodes, e.min(0), e.max(0), color="tab:blue", alpha=0.15, label="min-max")
            ax.fill_between(t_nodes, np.percentile(e, 5, axis=0), np.percentile(e, 95, axis=0),
                            color="tab:blue", alpha=0.35, label="5-95%")
            ax.plot(t_nodes, np.median(e, axis=0), color="tab:blue", lw=1, label="median")
        ax.set_yscale("log")
        ax.set_ylabel(label)
        ax.legend(fontsize=8, loc="upper right")
    axes[1].set_xlabel("t [s]")
    fig.suptitle(f"error envelopes over {len(q_e)} runs (reference nodes)")
    paths.append(_save(plt, fig, out / "montecarlo_envelope.png"))
    return paths


def _save(plt, fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
