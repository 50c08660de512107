"""Slew tables (attitude paper, section V.A, VI.A, Table 3, Fig. 10).

The space of rotations is gridded by Euler axis and angle: 100 equidistributed unit axes on the sphere
(Fig. 1, a Fibonacci spiral set) times the paper's 88 angles
``{-180, -175, ..., -15, -10, -9, ..., -1, 1, 2, ..., 10, 15, ..., 180}`` degrees = 8,800 rest-to-rest
Minimum-Time Slews from the identity (eqs. 9-16, q_0 = q^I). The runner solves the grid with a process
pool (``concurrent.futures``) or a Dask cluster, appends each result to a CSV as it arrives and skips rows
already in the file (resumable). Per-axis least-squares fits ``T = a theta^b`` and ``E = c theta + d``
(theta in radians, |theta| > 1 deg, Table 3) summarise it; :class:`SlewEstimator` turns the table into a
minimum time and energy for any rotation (it serves the ``EstimateSlew`` service).

No rclpy here.
"""
from __future__ import annotations

import csv
import functools
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable, Sequence

import numpy as np

from .quaternion import axis_angle_to_quat, error_quaternion, quat_to_axis_angle

TABLE_FILE = "slew_table.csv"
FITS_FILE = "slew_fits.csv"
PRINCIPAL_FILE = "slew_table_principal.csv"

COLUMNS = ("axis_id", "axis_x", "axis_y", "axis_z", "angle_deg", "tf", "energy", "peak_power",
           "converged", "iterations", "solve_time_s")

PRINCIPAL_AXES = np.eye(3)            # body x, y, z (Table 3)


# --- the grid (V.A) ----------------------------------------------------------------------------------

def paper_angles_deg() -> np.ndarray:
    """The 88 rotation angles of V.A [deg]: +-{1..10 step 1, 15..180 step 5}, ascending."""
    pos = np.concatenate([np.arange(1, 11), np.arange(15, 181, 5)]).astype(float)   # 10 + 34 = 44
    return np.concatenate([-pos[::-1], pos])


def fibonacci_axes(n: int = 100) -> np.ndarray:
    """``n`` equidistributed unit vectors on the whole sphere (Fig. 1): the Fibonacci spiral lattice.

    Point i sits at height z_i = 1 - (2 i + 1)/n (equal-area bands) and longitude i * golden angle."""
    if n < 1:
        raise ValueError("need at least one axis")
    i = np.arange(n, dtype=float)
    z = 1.0 - (2.0 * i + 1.0) / n
    rho = np.sqrt(np.clip(1.0 - z * z, 0.0, None))
    lon = i * math.pi * (3.0 - math.sqrt(5.0))                                       # golden angle
    return np.column_stack([rho * np.cos(lon), rho * np.sin(lon), z])


@dataclass(frozen=True)
class SlewJob:
    axis_id: int
    axis: tuple                     # unit axis (3,) in the body frame
    angle_deg: float

    @property
    def key(self) -> tuple:
        return row_key(self.axis, self.angle_deg)

    def q_final(self) -> np.ndarray:
        return axis_angle_to_quat(np.asarray(self.axis), math.radians(self.angle_deg))


def row_key(axis, angle_deg) -> tuple:
    """Identity of a grid point in a table file (rounded so a CSV round trip matches)."""
    return (round(float(axis[0]), 6), round(float(axis[1]), 6), round(float(axis[2]), 6),
            round(float(angle_deg), 6))


def grid_jobs(axes: np.ndarray | int = 100, angles_deg: Sequence[float] | None = None) -> list[SlewJob]:
    """All (axis, angle) jobs of the grid, axis-major. ``axes`` is a count (Fibonacci set) or an (n, 3) array."""
    if isinstance(axes, (int, np.integer)):
        axes = fibonacci_axes(int(axes))
    axes = np.asarray(axes, dtype=float).reshape(-1, 3)
    axes = axes / np.linalg.norm(axes, axis=1, keepdims=True)
    angles = paper_angles_deg() if angles_deg is None else np.asarray(angles_deg, dtype=float)
    return [SlewJob(i, tuple(float(c) for c in a), float(th))
            for i, a in enumerate(axes) for th in angles]


