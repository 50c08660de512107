"""Validation of a transfer request (the fields of ``SolveTransfer.srv``), ROS-free.

Canonical units at this edge, as in the service definition: mu = 1, initial circular orbit radius
r0 = 1 DU, initial mass m0 = 1, time unit TU = sqrt(r0^3 / mu); angles in radians.

:func:`validate_request` takes a mapping of field name -> value (the service node passes the request's
fields; tests pass plain dicts) and returns a normalized, hashable :class:`TransferRequest`, or raises
:class:`RequestError` whose message starts with the offending field's name. Normalization makes equal
problems equal keys: an empty formulation becomes ``"optimal"``, ``max_iterations`` 0 becomes the solver
default, -0.0 becomes 0.0, and the node angle of a coplanar target (inclination 0, where it is undefined)
becomes 0.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any, Mapping

FORMULATIONS = ("optimal", "paper")
DEFAULT_FORMULATION = "optimal"

FLOAT_FIELDS = ("final_radius", "thrust", "mass_flow_rate", "inclination", "raan",
                "final_tangential_velocity", "final_radial_velocity")
REQUEST_FIELDS = FLOAT_FIELDS + ("formulation", "initial_guess", "max_iterations", "trajectory_samples")

# An initial guess is [tf, costates...]: 2D (lambda_u, lambda_v) with lambda_r(0) = 1; 3D the six
# Cartesian costates (lambda_x, lambda_y, lambda_z, lambda_xdot, lambda_ydot, lambda_zdot).
GUESS_COSTATES_2D = 2
GUESS_COSTATES_3D = 6


class RequestError(ValueError):
    """A request field is invalid; ``field`` names it and the message starts with it."""

    def __init__(self, field_name: str, reason: str):
        self.field = field_name
        self.reason = reason
        super().__init__(f"{field_name}: {reason}")


@dataclass(frozen=True)
class Limits:
    """Bounds a service imposes on top of the physics (they keep one request from monopolising a node)."""
    default_max_iterations: int = 50
    max_iterations: int = 500
    max_trajectory_samples: int = 2000
    max_radius: float = 1000.0
    max_string_length: int = 64


@dataclass(frozen=True)
class TransferRequest:
    """A validated, normalized request in canonical units (hashable: the cache key)."""
    final_radius: float
    thrust: float
    mass_flow_rate: float
    inclination: float = 0.0
    raan: float = 0.0
    final_tangential_velocity: float = 0.0
    final_radial_velocity: float = 0.0
    formulation: str = DEFAULT_FORMULATION
    initial_guess: tuple[float, ...] = field(default_factory=tuple)
    max_iterations: int = 50
    trajectory_samples: int = 0

    @property
    def planar(self) -> bool:
        """Coplanar target: the 2D polar problem."""
        return self.inclination == 0.0

    @property
    def burnout_time(self) -> float:
        """Time at which the mass m(t) = 1 + mdot t reaches zero [TU] (inf when mdot = 0)."""
        return -1.0 / self.mass_flow_rate if self.mass_flow_rate < 0.0 else math.inf

    @property
    def circular_target(self) -> bool:
        return self.final_tangential_velocity == 0.0

    def as_dict(self) -> dict[str, Any]:
        out = asdict(self)
        out["initial_guess"] = list(self.initial_guess)
        return out


# ---------------------------------------------------------------- field checks

def _number(fields: Mapping, name: str) -> float:
    value = fields.get(name, 0.0)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        try:
            value = float(value)  # numpy scalars
        except (TypeError, ValueError):
            raise RequestError(name, f"must be a number, got {type(value).__name__}") from None
    value = float(value)
    if not math.isfinite(value):
        raise RequestError(name, f"must be finite, got {value}")
    return value + 0.0  # -0.0 -> 0.0


def _count(fields: Mapping, name: str, upper: int) -> int:
    value = fields.get(name, 0)
    if isinstance(value, bool) or not isinstance(value, int):
        try:
            if float(value) != int(value):
                raise ValueError
            value = int(value)
        except (TypeError, ValueError, OverflowError):
            raise RequestError(name, f"must be a non-negative integer, got {value!r}") from None
    if value < 0:
        raise RequestError(name, f"must be >= 0, got {value}")
    if value > upper:
        raise RequestError(name, f"must be <= {upper}, got {value}")
    return int(value)


def check_radius(radius: float, limits: Limits) -> None:
    if radius <= 0.0:
        raise RequestError("final_radius", f"must be > 0 DU (canonical, r0 = 1), got {radius}")
    if abs(radius - 1.0) <= 1e-9:
        raise RequestError("final_radius", f"R = 1 is the initial orbit (no transfer), got {radius}")
    if radius > limits.max_radius:
        raise RequestError("final_radius", f"must be <= {limits.max_radius} DU, got {radius}")


def check_thrust(thrust: float, mdot: float) -> None:
    if thrust <= 0.0:
        raise RequestError("thrust", f"must be > 0 (canonical), got {thrust}")
    if mdot > 0.0:
        raise RequestError("mass_flow_rate", f"must be <= 0 (mass is burnt, m(t) = 1 + mdot t), got {mdot}")


def check_angles(inclination: float, raan: float) -> None:
    if not 0.0 <= inclination <= math.pi:
        raise RequestError("inclination", f"must be in [0, pi] rad (radians, not degrees), got {inclination}")
    if abs(raan) > 2.0 * math.pi:
        raise RequestError("raan", f"must be in [-2 pi, 2 pi] rad (radians, not degrees), got {raan}")


def check_target_velocity(tangential: float, radial: float) -> None:
    if tangential < 0.0:
        raise RequestError("final_tangential_velocity",
                           f"must be >= 0 DU/TU (0 = circular at R), got {tangential}")
    if tangential == 0.0 and radial != 0.0:
        raise RequestError("final_radial_velocity",
                           f"must be 0 for a circular target (final_tangential_velocity = 0), got {radial}")


def check_formulation(value: Any, limits: Limits) -> str:
    if not isinstance(value, str):
        raise RequestError("formulation", f"must be a string, got {type(value).__name__}")
    text = value.strip().lower()
    if not text:
        return DEFAULT_FORMULATION
    if text not in FORMULATIONS:
        shown = value if len(value) <= limits.max_string_length else value[:limits.max_string_length] + "..."
        raise RequestError("formulation", f"must be one of {', '.join(FORMULATIONS)} or empty, got {shown!r}")
    return text


def check_initial_guess(values: Any, planar: bool, burnout_time: float) -> tuple[float, ...]:
    """[tf, costates...]: empty, or 1 + 2 values (2D) / 1 + 6 values (3D), all finite, tf in (0, burnout)."""
    if values is None:
        return ()
    try:
        guess = [float(v) for v in values]
    except (TypeError, ValueError):
        raise RequestError("initial_guess", "must be a list of numbers [tf, costates...]") from None
    if not guess:
        return ()
    n = 1 + (GUESS_COSTATES_2D if planar else GUESS_COSTATES_3D)
    if len(guess) != n:
        shape = "[tf, lambda_u, lambda_v]" if planar else \
            "[tf, lambda_x, lambda_y, lambda_z, lambda_xdot, lambda_ydot, lambda_zdot]"
        raise RequestError("initial_guess", f"must be empty or {shape} ({n} values), got {len(guess)} values")
    for i, v in enumerate(guess):
        if not math.isfinite(v):
            raise RequestError("initial_guess", f"element {i} must be finite, got {v}")
    tf = guess[0]
    if tf <= 0.0:
        raise RequestError("initial_guess", f"tf (element 0) must be > 0 TU, got {tf}")
    if tf >= burnout_time:
        raise RequestError("initial_guess", f"tf (element 0) = {tf} TU is at or after mass burnout "
                                            f"(t = {burnout_time:.6g} TU): mass used up before the transfer ends")
    thrust_costates = guess[1:3] if planar else guess[4:7]
    if all(v == 0.0 for v in thrust_costates):
        raise RequestError("initial_guess", "the velocity costates are all zero: the thrust direction "
                                            "(eq. 8 / eqs. 23-24) is undefined")
    return tuple(v + 0.0 for v in guess)


def check_samples(samples: int) -> None:
    if samples == 1:
        raise RequestError("trajectory_samples", "must be 0 (none) or >= 2 (t = 0 and t = tf included), got 1")


# ---------------------------------------------------------------- the validator

def validate_request(fields: Mapping[str, Any], limits: Limits = Limits()) -> TransferRequest:
    """Check every field of a SolveTransfer request; return it normalized or raise RequestError."""
    unknown = sorted(set(fields) - set(REQUEST_FIELDS))
    if unknown:
        raise RequestError(unknown[0], "is not a field of SolveTransfer")
    numbers = {name: _number(fields, name) for name in FLOAT_FIELDS}
    radius, thrust, mdot = numbers["final_radius"], numbers["thrust"], numbers["mass_flow_rate"]
    check_radius(radius, limits)
    check_thrust(thrust, mdot)
    check_angles(numbers["inclination"], numbers["raan"])
    check_target_velocity(numbers["final_tangential_velocity"], numbers["final_radial_velocity"])
    formulation = check_formulation(fields.get("formulation", ""), limits)
    max_iterations = _count(fields, "max_iterations", limits.max_iterations) or limits.default_max_iterations
    samples = _count(fields, "trajectory_samples", limits.max_trajectory_samples)
    check_samples(samples)
    planar = numbers["inclination"] == 0.0
    burnout = -1.0 / mdot if mdot < 0.0 else math.inf
    guess = check_initial_guess(fields.get("initial_guess", ()), planar, burnout)
    return TransferRequest(
        final_radius=radius, thrust=thrust, mass_flow_rate=mdot,
        inclination=numbers["inclination"], raan=0.0 if planar else numbers["raan"],
        final_tangential_velocity=numbers["final_tangential_velocity"],
        final_radial_velocity=numbers["final_radial_velocity"],
        formulation=formulation, initial_guess=guess, max_iterations=max_iterations,
        trajectory_samples=samples)


# ---------------------------------------------------------------- solving a validated request

def _core_solver():
    """The orbit-transfer core's entry point (imported lazily: the validator needs none of it)."""
    from . import transfer  # noqa: F401  (the core's module; see issue 6)
    return transfer.solve_transfer


def solve_request(request: TransferRequest) -> dict:
    """Solve a validated request with the core and return the SolveTransfer response fields as a dict.

    Runs in the service node's worker pool (plain data in, plain data out, picklable). The core's
    ValueErrors (they name the field) propagate to the caller.
    """
    raise NotImplementedError("the orbit-transfer core (issue 6) has no solve_transfer yet")
