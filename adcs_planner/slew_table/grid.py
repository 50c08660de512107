"""The slew grid of section V.A: Euler axes on the sphere (Fig. 1) times the paper's rotation angles.

100 equidistributed unit axes (a Fibonacci spiral set) times the 88 angles
``{-180, -175, ..., -15, -10, -9, ..., -1, 1, 2, ..., 10, 15, ..., 180}`` degrees = 8,800 rest-to-rest
Minimum-Time Slews from the identity (eqs. 9-16, q_0 = q^I). A :class:`SlewJob` is one grid point.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..quaternion import axis_angle_to_quat

PRINCIPAL_AXES = np.eye(3)            # body x, y, z (Table 3)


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


def row_key(axis, angle_deg) -> tuple:
    """Identity of a grid point in a table file (rounded so a CSV round trip matches)."""
    return (round(float(axis[0]), 6), round(float(axis[1]), 6), round(float(axis[2]), 6),
            round(float(angle_deg), 6))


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


def grid_jobs(axes: np.ndarray | int = 100, angles_deg: Sequence[float] | None = None) -> list[SlewJob]:
    """All (axis, angle) jobs of the grid, axis-major. ``axes`` is a count (Fibonacci set) or an (n, 3) array."""
    if isinstance(axes, (int, np.integer)):
        axes = fibonacci_axes(int(axes))
    axes = np.asarray(axes, dtype=float).reshape(-1, 3)
    axes = axes / np.linalg.norm(axes, axis=1, keepdims=True)
    angles = paper_angles_deg() if angles_deg is None else np.asarray(angles_deg, dtype=float)
    return [SlewJob(i, tuple(float(c) for c in a), float(th))
            for i, a in enumerate(axes) for th in angles]