# --- one job -----------------------------------------------------------------------------------------

def default_solve(q_initial, q_final, spacecraft=None, K=30, **options):
    """The real solver: :func:`adcs_planner.min_time_slew.solve_min_time_slew` (imported in the worker)."""
    from .min_time_slew import solve_min_time_slew
    return solve_min_time_slew(q_initial, q_final, spacecraft=spacecraft, K=K, **options)


def _get(result, name, default=float("nan")):
    if isinstance(result, dict):
        return result.get(name, default)
    return getattr(result, name, default)


def run_job(job: SlewJob, solve_fn: Callable | None = None, spacecraft=None, K: int = 30,
            options: dict | None = None) -> dict:
    """Solve one grid point from the identity (eq. 15: q_0 = q^I) and return its table row."""
    solve_fn = solve_fn or default_solve
    q0 = np.array([0.0, 0.0, 0.0, 1.0])
    t0 = time.perf_counter()
    try:
        res = solve_fn(q0, job.q_final(), spacecraft=spacecraft, K=K, **(options or {}))
        err = None
    except Exception as exc:                     # a failed solve is a row, not a crashed grid
        res, err = {}, exc
    wall = time.perf_counter() - t0
    row = {"axis_id": job.axis_id, "axis_x": job.axis[0], "axis_y": job.axis[1], "axis_z": job.axis[2],
           "angle_deg": job.angle_deg,
           "tf": float(_get(res, "tf")), "energy": float(_get(res, "energy")),
           "peak_power": float(_get(res, "peak_power")),
           "converged": bool(_get(res, "converged", False)) and err is None,
           "iterations": int(_get(res, "iterations", 0) or 0),
           "solve_time_s": float(_get(res, "solve_time_s", wall))}
    if not math.isfinite(row["solve_time_s"]):
        row["solve_time_s"] = wall
    return row


# --- table file: read, append, resume ----------------------------------------------------------------

def _format_row(row: dict) -> list[str]:
    out = []
    for c in COLUMNS:
        v = row[c]
        if c in ("axis_id", "iterations"):
            out.append(str(int(v)))
        elif c == "converged":
            out.append("1" if v else "0")
        elif c == "angle_deg":
            out.append(f"{float(v):.6g}")
        else:
            out.append(repr(float(v)) if math.isfinite(float(v)) else "nan")
    return out


def _repair_tail(path: Path) -> None:
    """Drop a half-written last line (a killed run) so appended rows start on a fresh line."""
    with open(path, "rb+") as fh:
        fh.seek(0, os.SEEK_END)
        size = fh.tell()
        if size == 0:
            return
        fh.seek(size - 1)
        if fh.read(1) == b"\n":
            return
        fh.seek(0)
        data = fh.read()
        fh.truncate(data.rfind(b"\n") + 1)


def read_rows(path: str | Path) -> list[dict]:
    """Rows of a table file; incomplete or malformed lines (an interrupted write) are skipped."""
    path = Path(path)
    if not path.is_file():
        return []
    rows = []
    with open(path, newline="") as fh:
        reader = csv.reader(fh)
        header = next(reader, None)
        if header is None:
            return []
        idx = {name: header.index(name) for name in COLUMNS if name in header}
        if len(idx) != len(COLUMNS):
            raise ValueError(f"{path}: not a slew table (columns {header})")
        for rec in reader:
            if len(rec) != len(header):
                continue
            try:
                row = {c: float(rec[idx[c]]) for c in COLUMNS}
            except ValueError:
                continue
            row["axis_id"] = int(row["axis_id"])
            row["iterations"] = int(row["iterations"])
            row["converged"] = bool(row["converged"])
            rows.append(row)
    return rows


