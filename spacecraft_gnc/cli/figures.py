"""The figures ``gnc slew`` and ``gnc pointing`` write (matplotlib, Agg), and the folder writer they and
``gnc plot`` (:mod:`.run_plots`) share.

The verbs only call these; a figure is drawn from a core result (``MinTimeSlewResult``,
``PointingResult``) and the spacecraft's bounds, nothing is computed here but what is drawn.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from adcs_planner.state import MOMENTUM, QUAT, RATE


def pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


class Figures:
    """PNG files written into one folder (created); ``paths`` lists them in order."""

    def __init__(self, outdir: str | Path, dpi: int = 120):
        self.plt = pyplot()
        self.outdir = Path(outdir)
        self.outdir.mkdir(parents=True, exist_ok=True)
        self.dpi = dpi
        self.paths: list[Path] = []

    def save(self, fig, name: str) -> Path:
        fig.tight_layout()
        path = self.outdir / name
        fig.savefig(path, dpi=self.dpi)
        self.plt.close(fig)
        self.paths.append(path)
        return path


def _rotors(prefix: str) -> list[str]:
    return [f"{prefix}{i + 1}" for i in range(4)]


BOUND_LINE = {"color": "k", "ls": "--", "lw": 0.8}


def bounded_lines(figs: Figures, t, y, labels, name: str, *, bound: float | None = None, figsize=(6, 4),
                  line: dict | None = None, step: bool = False, bound_line: dict = BOUND_LINE,
                  legend: dict | None = None, xlabel: str = "t [s]", **axes) -> None:
    """One axis: column i of ``y`` against ``t`` labelled ``labels[i]`` (a ZOH staircase with ``step``),
    and +-``bound`` drawn with ``bound_line``."""
    fig, ax = figs.plt.subplots(figsize=figsize)
    for i, label in enumerate(labels):
        if step:
            ax.step(t, y[:, i], where="post", **(line or {}), label=label)
        else:
            ax.plot(t, y[:, i], **(line or {}), label=label)
    for s in ((-1, 1) if bound is not None else ()):
        ax.axhline(s * bound, **bound_line)
    ax.set(xlabel=xlabel, **axes)
    ax.legend(**(legend or {}))
    figs.save(fig, name)


def plot_slew(res, sc, outdir) -> list[Path]:
    """Figures like the paper's Figs. 7-9 plus the PTR convergence history (Fig. 5 style)."""
    from adcs_planner.plots import ptr_convergence_figure
    from adcs_planner.power import power_energy

    figs = Figures(outdir, dpi=120)
    t, x, u = res.t, res.x, res.u
    dots = {"marker": "o", "ms": 3}
    bounded_lines(figs, t, x[:, QUAT], ("q1", "q2", "q3", "q4"), "slew_quaternion.png", line=dots,
           ylabel="quaternion", title=f"Quaternion (tf = {res.tf:.2f} s)")
    bounded_lines(figs, t, x[:, RATE], ("wx", "wy", "wz"), "slew_rates.png", line=dots,
           ylabel="body rate [rad/s]", title="Body angular velocity")
    bounded_lines(figs, t, x[:, MOMENTUM], _rotors("r"), "slew_momentum.png", bound=sc.r_max,
           line=dots, ylabel="rotor momentum [N m s]", title="Rotor momentum")
    bounded_lines(figs, t, u, _rotors("u"), "slew_torque.png", bound=sc.u_max, line=dots,
           ylabel="rotor torque [N m]", title="Rotor torque (FOH)")

    tt, P, E = power_energy(t, x, u, sc)
    fig, (a1, a2) = figs.plt.subplots(1, 2, figsize=(10, 4))
    a1.plot(tt, P)
    a1.set(xlabel="t [s]", ylabel="power [W]", title=f"Instantaneous power (peak {res.peak_power:.2f} W)")
    a2.plot(tt, E)
    a2.set(xlabel="t [s]", ylabel="energy [J]", title=f"Cumulative energy ({res.energy:.1f} J)")
    figs.save(fig, "slew_power_energy.png")
    figs.save(ptr_convergence_figure(res.history, 1e-5, 1e-5), "slew_convergence.png")
    return figs.paths


