"""The satellite's orbit (section V.B): circular, Kepler, with the secular J2 drift of the node and the
argument of latitude optional; the Sun-synchronous inclination; a pass designed over a ground point."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .earth import J2_EARTH, MU_EARTH, OMEGA_EARTH, OMEGA_SUN, R_EARTH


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
