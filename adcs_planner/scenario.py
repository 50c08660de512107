"""The remote-sensing scenario of the attitude paper (sections V.B, VI.B): one satellite, ground regions,
access, and the desired pointing attitudes that a schedule samples.

- Orbit: circular (Kepler; secular J2 drift of the node and argument of latitude optional), default 710 km
  altitude, 98.5 deg inclination (Sun-synchronous, section V.B). Earth-centred inertial (ECI) frame;
  the Earth-fixed frame (ECEF) turns about ECI z at the sidereal rate, ECEF = R_z(-theta_g(t)) ECI.
- Ground regions: each an ``n x n`` grid of ground points (GPs) centred on a city, rows along the local
  ground-track direction (``grid_alignment: track``) or north (``north``), ``spacing`` metres apart.
- Access: a GP is observable when its elevation seen from the ground is >= ``min_elevation`` and the
  off-nadir angle of the line of sight seen from the satellite is <= ``max_off_nadir``.
- Pointing frame (section V.B): body z along the line of sight to the GP, body x in the orbital plane
  towards the direction of motion, y = z x x. Its orientation w.r.t. ECI is the desired quaternion
  (scalar-last, body -> inertial, the convention of :mod:`adcs_planner.quaternion`).

Everything is vectorized: all GPs at all schedule nodes at once. SI units (m, s, rad) inside; degrees only
in the YAML file and the report. Times are seconds from the window start (schedule t = 0).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .quaternion import dcm_to_quat, quat_continuous

MU_EARTH = 3.986004418e14        # [m^3/s^2]
R_EARTH = 6378137.0              # [m] WGS-84 equatorial radius
F_EARTH = 1.0 / 298.257223563    # WGS-84 flattening
OMEGA_EARTH = 7.2921150e-5       # [rad/s] sidereal rotation rate
J2_EARTH = 1.08262668e-3
OMEGA_SUN = 2.0 * math.pi / (365.2421897 * 86400.0)   # [rad/s] mean motion of the Sun (SSO node rate)

DEFAULT_SCENARIO = "scenario_default.yaml"


# --- frames ------------------------------------------------------------------------------------------

def rot_z(angle) -> np.ndarray:
    """Rotation matrices about z, (..., 3, 3), active (rotates vectors by +angle)."""
    a = np.asarray(angle, dtype=float)
    c, s = np.cos(a), np.sin(a)
    z, o = np.zeros_like(a), np.ones_like(a)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)


def geodetic_to_ecef(lat, lon, h=0.0) -> np.ndarray:
    """WGS-84 geodetic latitude/longitude [rad] and height [m] -> ECEF position (..., 3) [m]."""
    lat, lon, h = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (lat, lon, h)))
    e2 = F_EARTH * (2.0 - F_EARTH)
    n = R_EARTH / np.sqrt(1.0 - e2 * np.sin(lat) ** 2)
    return np.stack([(n + h) * np.cos(lat) * np.cos(lon),
                     (n + h) * np.cos(lat) * np.sin(lon),
                     (n * (1.0 - e2) + h) * np.sin(lat)], axis=-1)


def geodetic_up(lat, lon) -> np.ndarray:
    """Unit ellipsoid normal (local up) in ECEF."""
    lat, lon = np.broadcast_arrays(np.asarray(lat, float), np.asarray(lon, float))
    return np.stack([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)], axis=-1)


def ecef_to_eci(r_ecef, t, gmst0: float = 0.0) -> np.ndarray:
    """ECEF vectors (..., 3) at times t -> ECI: r_eci = R_z(theta_g(t)) r_ecef, theta_g = gmst0 + w_E t."""
    R = rot_z(gmst0 + OMEGA_EARTH * np.asarray(t, dtype=float))
    return np.einsum("...ij,...j->...i", R, r_ecef)


def eci_to_ecef(r_eci, t, gmst0: float = 0.0) -> np.ndarray:
    R = rot_z(-(gmst0 + OMEGA_EARTH * np.asarray(t, dtype=float)))
    return np.einsum("...ij,...j->...i", R, r_eci)


def ecef_to_latlon(r_ecef) -> tuple[np.ndarray, np.ndarray]:
    """Geocentric->geodetic latitude (Bowring, one step is plenty on the surface) and longitude [rad]."""
    r = np.asarray(r_ecef, dtype=float)
    x, y, z = r[..., 0], r[..., 1], r[..., 2]
    p = np.hypot(x, y)
    e2 = F_EARTH * (2.0 - F_EARTH)
    b = R_EARTH * (1.0 - F_EARTH)
    ep2 = e2 / (1.0 - e2)
    th = np.arctan2(z * R_EARTH, p * b)
    lat = np.arctan2(z + ep2 * b * np.sin(th) ** 3, p - e2 * R_EARTH * np.cos(th) ** 3)
    return lat, np.arctan2(y, x)


# --- orbit -------------------------------------------------------------------------------------------

def sso_inclination(altitude: float) -> float:
    """Inclination [rad] of the circular Sun-synchronous orbit at ``altitude`` [m] (secular J2 node rate
    -3/2 n J2 (R/a)^2 cos i equal to the Sun's mean motion)."""
    a = R_EARTH + altitude
    n = math.sqrt(MU_EARTH / a ** 3)
    return math.acos(-OMEGA_SUN / (1.5 * n * J2_EARTH * (R_EARTH / a) ** 2))


@dataclass
class CircularOrbit:
    """Circular orbit: radius ``a``, inclination ``inc``, node ``raan``, argument of latitude ``u0`` at t = 0."""
    altitude: float = 710e3            # [m]
    inc: float = math.radians(98.5)    # [rad]
    raan: float = 0.0                  # [rad]
    u0: float = 0.0                    # [rad] argument of latitude at t = 0
    j2: bool = False                   # secular J2 rates of raan and u

    @property
    def a(self) -> float:
        return R_EARTH + self.altitude

    @property
    def n(self) -> float:
        """Mean motion [rad/s] (Kepler)."""
        return math.sqrt(MU_EARTH / self.a ** 3)

    @property
    def period(self) -> float:
        return 2.0 * math.pi / self.n

    def rates(self) -> tuple[float, float]:
        """(d raan/dt, d u/dt) [rad/s], with the secular J2 terms when ``j2``."""
        if not self.j2:
            return 0.0, self.n
        k = 1.5 * self.n * J2_EARTH * (R_EARTH / self.a) ** 2
        ci = math.cos(self.inc)
        return -k * ci, self.n + k * (2.0 - 2.5 * math.sin(self.inc) ** 2) + k * (1.0 - 1.5 * math.sin(self.inc) ** 2)

    def state(self, t) -> tuple[np.ndarray, np.ndarray]:
        """ECI position [m] and velocity [m/s], shapes (..., 3), at times ``t`` [s]."""
        t = np.asarray(t, dtype=float)
        d_raan, d_u = self.rates()
        raan = self.raan + d_raan * t
        u = self.u0 + d_u * t
        ci, si = math.cos(self.inc), math.sin(self.inc)
        P = np.stack([np.cos(raan), np.sin(raan), np.zeros_like(raan)], -1)            # node direction
        Q = np.stack([-ci * np.sin(raan), ci * np.cos(raan), np.full_like(raan, si)], -1)
        cu, su = np.cos(u)[..., None], np.sin(u)[..., None]
        r = self.a * (cu * P + su * Q)
        v = self.a * d_u * (-su * P + cu * Q)
        if self.j2:                                                     # node drift (small) term
            v = v + np.cross(np.array([0.0, 0.0, d_raan]), r)
        return r, v


def design_pass(lat, lon, t_anchor: float, altitude: float, inc: float, descending: bool = True,
                gmst0: float = 0.0) -> CircularOrbit:
    """The circular orbit whose sub-satellite point is geocentric (lat, lon) [rad] at ``t_anchor`` [s],
    on a descending (or ascending) pass: sin(lat) = sin(i) sin(u) fixes u; the node then follows from the
    right ascension of the anchor, alpha = raan + atan2(cos i sin u, cos u) = lon + theta_g(t_anchor)."""
    s = math.sin(lat) / math.sin(inc)
    if abs(s) > 1.0:
        raise ValueError("design_pass: latitude not reachable with this inclination")
    u = math.asin(s)
    if descending:
        u = math.pi - u
    alpha = lon + gmst0 + OMEGA_EARTH * t_anchor
    raan = alpha - math.atan2(math.cos(inc) * math.sin(u), math.cos(u))
    orbit = CircularOrbit(altitude=altitude, inc=inc, raan=raan % (2 * math.pi))
    orbit.u0 = u - orbit.n * t_anchor
    return orbit


# --- ground regions ------------------------------------------------------------------------------------

@dataclass
class Region:
    name: str
    lat: float                        # [rad] geodetic, grid centre
    lon: float                        # [rad]
    country: str = ""
    note: str = ""


def grid_offsets(n: int, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """(row, col) in-plane offsets [m] of an n x n grid centred on 0, flattened row-major: index = row*n + col."""
    c = (np.arange(n) - (n - 1) / 2.0) * spacing
    rows, cols = np.meshgrid(c, c, indexing="ij")
    return rows.ravel(), cols.ravel()


def local_grid_latlon(lat0, lon0, heading, n: int, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """Geodetic lat/lon [rad] of an n x n grid centred on (lat0, lon0). Rows (first index) advance along
    ``heading`` (rad from north, clockwise), columns to its right. Small-offset local tangent plane."""
    along, cross = grid_offsets(n, spacing)
    north = along * math.cos(heading) - cross * math.sin(heading)
    east = along * math.sin(heading) + cross * math.cos(heading)
    e2 = F_EARTH * (2.0 - F_EARTH)
    sl = math.sin(lat0)
    rm = R_EARTH * (1 - e2) / (1 - e2 * sl * sl) ** 1.5                       # meridian radius
    rn = R_EARTH / math.sqrt(1 - e2 * sl * sl)                                # prime vertical radius
    return lat0 + north / rm, lon0 + east / (rn * math.cos(lat0))


# --- the scenario --------------------------------------------------------------------------------------

@dataclass
class Scenario:
    orbit: CircularOrbit
    regions: list[Region]
    horizon: float = 600.0            # [s] window length (t_f of the pointing problem)
    K: int = 601                      # nodes (1-s samples)
    gmst0: float = 0.0                # [rad] Greenwich sidereal angle at t = 0
    grid_n: int = 11
    grid_spacing: float = 8000.0      # [m]
    grid_alignment: str = "track"     # "track" | "north"
    min_elevation: float = math.radians(20.0)
    max_off_nadir: float = math.radians(55.0)
    name: str = "scenario"
    _gp: dict = field(default_factory=dict, repr=False)

    # -- time ---------------------------------------------------------------------------------------
    @property
    def times(self) -> np.ndarray:
        return np.linspace(0.0, self.horizon, self.K)

    @property
    def dt(self) -> float:
        return self.horizon / (self.K - 1)

    def sat_state(self, t=None) -> tuple[np.ndarray, np.ndarray]:
        return self.orbit.state(self.times if t is None else t)

    def subsatellite_latlon(self, t=None) -> tuple[np.ndarray, np.ndarray]:
        t = self.times if t is None else np.asarray(t, float)
        r, _ = self.orbit.state(t)
        return ecef_to_latlon(eci_to_ecef(r, t, self.gmst0))

    # -- ground points ------------------------------------------------------------------------------
    def _track_heading(self, region: Region) -> float:
        """Ground-track heading [rad from north] at the region's time of closest approach (Earth-fixed)."""
        t = np.linspace(-self.horizon, 2 * self.horizon, 3 * int(self.horizon) + 1)
        c = geodetic_to_ecef(region.lat, region.lon)
        r, _ = self.orbit.state(t)
        r_f = eci_to_ecef(r, t, self.gmst0)
        k = int(np.argmin(np.linalg.norm(r_f - c * (np.linalg.norm(r_f, axis=-1, keepdims=True)
                                                      / np.linalg.norm(c)), axis=-1)))
        k = min(max(k, 1), len(t) - 2)
        lat, lon = ecef_to_latlon(r_f[[k - 1, k + 1]])
        dn = lat[1] - lat[0]
        de = (lon[1] - lon[0]) * math.cos(lat[0])
        return math.atan2(de, dn)

    def region_headings(self) -> np.ndarray:
        if self.grid_alignment == "north":
            return np.zeros(len(self.regions))
        if self.grid_alignment != "track":
            raise ValueError(f"scenario: grid_alignment must be 'track' or 'north', not {self.grid_alignment!r}")
        return np.array([self._track_heading(rg) for rg in self.regions])

    def ground_points(self) -> dict:
        """All GPs: ``lat, lon`` [rad], ``ecef`` (N, 3), ``up`` (N, 3), ``region`` (N,) index, ``row``,
        ``col`` (grid indices; rows along ``grid_alignment``), ``index`` (within the region)."""
        if self._gp:
            return self._gp
        n = self.grid_n
        lats, lons, reg = [], [], []
        for i, (rg, hd) in enumerate(zip(self.regions, self.region_headings())):
            la, lo = local_grid_latlon(rg.lat, rg.lon, hd, n, self.grid_spacing)
            lats.append(la)
            lons.append(lo)
            reg.append(np.full(n * n, i))
        lat, lon = np.concatenate(lats), np.concatenate(lons)
        idx = np.tile(np.arange(n * n), len(self.regions))
        self._gp = {"lat": lat, "lon": lon, "ecef": geodetic_to_ecef(lat, lon), "up": geodetic_up(lat, lon),
                    "region": np.concatenate(reg), "index": idx, "row": idx // n, "col": idx % n}
        return self._gp

    @property
    def n_points(self) -> int:
        return len(self.ground_points()["lat"])

    def gp_label(self, i: int) -> str:
        gp = self.ground_points()
        rg = self.regions[int(gp["region"][i])].name
        return f"{rg}/r{int(gp['row'][i]):02d}c{int(gp['col'][i]):02d}"

    def gp_eci(self, t=None, points=None) -> np.ndarray:
        """ECI positions (N, T, 3) of GPs ``points`` (default all) at times ``t`` (Earth rotation)."""
        t = self.times if t is None else np.atleast_1d(np.asarray(t, float))
        gp = self.ground_points()
        sel = slice(None) if points is None else np.asarray(points)
        R = rot_z(self.gmst0 + OMEGA_EARTH * t)                                 # (T, 3, 3)
        return np.transpose(R @ gp["ecef"][sel].T, (2, 0, 1))

    # -- geometry at nodes --------------------------------------------------------------------------
    def geometry(self, t=None, points=None) -> dict:
        """Lines of sight and access for GPs x times: ``los`` unit (N, T, 3), ``range`` (N, T) [m],
        ``off_nadir`` and ``elevation`` (N, T) [rad], ``access`` (N, T) bool."""
        t = self.times if t is None else np.atleast_1d(np.asarray(t, float))
        r, _ = self.orbit.state(t)                                              # (T, 3)
        g = self.gp_eci(t, points)                                              # (N, T, 3)
        d = g - r[None]
        rng = np.linalg.norm(d, axis=-1)
        los = d / rng[..., None]
        nadir = -r / np.linalg.norm(r, axis=-1, keepdims=True)
        off = np.arccos(np.clip(np.sum(los * nadir[None], axis=-1), -1.0, 1.0))
        gp = self.ground_points()
        up = gp["up"] if points is None else gp["up"][np.asarray(points)]
        up_i = np.transpose(rot_z(self.gmst0 + OMEGA_EARTH * t) @ up.T, (2, 0, 1))
        elev = np.arcsin(np.clip(-np.sum(los * up_i, axis=-1), -1.0, 1.0))
        access = (elev >= self.min_elevation) & (off <= self.max_off_nadir)
        return {"los": los, "range": rng, "off_nadir": off, "elevation": elev, "access": access}

    def access(self, t=None, points=None) -> np.ndarray:
        return self.geometry(t, points)["access"]

    def pointing_quaternions(self, t=None, points=None) -> np.ndarray:
        """Desired attitudes (N, T, 4) of the pointing frame towards each GP at each time (section V.B)."""
        t = self.times if t is None else np.atleast_1d(np.asarray(t, float))
        r, v = self.orbit.state(t)
        los = self.geometry(t, points)["los"]
        return pointing_frame_quaternion(los, r[None], v[None])

    def window(self) -> tuple[float, float]:
        """First and last node times at which any GP is accessible."""
        acc = self.access().any(axis=0)
        if not acc.any():
            return float("nan"), float("nan")
        k = np.flatnonzero(acc)
        return float(self.times[k[0]]), float(self.times[k[-1]])

    def region_access(self) -> list[tuple[float, float, float]]:
        """Per region: (first access, time of smallest off-nadir angle to the centre point, last access) [s];
        NaNs when never accessible in the window."""
        gp = self.ground_points()
        geo = self.geometry()
        out = []
        for i in range(len(self.regions)):
            m = gp["region"] == i
            acc = geo["access"][m].any(axis=0)
            centre = np.flatnonzero(m & (gp["index"] == (self.grid_n ** 2) // 2))[0]
            k_tca = int(np.argmin(geo["off_nadir"][centre]))
            if acc.any():
                k = np.flatnonzero(acc)
                out.append((float(self.times[k[0]]), float(self.times[k_tca]), float(self.times[k[-1]])))
            else:
                out.append((float("nan"), float(self.times[k_tca]), float("nan")))
        return out


def pointing_frame(los, r, v) -> np.ndarray:
    """Pointing-frame axes as DCM columns (..., 3, 3): z = line of sight, x = in the orbital plane
    (perpendicular to z and to the orbit normal h = r x v) towards the motion, y = z x x (section V.B)."""
    los, r, v = np.broadcast_arrays(np.asarray(los, float), np.asarray(r, float), np.asarray(v, float))
    z = los / np.linalg.norm(los, axis=-1, keepdims=True)
    h = np.cross(r, v)
    x = np.cross(z, h)                       # perpendicular to h (in plane) and to z
    x = x / np.linalg.norm(x, axis=-1, keepdims=True)
    x = np.where(np.sum(x * v, axis=-1, keepdims=True) < 0.0, -x, x)
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=-1)


def pointing_frame_quaternion(los, r, v) -> np.ndarray:
    """The pointing frame's ECI quaternion (scalar-last, body -> ECI), sign-continuous along axis -2."""
    q = dcm_to_quat(pointing_frame(los, r, v))
    return quat_continuous(q, axis=-2) if q.ndim >= 2 else q


# --- configuration -------------------------------------------------------------------------------------

def default_scenario_path() -> Path:
    from .config import find_config
    return find_config(DEFAULT_SCENARIO)


_KNOWN = {"name", "orbit", "regions", "window", "grid", "access", "gmst0_deg"}


def scenario_from_dict(data: dict, source: str = "scenario") -> Scenario:
    """Build a :class:`Scenario` from the YAML mapping (see ``config/scenario_default.yaml``)."""
    if not isinstance(data, dict):
        raise ValueError(f"{source}: expected a mapping")
    unknown = set(data) - _KNOWN
    if unknown:
        raise ValueError(f"{source}: unknown field(s) {sorted(unknown)}")
    try:
        regions = [Region(name=str(r["name"]), lat=math.radians(float(r["lat_deg"])),
                          lon=math.radians(float(r["lon_deg"])), country=str(r.get("country", "")),
                          note=str(r.get("note", ""))) for r in data["regions"]]
    except (KeyError, TypeError, ValueError) as exc:
        raise ValueError(f"{source}: bad 'regions' entry ({exc})") from None
    if not regions:
        raise ValueError(f"{source}: at least one region is needed")
    o = data.get("orbit", {})
    w = data.get("window", {})
    g = data.get("grid", {})
    a = data.get("access", {})
    gmst0 = math.radians(float(data.get("gmst0_deg", 0.0)))
    altitude = float(o.get("altitude_m", 710e3))
    inc = math.radians(float(o.get("inclination_deg", 98.5)))
    horizon = float(w.get("horizon_s", 600.0))
    K = int(w.get("K", int(round(horizon)) + 1))
    if K < 2 or horizon <= 0:
        raise ValueError(f"{source}: window needs horizon_s > 0 and K >= 2")
    if "raan_deg" in o:
        orbit = CircularOrbit(altitude=altitude, inc=inc, raan=math.radians(float(o["raan_deg"])),
                              u0=math.radians(float(o.get("u0_deg", 0.0))))
    else:
        anchor = o.get("pass_over", {})
        if "lat_deg" in anchor:
            lat_a, lon_a = math.radians(float(anchor["lat_deg"])), math.radians(float(anchor["lon_deg"]))
        else:   # centroid of the regions
            lat_a = float(np.mean([r.lat for r in regions]))
            lon_a = float(np.mean([r.lon for r in regions]))
        orbit = design_pass(lat_a, lon_a, float(anchor.get("t_s", horizon / 2)), altitude, inc,
                            descending=bool(anchor.get("descending", True)), gmst0=gmst0)
    orbit.j2 = bool(o.get("j2", False))
    return Scenario(orbit=orbit, regions=regions, horizon=horizon, K=K, gmst0=gmst0,
                    grid_n=int(g.get("n", 11)), grid_spacing=float(g.get("spacing_m", 8000.0)),
                    grid_alignment=str(g.get("alignment", "track")),
                    min_elevation=math.radians(float(a.get("min_elevation_deg", 20.0))),
                    max_off_nadir=math.radians(float(a.get("max_off_nadir_deg", 55.0))),
                    name=str(data.get("name", Path(source).stem)))


def load_scenario(path: str | Path | None = None) -> Scenario:
    """Load a scenario YAML (default: ``config/scenario_default.yaml``)."""
    import yaml
    path = Path(path) if path is not None else default_scenario_path()
    with open(path) as fh:
        data = yaml.safe_load(fh)
    return scenario_from_dict(data, source=str(path))


def default_scenario() -> Scenario:
    return load_scenario()
