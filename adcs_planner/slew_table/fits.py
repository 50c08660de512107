"""Per-axis least-squares fits of a slew table (attitude paper, Table 3): ``T = a theta^b`` and
``E = c theta + d``, theta = |angle| in radians, over |theta| > 1 deg; both rotation senses pooled."""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .store import SlewTable


def fit_power_law(theta, T) -> tuple[float, float]:
    """Least squares ``T = a theta^b`` on T itself (started from the log-log line fit)."""
    from scipy.optimize import curve_fit
    theta, T = np.asarray(theta, float), np.asarray(T, float)
    b0, loga0 = np.polyfit(np.log(theta), np.log(T), 1)
    try:
        (a, b), _ = curve_fit(lambda th, a, b: a * th ** b, theta, T, p0=(math.exp(loga0), b0), maxfev=2000)
    except RuntimeError:
        a, b = math.exp(loga0), b0
    return float(a), float(b)


def fit_linear(theta, E) -> tuple[float, float]:
    """Least squares ``E = c theta + d``."""
    c, d = np.polyfit(np.asarray(theta, float), np.asarray(E, float), 1)
    return float(c), float(d)


@dataclass
class AxisFit:
    axis_id: int
    axis: np.ndarray
    a: float
    b: float
    c: float
    d: float
    n: int                         # converged points used (|theta| > min angle)
    n_total: int                   # all rows of this axis
    rms_T: float                   # [s] residual
    rms_E: float                   # [J]

    def as_dict(self) -> dict:
        return {"axis_id": self.axis_id, "axis_x": float(self.axis[0]), "axis_y": float(self.axis[1]),
                "axis_z": float(self.axis[2]), "a": self.a, "b": self.b, "c": self.c, "d": self.d,
                "n": self.n, "n_total": self.n_total, "rms_T": self.rms_T, "rms_E": self.rms_E}


def fit_axis(theta_rad, T, E, converged=None, min_angle_deg: float = 1.0) -> tuple:
    """(a, b, c, d, n, rms_T, rms_E) for one axis, over |theta| > min_angle_deg, converged rows."""
    th = np.abs(np.asarray(theta_rad, float))
    T, E = np.asarray(T, float), np.asarray(E, float)
    ok = (th > math.radians(min_angle_deg) + 1e-12) & np.isfinite(T) & np.isfinite(E) & (T > 0)
    if converged is not None:
        ok &= np.asarray(converged, bool)
    if ok.sum() < 3:
        nan = float("nan")
        return nan, nan, nan, nan, int(ok.sum()), nan, nan
    a, b = fit_power_law(th[ok], T[ok])
    c, d = fit_linear(th[ok], E[ok])
    rms_T = float(np.sqrt(np.mean((a * th[ok] ** b - T[ok]) ** 2)))
    rms_E = float(np.sqrt(np.mean((c * th[ok] + d - E[ok]) ** 2)))
    return a, b, c, d, int(ok.sum()), rms_T, rms_E


def fit_table(table: SlewTable, min_angle_deg: float = 1.0) -> list[AxisFit]:
    """Per-axis fits of Table 3 (theta = |angle| in radians; both rotation senses pooled)."""
    fits = []
    for aid in table.axis_ids():
        m = table.axis_id == aid
        a, b, c, d, n, rT, rE = fit_axis(table.angle_rad[m], table.tf[m], table.energy[m],
                                         table.converged[m], min_angle_deg)
        fits.append(AxisFit(int(aid), table.axis[m][0], a, b, c, d, n, int(m.sum()), rT, rE))
    return fits


def summarize_fits(fits: list[AxisFit]) -> dict:
    """Spread of the fitted coefficients over the axes (min, mean, max, std)."""
    out = {"n_axes": len(fits)}
    for k in ("a", "b", "c", "d"):
        v = np.array([getattr(f, k) for f in fits], float)
        v = v[np.isfinite(v)]
        out[k] = ({"min": float(v.min()), "mean": float(v.mean()), "max": float(v.max()),
                   "std": float(v.std())} if len(v) else None)
    return out


def write_fits(fits: list[AxisFit], path: str | Path) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(fits[0].as_dict()), lineterminator="\n")
        w.writeheader()
        for f in fits:
            w.writerow({k: (f"{v:.8g}" if isinstance(v, float) else v) for k, v in f.as_dict().items()})
