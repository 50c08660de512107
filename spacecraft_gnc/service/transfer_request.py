"""The service edge of the orbit-transfer core: a ``SolveTransfer`` request in, response fields out (ROS-free).

Canonical units, as in ``msg_defs/srv/SolveTransfer.srv``: mu = 1, initial circular orbit radius r0 = 1 DU,
initial mass m0 = 1, time unit TU = sqrt(r0^3 / mu); **angles in radians** (the core's own
:class:`orbit_transfer.TransferRequest` takes degrees; the conversion is here and only here).

* :func:`validate_request` takes a mapping of .srv field name -> value (the node passes the request's
  fields; tests pass dicts) and returns a normalized, hashable :class:`ServiceRequest`, or raises
  :class:`RequestError` whose message starts with the .srv field's name. It checks what only the service
  edge knows (types, NaN/inf in every field and in the guess array, radians, the guess layout, service
  limits) and then runs the core's own validation (:func:`orbit_transfer.validate`), whose field
  names are translated to the .srv names, so the rules of the core are not duplicated here.
* :func:`solve_request` solves a validated request with :func:`orbit_transfer.solve_transfer` and
  returns the response fields as a plain dict (it runs in the node's worker processes).

Normalization makes equal problems equal cache keys: an empty formulation becomes ``"optimal"`` (and the
formulation of a coplanar, 2D request, where it plays no part, too), ``max_iterations`` 0 becomes the
default, -0.0 becomes 0.0, and the node angle of a coplanar target (undefined there) becomes 0.
"""
from __future__ import annotations

import array
import math
import re
from dataclasses import asdict, dataclass, field
from typing import Any, Mapping

FORMULATIONS = ("optimal", "paper")
DEFAULT_FORMULATION = "optimal"
DIRECT_BUDGET = 0.0                 # [s] default of the direct stage for 3D requests: off (node parameter direct_budget)

FLOAT_FIELDS = ("final_radius", "thrust", "mass_flow_rate", "inclination", "raan",
                "final_tangential_velocity", "final_radial_velocity")
REQUEST_FIELDS = FLOAT_FIELDS + ("formulation", "initial_guess", "max_iterations", "trajectory_samples")

# .srv field -> the core's TransferRequest field (the core's ValueErrors name the latter)
CORE_FIELD_NAMES = {"radius": "final_radius", "thrust": "thrust", "mdot": "mass_flow_rate",
                    "inclination_deg": "inclination", "raan_deg": "raan",
                    "radial_velocity": "final_radial_velocity", "tangential_velocity": "final_tangential_velocity",
                    "formulation": "formulation", "initial_guess": "initial_guess",
                    "max_iterations": "max_iterations"}

# An initial guess is [tf, costates...]: 2D (lambda_u, lambda_v) with lambda_r(0) = 1; 3D the six
# Cartesian costates with lambda_x(0) = 1 given explicitly.
GUESS_NAMES_2D = ("lambda_u", "lambda_v")
GUESS_NAMES_3D = ("lambda_x", "lambda_y", "lambda_z", "lambda_xdot", "lambda_ydot", "lambda_zdot")
# the guess elements of the velocity costates, whose direction is the thrust's (eq. 8 / eqs. 23-24)
VELOCITY_COSTATES_2D, VELOCITY_COSTATES_3D = slice(1, 3), slice(4, 7)

# The trajectory rows of the response: Cartesian state (initial orbit in the x-y plane, starting at x = 1),
# mass, the costates, and the unit thrust direction.
TRAJECTORY_HEAD = ("x", "y", "z", "xdot", "ydot", "zdot", "mass")
TRAJECTORY_TAIL = ("thrust_dir_x", "thrust_dir_y", "thrust_dir_z")


class RequestError(ValueError):
    """A request field is invalid; ``field`` names it (as in the .srv) and the message starts with it."""

    def __init__(self, field_name: str, reason: str):
        self.field = field_name
        self.reason = reason
        super().__init__(f"{field_name}: {reason}")

    def __reduce__(self):  # raised in pool workers: must survive pickling
        return (RequestError, (self.field, self.reason))