class TableWriter:
    """Appends rows to a CSV file, one flushed line each (a kill loses at most the row being written)."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fresh = not self.path.is_file() or self.path.stat().st_size == 0
        if not fresh:
            _repair_tail(self.path)
        self._fh = open(self.path, "a", newline="")
        self._csv = csv.writer(self._fh, lineterminator="\n")
        if fresh:
            self._csv.writerow(COLUMNS)
            self._fh.flush()

    def write(self, row: dict) -> None:
        self._csv.writerow(_format_row(row))
        self._fh.flush()

    def close(self) -> None:
        self._fh.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _row_key(r: dict) -> tuple:
    return row_key((r["axis_x"], r["axis_y"], r["axis_z"]), r["angle_deg"])


def latest_rows(rows: list[dict]) -> list[dict]:
    """One row per (axis, angle): a later row (a retry) supersedes an earlier one; file order kept."""
    last = {_row_key(r): i for i, r in enumerate(rows)}
    return [r for i, r in enumerate(rows) if last[_row_key(r)] == i]


def pending_jobs(jobs: Iterable[SlewJob], path: str | Path,
                 retry_unconverged: bool = False) -> tuple[list[SlewJob], int]:
    """Jobs whose (axis, angle) is not in the file yet (or, with ``retry_unconverged``, is there but did
    not converge), and how many are done."""
    rows = latest_rows(read_rows(path))
    done = {_row_key(r) for r in rows if r["converged"] or not retry_unconverged}
    jobs = list(jobs)
    todo = [j for j in jobs if j.key not in done]
    return todo, len(jobs) - len(todo)


def compact_table(path: str | Path) -> int:
    """Rewrite the file with one row per grid point (the latest); atomic. Returns the row count."""
    path = Path(path)
    rows = latest_rows(read_rows(path))
    tmp = path.with_suffix(path.suffix + ".tmp")
    with open(tmp, "w", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(COLUMNS)
        for r in rows:
            w.writerow(_format_row(r))
    os.replace(tmp, path)
    return len(rows)


# --- runners -----------------------------------------------------------------------------------------

@dataclass
class RunSummary:
    path: str
    total: int
    skipped: int                   # already in the file
    computed: int
    converged: int                 # of the computed rows
    wall_s: float
    workers: int | str

    def as_dict(self) -> dict:
        return dict(self.__dict__)


def _iter_serial(jobs, solve_fn, spacecraft, K, options):
    for job in jobs:
        yield run_job(job, solve_fn, spacecraft, K, options)


def _iter_pool(jobs, solve_fn, spacecraft, K, options, workers):
    from concurrent.futures import ProcessPoolExecutor, as_completed
    # long-lived workers: the solver compiles its problem once per process and reuses it
    with ProcessPoolExecutor(max_workers=workers) as ex:
        futures = [ex.submit(run_job, job, solve_fn, spacecraft, K, options) for job in jobs]
        try:
            for fut in as_completed(futures):
                yield fut.result()
        finally:
            for fut in futures:
                fut.cancel()


def _iter_dask(jobs, solve_fn, spacecraft, K, options, address):
    try:
        from dask.distributed import Client, as_completed
    except ImportError:
        raise RuntimeError("--dask needs dask.distributed: pip install 'dask[distributed]' "
                           "(and adcs_planner importable on every worker)") from None
    client = Client(address)
    try:
        futures = client.map(run_job, jobs, solve_fn=solve_fn, spacecraft=spacecraft, K=K,
                             options=options, pure=False)
        for fut in as_completed(futures):
            yield fut.result()
    finally:
        client.close()


def run_grid(out: str | Path, jobs: Sequence[SlewJob] | None = None, *, solve_fn: Callable | None = None,
             spacecraft=None, K: int = 30, options: dict | None = None, workers: int | None = None,
             dask_address: str | None = None, show_progress: bool = True,
             retry_unconverged: bool = False) -> RunSummary:
    """Solve every job not yet in ``out`` and append its row as it arrives.

    ``workers``: None = one per core; 0 = in this process (no pool). ``dask_address`` (``tcp://host:port``)
    sends the jobs to a Dask distributed scheduler instead. ``solve_fn`` must be picklable (a module-level
    function) for the pool; default: the real Minimum-Time Slew solver. ``retry_unconverged`` also re-solves
    rows that did not converge (e.g. after a solver fix); the retried rows supersede the old ones."""
    jobs = grid_jobs() if jobs is None else list(jobs)
    todo, skipped = pending_jobs(jobs, out, retry_unconverged)
    if workers is None:
        workers = os.cpu_count() or 1
    t0 = time.perf_counter()
    n_conv = 0
    n_done = 0
    if dask_address:
        it, who = _iter_dask(todo, solve_fn, spacecraft, K, options, dask_address), f"dask {dask_address}"
    elif workers <= 0 or not todo:
        it, who = _iter_serial(todo, solve_fn, spacecraft, K, options), 0
    else:
        it, who = _iter_pool(todo, solve_fn, spacecraft, K, options, min(workers, len(todo))), workers
    bar = None
    if show_progress:
        from spacecraft_gnc.cli.common import progress    # tqdm on stderr
        bar = progress(total=len(todo), desc="slew table")
    with TableWriter(out) as writer:
        try:
            for row in it:
                writer.write(row)
                n_done += 1
                n_conv += bool(row["converged"])
                if bar is not None:
                    bar.update(1)
        finally:
            if bar is not None:
                bar.close()
            if hasattr(it, "close"):
                it.close()
    if retry_unconverged and n_done:
        compact_table(out)
    return RunSummary(str(out), len(jobs), skipped, n_done, n_conv, time.perf_counter() - t0, who)


# --- the table as arrays -----------------------------------------------------------------------------

@dataclass
class SlewTable:
    axis_id: np.ndarray            # (N,) int
    axis: np.ndarray               # (N, 3)
    angle_deg: np.ndarray          # (N,) signed
    tf: np.ndarray                 # (N,) [s]
    energy: np.ndarray             # (N,) [J]
    peak_power: np.ndarray         # (N,) [W]
    converged: np.ndarray          # (N,) bool
    iterations: np.ndarray         # (N,) int
    solve_time_s: np.ndarray       # (N,) [s]
    source: str = ""

    @classmethod
    def from_rows(cls, rows: list[dict], source: str = "") -> "SlewTable":
        if not rows:
            raise ValueError(f"{source or 'slew table'}: no rows")
        col = {c: np.array([r[c] for r in rows]) for c in COLUMNS}
        return cls(axis_id=col["axis_id"].astype(int),
                   axis=np.column_stack([col["axis_x"], col["axis_y"], col["axis_z"]]).astype(float),
                   angle_deg=col["angle_deg"].astype(float), tf=col["tf"].astype(float),
                   energy=col["energy"].astype(float), peak_power=col["peak_power"].astype(float),
                   converged=col["converged"].astype(bool), iterations=col["iterations"].astype(int),
                   solve_time_s=col["solve_time_s"].astype(float), source=source)

    @classmethod
    def from_csv(cls, path: str | Path) -> "SlewTable":
        return cls.from_rows(latest_rows(read_rows(path)), source=str(path))

    def __len__(self) -> int:
        return len(self.tf)

    @property
    def angle_rad(self) -> np.ndarray:
        return np.radians(self.angle_deg)

    def axis_ids(self) -> np.ndarray:
        return np.unique(self.axis_id)


# --- fits (Table 3) ----------------------------------------------------------------------------------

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


# --- estimator ---------------------------------------------------------------------------------------

@dataclass
class SlewEstimate:
    t_min_s: float
    energy_J: float
    method: str                    # how it was estimated
    axis: np.ndarray               # Euler axis of the relative rotation (body frame of q_from)
    angle_rad: float               # its angle, 0..pi
    neighbours: list = field(default_factory=list)   # [(axis_id, sense, weight), ...]
    success: bool = True

    def as_dict(self) -> dict:
        return {"success": self.success, "t_min_s": self.t_min_s, "energy_J": self.energy_J,
                "method": self.method,
                "axis": [float(v) for v in self.axis], "angle_rad": self.angle_rad,
                "angle_deg": math.degrees(self.angle_rad),
                "neighbours": [{"axis_id": int(i), "sense": int(s), "weight": float(w)}
                               for i, s, w in self.neighbours]}


def relative_rotation(q_from, q_to) -> tuple[np.ndarray, np.ndarray]:
    """Axis (body frame of q_from) and angle in [0, pi] of the rotation q_rel = q_from^+ q_to (eq. 8).

    A rest-to-rest slew q_from -> q_to is the slew q^I -> q_rel (q_to = q_from (x) q_rel, and left
    multiplication by a constant quaternion leaves the kinematics of eq. 10 unchanged)."""
    return quat_to_axis_angle(error_quaternion(np.asarray(q_from, float), np.asarray(q_to, float)))


def _fill_gaps(x: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """Fill NaN entries of each row of Y by linear interpolation in x over that row's finite entries."""
    Y = Y.copy()
    for i in range(Y.shape[0]):
        ok = np.isfinite(Y[i])
        if ok.all() or not ok.any():
            continue
        Y[i, ~ok] = np.interp(x[~ok], x[ok], Y[i, ok])
    return Y


class SlewEstimator:
    """Minimum slew time and energy for any rotation, from a slew table.

    A row (axis n, signed angle theta) is the rotation (sign(theta) n, |theta|), so the table gives
    2 x n_axes directions on the sphere, each with the positive angle magnitudes of the grid. For a query
    rotation (axis e, angle phi):
      - directions: spherical barycentric weights in the triangle of the directions' convex hull
        (a spherical Delaunay triangulation) that contains e, i.e. the 3 nearest surrounding axes;
      - angles: along each direction, time is interpolated linearly in sqrt(theta) (T ~ a theta^0.5,
        Table 3) and energy linearly in theta (E ~ c theta + d), with T = E = 0 at theta = 0;
    Both are exact on grid points and continuous between neighbours; theta = pi is the largest grid angle.
    Rows that did not converge are replaced by interpolation along their direction. ``method='fit'``
    blends the per-direction fits of Table 3 with the same weights instead.
    """

    def __init__(self, table: SlewTable):
        self.table = table
        conv = table.converged & np.isfinite(table.tf) & np.isfinite(table.energy)
        sense = np.where(table.angle_deg < 0, -1, 1)
        mag = np.round(np.abs(table.angle_deg), 6)
        self.mags_deg = np.unique(mag[mag > 0])
        keys = sorted({(int(a), int(s)) for a, s in zip(table.axis_id, sense)})
        index = {k: i for i, k in enumerate(keys)}
        self.dir_keys = keys                                   # [(axis_id, sense)]
        D = np.zeros((len(keys), 3))
        T = np.full((len(keys), len(self.mags_deg)), np.nan)
        E = np.full_like(T, np.nan)
        col = np.searchsorted(self.mags_deg, mag)
        for r in range(len(table)):
            if mag[r] == 0:
                continue
            i = index[(int(table.axis_id[r]), int(sense[r]))]
            D[i] = sense[r] * table.axis[r]
            if conv[r]:
                T[i, col[r]], E[i, col[r]] = table.tf[r], table.energy[r]
        self.directions = D / np.linalg.norm(D, axis=1, keepdims=True)
        self._mags = np.radians(self.mags_deg)
        # grid with theta = 0 prepended: T(0) = E(0) = 0
        self._x_T = np.concatenate([[0.0], np.sqrt(self._mags)])
        self._x_E = np.concatenate([[0.0], self._mags])
        zero = np.zeros((len(keys), 1))
        self._T = _fill_gaps(self._x_T, np.hstack([zero, T]))
        self._E = _fill_gaps(self._x_E, np.hstack([zero, E]))
        self.n_missing = int(np.isnan(T).sum())
        usable = np.isfinite(self._T).all(axis=1) & np.isfinite(self._E).all(axis=1)
        if not usable.any():
            raise ValueError(f"{table.source or 'slew table'}: no converged rows to estimate from")
        self._usable = usable
        self._build_triangulation()
        self._fits = None

    # construction helpers
    def _build_triangulation(self) -> None:
        from scipy.spatial import ConvexHull
        P = self.directions[self._usable]
        self._tri_ids = np.flatnonzero(self._usable)
        if len(P) >= 4:
            hull = ConvexHull(P)
            simplices = hull.simplices                       # (F, 3) indices into P
            M = np.transpose(P[simplices], (0, 2, 1))        # columns = the 3 vertices
            self._simplices = simplices
            self._Minv = np.linalg.inv(M)
        else:
            self._simplices = None

    @classmethod
    def from_file(cls, path: str | Path) -> "SlewEstimator":
        return cls(SlewTable.from_csv(path))

    # weights over directions
    def _direction_weights(self, e: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Indices (into directions) and weights of the surrounding triangle for each unit axis e (N, 3)."""
        if self._simplices is None:                          # too few directions: nearest only
            nearest = np.argmax(e @ self.directions[self._tri_ids].T, axis=1)
            return self._tri_ids[nearest][:, None], np.ones((len(e), 1))
        lam = np.einsum("fij,nj->nfi", self._Minv, e)        # barycentric (unnormalized) per facet
        best = np.argmax(lam.min(axis=2), axis=1)            # the facet the ray passes through
        w = np.clip(lam[np.arange(len(e)), best], 0.0, None)
        w = w / w.sum(axis=1, keepdims=True)
        return self._tri_ids[self._simplices[best]], w

    def _interp_angle(self, X: np.ndarray, Y: np.ndarray, x: np.ndarray, idx: np.ndarray) -> np.ndarray:
        """Y[idx[n, k]] interpolated at x[n] along the common grid X (linear; clamped at the ends)."""
        j = np.clip(np.searchsorted(X, x, side="right") - 1, 0, len(X) - 2)
        s = np.clip((x - X[j]) / (X[j + 1] - X[j]), 0.0, 1.0)[:, None]
        return (1.0 - s) * Y[idx, j[:, None]] + s * Y[idx, j[:, None] + 1]

    def fits(self) -> np.ndarray:
        """Per-direction (a, b, c, d) of Table 3 (computed on first use)."""
        if self._fits is None:
            F = np.full((len(self.directions), 4), np.nan)
            for i in np.flatnonzero(self._usable):
                a, b, c, d, *_ = fit_axis(self._mags, self._T[i, 1:], self._E[i, 1:])
                F[i] = (a, b, c, d)
            self._fits = F
        return self._fits

    def estimate_axis_angle(self, axis, angle_rad, method: str = "table") -> tuple[np.ndarray, np.ndarray, tuple]:
        """Vectorized core: time and energy for rotations (axis (N, 3), angle (N,) in [0, pi])."""
        e = np.atleast_2d(np.asarray(axis, float))
        e = e / np.linalg.norm(e, axis=1, keepdims=True)
        th = np.clip(np.atleast_1d(np.asarray(angle_rad, float)), 0.0, math.pi)
        idx, w = self._direction_weights(e)
        if method == "table":
            T = np.sum(w * self._interp_angle(self._x_T, self._T, np.sqrt(th), idx), axis=1)
            E = np.sum(w * self._interp_angle(self._x_E, self._E, th, idx), axis=1)
        elif method == "fit":
            F = self.fits()[idx]                                              # (N, k, 4)
            T = np.sum(w * F[..., 0] * th[:, None] ** F[..., 1], axis=1)      # T = a theta^b
            E = np.sum(w * np.clip(F[..., 2] * th[:, None] + F[..., 3], 0.0, None), axis=1)  # E = c theta + d
        else:
            raise ValueError(f"unknown method {method!r} (table or fit)")
        zero = th <= 0.0
        T, E = np.where(zero, 0.0, T), np.where(zero, 0.0, E)
        return T, E, (idx, w)

    def estimate_detailed(self, q_from, q_to, method: str = "table") -> SlewEstimate:
        """Minimum rest-to-rest slew time [s] and ADCS energy [J] from q_from to q_to, and how."""
        e, th = relative_rotation(q_from, q_to)
        th = float(th)
        if th < 1e-12:
            return SlewEstimate(0.0, 0.0, "zero rotation (same orientation)", np.asarray(e, float), 0.0)
        T, E, (idx, w) = self.estimate_axis_angle(e, th, method)
        n_dir = int(np.count_nonzero(w[0] > 1e-12))
        if method == "table":
            how = (f"table interpolation over {n_dir} nearest axes (spherical barycentric) and neighbouring "
                   f"angles (time linear in sqrt(theta), energy linear in theta)")
        else:
            how = f"fit T = a*theta^b, E = c*theta + d blended over {n_dir} nearest axes"
        if th < self._mags[0]:
            how += f"; below the smallest grid angle ({self.mags_deg[0]:g} deg), scaled towards 0"
        neighbours = [(self.dir_keys[i][0], self.dir_keys[i][1], float(wi))
                      for i, wi in zip(idx[0], w[0]) if wi > 1e-12]
        return SlewEstimate(float(T[0]), float(E[0]), how, np.asarray(e, float), th, neighbours)

    def estimate(self, q_from, q_to, method: str = "table") -> tuple[float, float]:
        """(t_min_s, energy_J) for the rest-to-rest slew q_from -> q_to (scalar-last quaternions)."""
        r = self.estimate_detailed(q_from, q_to, method)
        return r.t_min_s, r.energy_J


def default_table_path(name: str = TABLE_FILE) -> Path:
    """The packaged table: the source tree's config/, then the installed share/spacecraft_gnc/config
    (the project's one lookup rule, :mod:`adcs_planner.config`)."""
    from .config import find_config
    return find_config(name)


@functools.lru_cache(maxsize=1)
def default_estimator() -> SlewEstimator:
    """The estimator over the committed ``config/slew_table.csv`` (loaded once per process)."""
    return SlewEstimator.from_file(default_table_path())


def estimate_slew(q_from, q_to, exact: bool = False, estimator: SlewEstimator | None = None,
                  spacecraft=None, K: int = 30) -> SlewEstimate:
    """What the ``EstimateSlew`` service answers: from the table, or (``exact``) by solving eqs. 9-16.

    Fields map to the response: slew_time = t_min_s, energy = energy_J, rotation_angle = angle_rad,
    method = method; an exact solve that does not converge says so in ``method`` (success = False)."""
    if not exact:
        return (estimator or default_estimator()).estimate_detailed(q_from, q_to)
    from .min_time_slew import solve_min_time_slew
    axis, angle = relative_rotation(q_from, q_to)
    if float(angle) < 1e-12:
        return SlewEstimate(0.0, 0.0, "zero rotation (same orientation)", np.asarray(axis, float), 0.0)
    r = solve_min_time_slew(q_from, q_to, spacecraft=spacecraft, K=K, verify=False)
    how = (f"exact Minimum-Time Slew solve (PTR, K={K}, {r.iterations} iterations, "
           f"{'converged' if r.converged else 'NOT converged: ' + str(r.status)})")
    return SlewEstimate(float(r.tf), float(r.energy), how, np.asarray(axis, float), float(angle),
                        success=bool(r.converged))


# --- plots (Fig. 10, Fig. 1) -------------------------------------------------------------------------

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
