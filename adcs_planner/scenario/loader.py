"""A scenario from its YAML file (``config/scenario_default.yaml``); every error names the field.

Degrees in the file, radians inside. Sections: ``orbit`` (altitude, inclination, J2, and either
``raan_deg``/``u0_deg`` or a ``pass_over`` anchor that :func:`~.orbit.design_pass` flies over; default: the
regions' centroid at mid-window), ``window`` (horizon and nodes), ``grid``, ``access``, ``regions``.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .ground import Region
from .model import Scenario
from .orbit import CircularOrbit, design_pass

DEFAULT_SCENARIO = "scenario_default.yaml"

_FIELDS = {
    "": {"name", "orbit", "regions", "window", "grid", "access", "gmst0_deg"},
    "orbit": {"altitude_m", "inclination_deg", "j2", "raan_deg", "u0_deg", "pass_over"},
    "orbit.pass_over": {"lat_deg", "lon_deg", "t_s", "descending"},
    "window": {"horizon_s", "K"},
    "grid": {"n", "spacing_m", "alignment"},
    "access": {"min_elevation_deg", "max_off_nadir_deg"},
    "regions[]": {"name", "lat_deg", "lon_deg", "country", "note"},
}
ALIGNMENTS = ("track", "north")


class _Fields:
    """Typed reads from one mapping of the file; ``where`` is its dotted path for the messages."""

    def __init__(self, data, where: str, source: str, kind: str | None = None):
        self.where, self.source = where, source
        if data is None:
            data = {}
        if not isinstance(data, dict):
            raise ValueError(f"{source}: {where or 'the file'} must be a mapping, got {data!r}")
        unknown = set(data) - _FIELDS[where if kind is None else kind]
        if unknown:
            names = sorted(f"{where}.{k}" if where else str(k) for k in unknown)
            raise ValueError(f"{source}: unknown field(s) {names}")
        self.data = data

    def name(self, key: str) -> str:
        return f"{self.where}.{key}" if self.where else key

    def error(self, key: str, what: str) -> ValueError:
        return ValueError(f"{self.source}: {self.name(key)} {what}")

    def section(self, key: str) -> "_Fields":
        return _Fields(self.data.get(key), self.name(key), self.source)

    def number(self, key: str, default: float | None = None) -> float:
        if key not in self.data:
            if default is None:
                raise self.error(key, "is missing")
            return float(default)
        v = self.data[key]
        if isinstance(v, bool) or not isinstance(v, (int, float, str)):
            raise self.error(key, f"must be a number, got {v!r}")
        try:
            x = float(v)
        except ValueError:
            raise self.error(key, f"must be a number, got {v!r}") from None
        if not math.isfinite(x):
            raise self.error(key, f"must be finite, got {v!r}")
        return x

    def integer(self, key: str, default: int) -> int:
        x = self.number(key, default)
        if x != int(x):
            raise self.error(key, f"must be an integer, got {self.data[key]!r}")
        return int(x)

    def flag(self, key: str, default: bool) -> bool:
        v = self.data.get(key, default)
        if not isinstance(v, bool):
            raise self.error(key, f"must be true or false, got {v!r}")
        return v

    def text(self, key: str, default: str | None = None) -> str:
        if key not in self.data and default is None:
            raise self.error(key, "is missing")
        return str(self.data.get(key, default))


def _regions(data, source: str) -> list[Region]:
    if not isinstance(data, list) or not data:
        raise ValueError(f"{source}: regions must be a non-empty list of {{name, lat_deg, lon_deg}}")
    out = []
    for i, entry in enumerate(data):
        r = _Fields(entry, f"regions[{i}]", source, kind="regions[]")
        out.append(Region(name=r.text("name"), lat=math.radians(r.number("lat_deg")),
                          lon=math.radians(r.number("lon_deg")), country=r.text("country", ""),
                          note=r.text("note", "")))
    return out


def _orbit(o: _Fields, regions: list[Region], horizon: float, gmst0: float) -> CircularOrbit:
    altitude = o.number("altitude_m", 710e3)
    inc = math.radians(o.number("inclination_deg", 98.5))
    if altitude <= 0:
        raise o.error("altitude_m", f"must be > 0, got {altitude:g}")
    if "raan_deg" in o.data:
        orbit = CircularOrbit(altitude=altitude, inc=inc, raan=math.radians(o.number("raan_deg")),
                              u0=math.radians(o.number("u0_deg", 0.0)))
    else:
        anchor = o.section("pass_over")
        if "lat_deg" in anchor.data or "lon_deg" in anchor.data:
            lat_a, lon_a = math.radians(anchor.number("lat_deg")), math.radians(anchor.number("lon_deg"))
        else:   # centroid of the regions
            lat_a = float(np.mean([r.lat for r in regions]))
            lon_a = float(np.mean([r.lon for r in regions]))
        try:
            orbit = design_pass(lat_a, lon_a, anchor.number("t_s", horizon / 2), altitude, inc,
                                descending=anchor.flag("descending", True), gmst0=gmst0)
        except ValueError as exc:
            raise ValueError(f"{o.source}: orbit.pass_over / orbit.inclination_deg: {exc}") from None
    orbit.j2 = o.flag("j2", False)
    return orbit


def scenario_from_dict(data: dict, source: str = "scenario") -> Scenario:
    """Build a :class:`Scenario` from the YAML mapping (see ``config/scenario_default.yaml``)."""
    top = _Fields(data, "", source)
    if "regions" not in top.data:
        raise top.error("regions", "is missing")
    regions = _regions(top.data["regions"], source)
    w, g, a = top.section("window"), top.section("grid"), top.section("access")
    gmst0 = math.radians(top.number("gmst0_deg", 0.0))
    horizon = w.number("horizon_s", 600.0)
    if horizon <= 0:
        raise w.error("horizon_s", f"must be > 0, got {horizon:g}")
    K = w.integer("K", int(round(horizon)) + 1)
    if K < 2:
        raise w.error("K", f"must be >= 2, got {K}")
    n, spacing, alignment = g.integer("n", 11), g.number("spacing_m", 8000.0), g.text("alignment", "track")
    if n < 1:
        raise g.error("n", f"must be >= 1, got {n}")
    if spacing <= 0:
        raise g.error("spacing_m", f"must be > 0, got {spacing:g}")
    if alignment not in ALIGNMENTS:
        raise g.error("alignment", f"must be one of {ALIGNMENTS}, got {alignment!r}")
    orbit = _orbit(top.section("orbit"), regions, horizon, gmst0)
    return Scenario(orbit=orbit, regions=regions, horizon=horizon, K=K, gmst0=gmst0,
                    grid_n=n, grid_spacing=spacing, grid_alignment=alignment,
                    min_elevation=math.radians(a.number("min_elevation_deg", 20.0)),
                    max_off_nadir=math.radians(a.number("max_off_nadir_deg", 55.0)),
                    name=top.text("name", Path(source).stem))


def default_scenario_path() -> Path:
    from ..config import find_config
    return find_config(DEFAULT_SCENARIO)


def load_scenario(path: str | Path | None = None) -> Scenario:
    """Load a scenario YAML (default: ``config/scenario_default.yaml``)."""
    import yaml
    path = Path(path) if path is not None else default_scenario_path()
    with open(path) as fh:
        data = yaml.safe_load(fh)
    return scenario_from_dict(data, source=str(path))


def default_scenario() -> Scenario:
    return load_scenario()