def core_default_max_iterations() -> int:
    from orbit_transfer import TransferRequest
    return int(TransferRequest.__dataclass_fields__["max_iterations"].default)


@dataclass(frozen=True)
class Limits:
    """Bounds a service imposes on top of the core (they keep one request from monopolising a node).

    default_max_iterations 0 means the core's own default."""
    default_max_iterations: int = 0
    max_iterations: int = 500
    max_trajectory_samples: int = 2000
    max_radius: float = 1000.0
    max_string_length: int = 64
    method: str = "auto"            # the core's TransferRequest.method for every request (node parameter)
    direct_budget: float = DIRECT_BUDGET    # s of the direct method's stage for 3D requests (node parameter)


@dataclass(frozen=True)
class ServiceRequest:
    """A validated, normalized SolveTransfer request in canonical units, radians (hashable: the cache key)."""
    final_radius: float
    thrust: float
    mass_flow_rate: float
    inclination: float = 0.0
    raan: float = 0.0
    final_tangential_velocity: float = 0.0
    final_radial_velocity: float = 0.0
    formulation: str = DEFAULT_FORMULATION
    initial_guess: tuple[float, ...] = field(default_factory=tuple)
    max_iterations: int = 60
    trajectory_samples: int = 0
    method: str = "auto"
    # the node's setting, not a request field; not part of the cache key (an answer does not depend on it
    # once found)
    direct_budget: float = field(default=0.0, compare=False)

    @property
    def planar(self) -> bool:
        """Coplanar target: the 2D polar problem."""
        return self.inclination == 0.0

    @property
    def burnout_time(self) -> float:
        """Time at which the mass m(t) = 1 + mdot t reaches zero [TU] (inf when mdot = 0)."""
        return -1.0 / self.mass_flow_rate if self.mass_flow_rate < 0.0 else math.inf

    def as_dict(self) -> dict[str, Any]:
        """The .srv request fields (``method`` is the node's setting, not a request field)."""
        out = asdict(self)
        out.pop("method")
        out.pop("direct_budget")
        out["initial_guess"] = list(self.initial_guess)
        return out


# ---------------------------------------------------------------- service-edge checks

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


def check_angles(inclination: float, raan: float) -> None:
    """Radians at the service (the core's degree limits would read wrong here)."""
    if not 0.0 <= inclination < math.pi:
        raise RequestError("inclination", f"must be in [0, pi) rad (radians, not degrees), got {inclination}")
    if abs(raan) > 2.0 * math.pi:
        raise RequestError("raan", f"must be in [-2 pi, 2 pi] rad (radians, not degrees), got {raan}")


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
    """[tf, costates...]: empty, or 1 + 2 values (2D) / 1 + 6 values (3D), all finite, 0 < tf < burnout,
    velocity costates not all zero. (Checked here so a bad guess is answered without a solve.)"""
    if values is None:
        return ()
    try:
        guess = [float(v) for v in values]
    except (TypeError, ValueError):
        raise RequestError("initial_guess", "must be a list of numbers [tf, costates...]") from None
    if not guess:
        return ()
    names = GUESS_NAMES_2D if planar else GUESS_NAMES_3D
    if len(guess) != 1 + len(names):
        raise RequestError("initial_guess", f"must be empty or [tf, {', '.join(names)}] ({1 + len(names)} "
                                            f"values for a {'coplanar' if planar else '3D'} target), "
                                            f"got {len(guess)} values")
    for i, v in enumerate(guess):
        if not math.isfinite(v):
            raise RequestError("initial_guess", f"element {i} must be finite, got {v}")
    tf = guess[0]
    if tf <= 0.0:
        raise RequestError("initial_guess", f"tf (element 0) must be > 0 TU, got {tf}")
    if tf >= burnout_time:
        raise RequestError("initial_guess", f"tf (element 0) = {tf} TU is at or after mass burnout "
                                            f"(t = {burnout_time:.6g} TU): mass used up before the transfer ends")
    thrust_costates = guess[VELOCITY_COSTATES_2D if planar else VELOCITY_COSTATES_3D]
    if all(v == 0.0 for v in thrust_costates):
        raise RequestError("initial_guess", "the velocity costates are all zero: the thrust direction "
                                            "(eq. 8 / eqs. 23-24) is undefined")
    if not planar and guess[1] == 0.0:
        raise RequestError("initial_guess", "lambda_x(0) (element 1) must be non-zero (costates are scaled "
                                            "to lambda_x(0) = 1)")
    return tuple(v + 0.0 for v in guess)


