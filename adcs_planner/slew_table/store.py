"""The slew table on disk: one CSV row per solved grid point, appended as results arrive.

A killed run loses at most the row being written (:class:`TableWriter` flushes each line and
:func:`_repair_tail` drops a torn last line); :func:`pending_jobs` resumes by skipping the grid points
already in the file; a retried row supersedes the old one (:func:`latest_rows`) and
:func:`compact_table` rewrites the file with one row per point. :class:`SlewTable` is the file as arrays.
"""
from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable

import numpy as np

from .grid import SlewJob, row_key

TABLE_FILE = "slew_table.csv"
FITS_FILE = "slew_fits.csv"
PRINCIPAL_FILE = "slew_table_principal.csv"

COLUMNS = ("axis_id", "axis_x", "axis_y", "axis_z", "angle_deg", "tf", "energy", "peak_power",
           "converged", "iterations", "solve_time_s")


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


@dataclass
class SlewTable:
    """A table file as arrays, one entry per grid point (the latest row of each)."""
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
