"""Approximate initial costates and flight time (Thorne & Hall eqs. 9-17), canonical units.

Inputs: R, the final radius (DU, > 1), and A = a(0), the initial thrust acceleration (DU/TU^2). The
models return lambda_u(0), lambda_v(0) (with lambda_r(0) = 1) and tf (TU), plus the region used:

* ``parabolic``  S <= 1           eqs. (10)-(12)
* ``elliptic``   1 < S < 12       eqs. (13)-(16) with tf = 2S (12)
* ``spiral``     S >= 12          lambda_u = 0, lambda_v = 1, tf from eq. (17)
"""
from __future__ import annotations

import math
from dataclasses import dataclass

ELLIPTIC_LIMIT = 12.0   # "S = 12 is used to extend the elliptic costate model further into the spiral region"


@dataclass(frozen=True)
class CostateGuess:
    """A 2D initial guess: lambda_u(0), lambda_v(0), tf, and the locus region it came from."""
    lambda_u: float
    lambda_v: float
    tf: float
    region: str


def s_parameter(radius: float, accel: float) -> float:
    """S = sqrt((R - 1) / A), eq. (9)."""
    return math.sqrt((radius - 1.0) / accel)


def parabolic_guess(radius: float, accel: float) -> CostateGuess:
    """lambda_u ~ S (10), lambda_v ~ S^2 (11), tf ~ 2S (12)."""
    s = s_parameter(radius, accel)
    return CostateGuess(s, s * s, 2.0 * s, "parabolic")


def elliptic_angle(radius: float, accel: float) -> float:
    """theta_ell, eq. (15)."""
    return (accel ** 0.25 / (0.498719 - 0.811477 * radius ** 0.25)
            + 1.0 / (0.279574 - 0.050554 * radius ** -0.25))


def elliptic_radius(radius: float, theta_ell: float) -> float:
    """r_ell, eq. (16)."""
    return ((-0.00091 * radius + 0.4114)
            / (1.0 + (0.00264 * radius + 0.616) * math.cos(theta_ell + 0.0008124 * radius + 0.11876)))


def elliptic_guess(radius: float, accel: float) -> CostateGuess:
    """Elliptic fit, eqs. (13)-(16), with tf = 2S (12)."""
    theta = elliptic_angle(radius, accel)
    r_ell = elliptic_radius(radius, theta)
    lambda_u = r_ell * math.sin(theta) + 0.03588        # (13)
    lambda_v = 0.165989 - r_ell * math.cos(theta)       # (14)
    return CostateGuess(lambda_u, lambda_v, 2.0 * s_parameter(radius, accel), "elliptic")


def spiral_time(radius: float, accel: float) -> float:
    """tf = (1 - 1/sqrt(R)) / A, eq. (17) (many-revolution tangential-thrust estimate)."""
    return (1.0 - 1.0 / math.sqrt(radius)) / accel


def spiral_guess(radius: float, accel: float, spiral_tf: str = "max") -> CostateGuess:
    """Tangential thrust, lambda_u = 0, lambda_v = 1, with tf from eq. (17) (``spiral_tf="paper"``) or,
    by default, max(eq. 17, 2S of eq. 12). Eq. (17) assumes a slow spiral; once the thrust exceeds the
    local gravity (A R^2 > 1) the last part is nearly rectilinear and takes about 2S: for R = 100,
    A = 0.01 eq. (17) gives 90 TU, 2S gives 199, the answer is 239."""
    tf = spiral_time(radius, accel)
    if spiral_tf == "max":
        tf = max(tf, 2.0 * s_parameter(radius, accel))
    elif spiral_tf != "paper":
        raise ValueError(f"spiral_tf: expected 'max' or 'paper', got {spiral_tf!r}")
    return CostateGuess(0.0, 1.0, tf, "spiral")


def model_guess(radius: float, accel: float, spiral_tf: str = "max") -> CostateGuess:
    """The paper's choice of model by S: parabolic (S <= 1), elliptic (S < 12), spiral beyond
    (see :func:`spiral_guess` for its tf)."""
    if not radius > 1.0 or not accel > 0.0:
        raise ValueError(f"costate models need radius > 1 and accel > 0 (got {radius}, {accel})")
    s = s_parameter(radius, accel)
    if s <= 1.0:
        return parabolic_guess(radius, accel)
    if s < ELLIPTIC_LIMIT:
        return elliptic_guess(radius, accel)
    return spiral_guess(radius, accel, spiral_tf)