def plot_pointing(res, sc, outdir, table=None) -> list[Path]:
    """Figures like the paper's Figs. 11-16 (desired points as open circles), Fig. 5 and, with the
    scenario's pointing table, Figs. 2/4 (ground track, regions, scheduled GPs)."""
    from adcs_planner.plots import ptr_convergence_figure
    from adcs_planner.power import power_energy
    from adcs_planner.quaternion import quat_align

    figs = Figures(outdir, dpi=120)
    plt = figs.plt
    t, x, u = res.t, res.x, res.u
    nt = res.nodes
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    qb = quat_align(nt.q_bar, x[nt.q_nodes, QUAT])
    fig, ax = plt.subplots(figsize=(10, 4.5))
    for i in range(4):
        ax.plot(t, x[:, QUAT][:, i], "-o", ms=1.5, lw=1, color=colors[i], label=f"q{i + 1}")
        ax.plot(t[nt.q_nodes], qb[:, i], "o", mfc="none", mec="k", ms=4)
    ax.set(xlabel="t [s]", ylabel="quaternion",
           title=f"Quaternion (Fig. 11): {res.targets} targets, q_e max {res.metrics['q_e_max']:.4f}")
    ax.legend(ncol=4)
    figs.save(fig, "pointing_quaternion.png")

    fig, ax = plt.subplots(figsize=(10, 4.5))
    for i, lab in enumerate(("wx", "wy", "wz")):
        ax.plot(t, x[:, RATE][:, i], "-o", ms=1.5, lw=1, color=colors[i], label=lab)
        ax.plot(t[nt.w_nodes], nt.w_bar[:, i], "o", mfc="none", mec="k", ms=3)
    ax.set(xlabel="t [s]", ylabel="body rate [rad/s]", title="Body angular velocity (Fig. 12)")
    ax.legend(ncol=3)
    figs.save(fig, "pointing_rates.png")

    wide = {"figsize": (10, 4.5), "line": {"lw": 1}, "legend": {"ncol": 4}}
    bounded_lines(figs, t, x[:, MOMENTUM], _rotors("r"), "pointing_momentum.png", bound=sc.r_max,
           ylabel="rotor momentum [N m s]", title="Rotor momentum (Fig. 13)", **wide)
    bounded_lines(figs, t, u, _rotors("u"), "pointing_torque.png", bound=sc.u_max,
           ylabel="rotor torque [N m]", title="Rotor torque, FOH (Fig. 14)", **wide)

    tt, P, E = power_energy(t, x, u, sc)
    fig, ax = plt.subplots(figsize=(10, 4))
    ax.plot(tt, P, lw=0.8)
    ax.set(xlabel="t [s]", ylabel="power [W]",
           title=f"ADCS instantaneous power (Fig. 15), peak {res.peak_power:.2f} W")
    figs.save(fig, "pointing_power.png")
    fig, ax = plt.subplots(figsize=(10, 4))
    ax.plot(tt, E)
    ax.set(xlabel="t [s]", ylabel="energy [J]", title=f"ADCS cumulative energy (Fig. 16), {res.energy:.1f} J")
    figs.save(fig, "pointing_energy.png")
    figs.save(ptr_convergence_figure(res.history, 1e-3, 1e-4, "PTR convergence (Fig. 5)"),
              "pointing_convergence.png")
    if table is not None:
        _ground_track(figs, res, table)
    return figs.paths


def _ground_track(figs, res, table) -> None:
    """Figs. 2/4: the ground track, the grid points, the regions and the scheduled points."""
    from adcs_planner.scheduling import picks_of
    scen = table.scenario
    gp = scen.ground_points()
    lat, lon = scen.subsatellite_latlon()
    sel = np.array([g for g, _ in picks_of(res.schedule, scen)], int)
    glon, glat = np.degrees(gp["lon"]), np.degrees(gp["lat"])
    fig, ax = figs.plt.subplots(figsize=(7, 7))
    ax.plot(np.degrees(lon), np.degrees(lat), "b-", lw=1, label="ground track (600 s)")
    ax.plot(glon, glat, ".", color="g", ms=2, label="grid points")
    ax.plot(glon[sel], glat[sel], "r.", ms=3, label=f"scheduled ({len(sel)})")
    ax.plot(glon[sel], glat[sel], "r-", lw=0.3)
    for rg in scen.regions:
        ax.annotate(rg.name, (np.degrees(rg.lon), np.degrees(rg.lat)), xytext=(6, 6),
                    textcoords="offset points", fontsize=8)
    ax.set(xlabel="longitude [deg]", ylabel="latitude [deg]", title="Regions and schedule (Figs. 2, 4)",
           xlim=(glon.min() - 3, glon.max() + 3), ylim=(glat.min() - 3, glat.max() + 3))
    ax.set_aspect(1.0 / np.cos(np.radians(glat.mean())))
    ax.legend(loc="lower left", fontsize=8)
    figs.save(fig, "pointing_groundtrack.png")