def check_samples(samples: int) -> None:
    if samples == 1:
        raise RequestError("trajectory_samples", "must be 0 (none) or >= 2 (t = 0 and t = tf included), got 1")


_CORE_FIELD = re.compile(r"^(\w+): (.*)$", re.S)


def translate_core_error(exc: ValueError) -> RequestError:
    """The core's ValueError ('mdot: ...') as a RequestError naming the .srv field ('mass_flow_rate: ...')."""
    text = str(exc)
    match = _CORE_FIELD.match(text)
    if match and match.group(1) in CORE_FIELD_NAMES:
        return RequestError(CORE_FIELD_NAMES[match.group(1)], match.group(2))
    return RequestError("request", text)


# ---------------------------------------------------------------- the validator

def validate_request(fields: Mapping[str, Any], limits: Limits = Limits()) -> ServiceRequest:
    """Check every field of a SolveTransfer request; return it normalized or raise RequestError."""
    unknown = sorted(set(fields) - set(REQUEST_FIELDS))
    if unknown:
        raise RequestError(unknown[0], "is not a field of SolveTransfer")
    numbers = {name: _number(fields, name) for name in FLOAT_FIELDS}
    if numbers["final_radius"] > limits.max_radius:
        raise RequestError("final_radius", f"must be <= {limits.max_radius} DU (parameter max_radius), "
                                           f"got {numbers['final_radius']}")
    check_angles(numbers["inclination"], numbers["raan"])
    planar = numbers["inclination"] == 0.0
    formulation = check_formulation(fields.get("formulation", ""), limits)
    max_iterations = (_count(fields, "max_iterations", limits.max_iterations)
                      or limits.default_max_iterations or core_default_max_iterations())
    samples = _count(fields, "trajectory_samples", limits.max_trajectory_samples)
    check_samples(samples)
    mdot = numbers["mass_flow_rate"]
    guess = check_initial_guess(fields.get("initial_guess", ()), planar, -1.0 / mdot if mdot < 0.0 else math.inf)
    request = ServiceRequest(
        final_radius=numbers["final_radius"], thrust=numbers["thrust"], mass_flow_rate=numbers["mass_flow_rate"],
        inclination=numbers["inclination"], raan=0.0 if planar else numbers["raan"],
        final_tangential_velocity=numbers["final_tangential_velocity"],
        final_radial_velocity=numbers["final_radial_velocity"],
        formulation=DEFAULT_FORMULATION if planar else formulation, initial_guess=guess,
        max_iterations=max_iterations, trajectory_samples=samples, method=limits.method,
        direct_budget=limits.direct_budget)
    check_with_core(request)
    return request


# ---------------------------------------------------------------- the core

def core_request(request: ServiceRequest):
    """The core's TransferRequest (degrees there) for a validated service request."""
    from orbit_transfer import TransferRequest
    guess = None
    if request.initial_guess:
        names = GUESS_NAMES_2D if request.planar else GUESS_NAMES_3D
        guess = {"tf": request.initial_guess[0], **dict(zip(names, request.initial_guess[1:]))}
    return TransferRequest(
        radius=request.final_radius, thrust=request.thrust, mdot=request.mass_flow_rate,
        inclination_deg=math.degrees(request.inclination), raan_deg=math.degrees(request.raan),
        radial_velocity=request.final_radial_velocity, tangential_velocity=request.final_tangential_velocity,
        formulation=request.formulation, initial_guess=guess, max_iterations=request.max_iterations,
        method=request.method, **direct_arbiter(request))