# ---------------------------------------------------------------- the start of multiple shooting (ours)

COMPOSITE_FROM_S = 3.0      # multiple shooting leaves the paper's models from this S on ...
COMPOSITE_FROM_R = 4.0      # ... and uses composite_time from this R on (max(eq. 17, 2S) below)
SPIRAL_POINT_FROM = 7.0     # and from the spiral point (0, 1) instead of the elliptic fit from this S ...
ELLIPTIC_UP_TO_T17 = 8.0    # ... unless the spiral is short, eq. (17) < 8 TU, and S < 18 (thrust >> gravity at
ELLIPTIC_UP_TO_S = 18.0     # the target: the fit still lies on the right side of the locus there)


def composite_time(radius: float, accel: float) -> float:
    """tf ~ sqrt(t17^2 + (2S)^2): the slow-spiral time of eq. (17) and the rectilinear 2S of eq. (12)
    combined. Each is the limit of one regime (A R^2 << 1 and A R^2 >> 1); in between, where a spiral
    ends in a long climb, the true tf exceeds both by 10-35 % and this is within ~10 % for R >= 4.
    For short transfers to low orbits (R < 3) it overshoots by up to 40 %: not used there."""
    return math.hypot(spiral_time(radius, accel), 2.0 * s_parameter(radius, accel))


def multiple_shooting_guess(radius: float, accel: float) -> CostateGuess:
    """Initial point for multiple shooting. Below S = 3 the paper's models (Tables 1 and 2 start from
    their printed rows). From S = 3 on: tf = composite_time for R >= 4 and max(eq. 17, 2S) below; the
    elliptic costates below S = 7 and the spiral point (0, 1) from S = 7 on, except on short spirals
    (eq. 17 < 8 TU and S < 18: R >~ 15 with A R^2 >> 1), where the elliptic fit (13)-(16) stays much
    closer to the answer than (0, 1) (R = 49, S = 11.3: fit (-0.24, 1.34), answer (-0.31, 1.48)).

    Multiple shooting converges from much farther away than single shooting, but for R >= 4 eqs.
    (12)/(17) leave tf 10-35 % short where the thrust ends up comparable to gravity, and the elliptic fit
    points at the wrong side of the spiral locus at S ~ 7-11. The thresholds were set on the 20 x 20
    Fig. 6 grid and random seeds 1-3, checked on 6,000 random (R, S) points of the same range (seeds
    6-11, docs/orbit_transfer.md)."""
    guess = model_guess(radius, accel, "paper")
    s = s_parameter(radius, accel)
    if s < COMPOSITE_FROM_S:
        return guess
    if radius >= COMPOSITE_FROM_R:
        tf = composite_time(radius, accel)
    else:
        tf = max(spiral_time(radius, accel), 2.0 * s)
    short_spiral = spiral_time(radius, accel) < ELLIPTIC_UP_TO_T17 and s < ELLIPTIC_UP_TO_S
    if s >= SPIRAL_POINT_FROM and not short_spiral:
        return CostateGuess(0.0, 1.0, tf, "spiral")
    if guess.region == "spiral":       # S >= 12 on a short spiral: the elliptic fit carried on
        guess = elliptic_guess(radius, accel)
    return CostateGuess(guess.lambda_u, guess.lambda_v, tf, guess.region)


def cartesian_costates_from_polar(lambda_u: float, lambda_v: float) -> dict[str, float]:
    """3D initialization from the 2D model: lambda_x = 1, lambda_y = lambda_xdot = lambda_u,
    lambda_ydot = lambda_v, lambda_z = lambda_zdot = 0 (initial point x = 1 on a circular orbit)."""
    return {"lambda_x": 1.0, "lambda_y": lambda_u, "lambda_z": 0.0,
            "lambda_xdot": lambda_u, "lambda_ydot": lambda_v, "lambda_zdot": 0.0}
