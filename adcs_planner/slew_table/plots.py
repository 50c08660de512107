"""Figures of a slew table: Fig. 10 (minimum time and energy vs rotation angle, one line per axis), Fig. 1
(the axes) and the spread of the Table 3 coefficients."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .fits import AxisFit
from .store import SlewTable


def plot_table(table: SlewTable, out_dir: str | Path, fits: list[AxisFit] | None = None,
               principal: SlewTable | None = None) -> list[Path]:
    """Fig. 10: minimum time and energy vs rotation angle, one line per axis; Fig. 1: the axes."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    fig, (ax_t, ax_e) = plt.subplots(1, 2, figsize=(12, 4.5))
    for aid in table.axis_ids():
        m = (table.axis_id == aid) & table.converged
        o = np.argsort(table.angle_deg[m])
        ax_t.plot(table.angle_deg[m][o], table.tf[m][o], lw=0.6, alpha=0.5)
        ax_e.plot(table.angle_deg[m][o], table.energy[m][o], lw=0.6, alpha=0.5)
    bad = ~table.converged
    if bad.any():
        ax_t.plot(table.angle_deg[bad], np.nan_to_num(table.tf[bad]), "kx", ms=4, label="not converged")
        ax_t.legend(loc="upper center")
    if principal is not None:
        for aid, name, style in zip(principal.axis_ids(), "xyz", ("k--", "k-.", "k:")):
            m = (principal.axis_id == aid) & principal.converged
            o = np.argsort(principal.angle_deg[m])
            ax_t.plot(principal.angle_deg[m][o], principal.tf[m][o], style, lw=1.5, label=f"body {name}")
            ax_e.plot(principal.angle_deg[m][o], principal.energy[m][o], style, lw=1.5, label=f"body {name}")
        ax_t.legend(loc="upper center")
        ax_e.legend(loc="upper center")
    ax_t.set(xlabel="rotation angle theta [deg]", ylabel="minimum slew time [s]",
             title=f"Minimum time ({len(table.axis_ids())} axes)")
    ax_e.set(xlabel="rotation angle theta [deg]", ylabel="ADCS energy [J]", title="Energy (eq. 28)")
    for a in (ax_t, ax_e):
        a.grid(alpha=0.3)
    fig.tight_layout()
    paths.append(out_dir / "slew_table_fig10.png")
    fig.savefig(paths[-1], dpi=120)
    plt.close(fig)

    axes = np.array([table.axis[table.axis_id == a][0] for a in table.axis_ids()])
    fig = plt.figure(figsize=(5, 5))
    ax = fig.add_subplot(projection="3d")
    ax.scatter(axes[:, 0], axes[:, 1], axes[:, 2], s=12)
    ax.set(xlabel="x", ylabel="y", zlabel="z", title=f"{len(axes)} rotation axes")
    ax.set_box_aspect((1, 1, 1))
    paths.append(out_dir / "slew_table_axes.png")
    fig.savefig(paths[-1], dpi=120)
    plt.close(fig)

    if fits:
        fig, axs = plt.subplots(1, 4, figsize=(14, 3.2))
        for a, k in zip(axs, "abcd"):
            v = np.array([getattr(f, k) for f in fits], float)
            v = v[np.isfinite(v)]
            if len(v):
                span = max(float(np.ptp(v)), 1e-6 * max(1.0, float(np.abs(v).max())))
                a.hist(v, bins=20, range=(v.min() - 0.05 * span, v.max() + 0.05 * span))
            a.set_title(f"{k} ({'T = a theta^b' if k in 'ab' else 'E = c theta + d'})")
        fig.tight_layout()
        paths.append(out_dir / "slew_table_fits.png")
        fig.savefig(paths[-1], dpi=120)
        plt.close(fig)
    return paths
