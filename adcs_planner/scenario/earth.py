"""The Earth and its frames (attitude paper, section V.B): WGS-84 constants, geodetic <-> ECEF, and the
sidereal rotation between ECEF and ECI, ECEF = R_z(-theta_g(t)) ECI with theta_g = gmst0 + w_E t."""
from __future__ import annotations

import math

import numpy as np

MU_EARTH = 3.986004418e14        # [m^3/s^2]
R_EARTH = 6378137.0              # [m] WGS-84 equatorial radius
F_EARTH = 1.0 / 298.257223563    # WGS-84 flattening
OMEGA_EARTH = 7.2921150e-5       # [rad/s] sidereal rotation rate
J2_EARTH = 1.08262668e-3
OMEGA_SUN = 2.0 * math.pi / (365.2421897 * 86400.0)   # [rad/s] mean motion of the Sun (SSO node rate)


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