def casadi_installed() -> bool:
    """Whether CasADi can be imported, without importing it (validation runs on the node's executor thread;
    the import happens in the worker that solves)."""
    import importlib.util
    return importlib.util.find_spec("casadi") is not None


def direct_arbiter(request: ServiceRequest) -> dict:
    """3D with a direct budget and CasADi installed: the direct method as the arbiter (orbit_transfer/arbiter.py:
    it runs when the homotopy finds no extremal or a longer one, within ``direct_budget`` seconds);
    otherwise the core's own fallbacks."""
    if request.planar or request.direct_budget <= 0.0 or not casadi_installed():
        return {}
    return {"fallback": "direct", "budget_s": float(request.direct_budget)}


def check_with_core(request: ServiceRequest) -> None:
    """The core's own input rules, reported with the .srv field names."""
    from orbit_transfer import validate
    try:
        validate(core_request(request))
    except ValueError as exc:
        raise translate_core_error(exc) from None


def solve_request(request: ServiceRequest) -> dict:
    """Solve a validated request with the core; return the SolveTransfer response fields as a dict.

    Runs in the node's worker pool (plain data in and out). Input errors the core finds only while solving
    (mass used up before the transfer can end, a guess it cannot use) are raised as RequestError naming
    the .srv field. An unconverged solve is success = false with the core's message and its last iterate
    (for diagnosis), and no trajectory.
    """
    from orbit_transfer import solve_transfer
    try:
        solution = solve_transfer(core_request(request))
    except ValueError as exc:
        raise translate_core_error(exc) from None
    return response_fields(solution, request.trajectory_samples)


def response_fields(solution, samples: int) -> dict:
    message = solution.message
    if solution.fallback:
        message += f" (fallback: {solution.fallback})"
    message += arbiter_note(solution)
    out = {
        "success": bool(solution.converged), "message": message, "time_of_flight": float(solution.tf),
        "costate_names": list(solution.costates),
        "initial_costates": array.array("d", (float(v) for v in solution.costates.values())),
        "iterations": int(solution.iterations), "region": "given" if solution.region == "user" else solution.region,
        "formulation": solution.formulation, "state_names": [], "trajectory_time": array.array("d"),
        "trajectory_states": array.array("d"),
    }
    if solution.converged and samples > 0:
        out.update(trajectory_fields(solution.trajectory(samples)))
    return out


def arbiter_note(solution) -> str:
    """What the direct arbiter said of a 3D answer, for the response's message: which extremal it is and
    whether the direct check agreed (empty where the arbiter did not run)."""
    note = ""
    if solution.extremal:
        note += f"; extremal: {solution.extremal}"
        if solution.stage:
            note += f" (from {solution.stage})"
    check = solution.direct_check
    if check and check.get("ran"):
        tf_direct = check.get("tf_direct")
        verdict = "agreed" if check.get("agreed") else "did not agree"
        note += f"; direct check {verdict}" + (f" (direct tf {tf_direct:.9g})" if tf_direct else "")
        if check.get("message"):
            note += f": {check['message']}"
    return note


def trajectory_fields(trajectory) -> dict:
    """Rows (x, y, z, xdot, ydot, zdot, mass, costates..., thrust direction) flattened row-major.

    Float arrays as ``array('d')``: 8 bytes a value (a list of floats takes 32) in the pickle from the worker,
    in the node's cache, and what the ROS message stores natively."""
    import numpy as np
    columns = np.column_stack([trajectory.position, trajectory.velocity, trajectory.mass,
                               trajectory.costates, trajectory.thrust_direction])
    names = TRAJECTORY_HEAD + tuple(trajectory.costate_names) + TRAJECTORY_TAIL
    return {"state_names": list(names),
            "trajectory_time": array.array("d", np.ascontiguousarray(trajectory.t, dtype=float).tobytes()),
            "trajectory_states": array.array("d", np.ascontiguousarray(columns, dtype=float).tobytes())}
