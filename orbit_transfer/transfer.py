"""The public core API: ``solve_transfer(TransferRequest(...)) -> TransferSolution``.

Canonical units at this interface: mu = 1; the initial orbit is circular with r0 = 1 DU, v0 = 1 DU/TU,
in the x-y plane, starting at x = 1; m0 = 1 mass unit. Thrust T is in mass-units DU/TU^2 (so a(0) = T),
mdot in mass units/TU (negative: mass decreases), times in TU, angles in degrees at the request.

Costates are reported normalized as the paper does: lambda_r(0) = 1 in 2D (for orbit lowering
lambda_r(0) = -1 may come out: the sign is kept, only |lambda_r(0)| is scaled to 1), lambda_x(0) = 1 in 3D.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np
from scipy.integrate import solve_ivp

from . import dynamics, models, problems
from .dynamics import Thrust
from .multiple_shooting import multiple_shooting_newton
from .shooting import NewtonResult, limited_newton

FORMULATIONS = ("optimal", "paper")
DIMENSIONS = ("auto", "2d", "3d")
METHODS = ("auto", "single", "multiple")
SEGMENTS = 8            # multiple-shooting segments (equal fractions of tf)
MULTIPLE_TOL = 1e-9     # multiple-shooting |F| at which single shooting takes over for the polish
MULTIPLE_FALLBACK_ITERATIONS = 30   # 3D: budget of the multiple-shooting fallback
POLAR_RADIUS_FORM_LIMIT = 0.02      # |k_z| below which the radius form is not tried as a fallback (singular)


@dataclass
class TransferRequest:
    """A minimum-time transfer from the unit circular orbit (canonical units, see module doc).

    radius: final radius R (DU), > 0 and != 1 (R < 1 is orbit lowering, coplanar only).
    thrust: T (a(0) = T since m0 = 1). mdot: mass-flow rate (<= 0).
    inclination_deg, raan_deg: target plane. radial_velocity, tangential_velocity: final u and v
    (tangential_velocity = 0 means circular, sqrt(1/R)).
    formulation: 3D only, ``optimal`` (all six costates + the transversality condition) or ``paper``
    (lambda_y(0) = lambda_xdot(0) imposed). initial_guess: a TransferSolution or a mapping with ``tf``
    and named costates (``lambda_u``, ``lambda_v`` or the 3D names); None uses the costate models.
    max_iterations: iterate limit for one Newton run (the initial guess counts as iteration 1).
    dimension: ``auto`` (2D polar when coplanar), ``2d`` or ``3d``. fallback: allow the automatic
    fallbacks when Newton stalls.
    method: ``single`` is the paper's: single shooting with the limiter (18) from the costate models.
    ``multiple`` (not for orbit lowering): multiple shooting (:mod:`.multiple_shooting`), in 2D from
    :func:`models.multiple_shooting_guess`, polished by single shooting; it converges over the whole
    Fig. 6 range. ``auto`` (default): ``multiple`` for 2D raising from the models and for 3D from a
    given initial_guess, ``single`` otherwise (see ``_method``).
    """
    radius: float
    thrust: float
    mdot: float = 0.0
    inclination_deg: float = 0.0
    raan_deg: float = 0.0
    radial_velocity: float = 0.0
    tangential_velocity: float = 0.0
    formulation: str = "optimal"
    initial_guess: Any = None       # TransferSolution | mapping | [tf, costates...] | None
    max_iterations: int = 60
    tol: float = 1e-10
    dimension: str = "auto"
    fallback: bool = True
    spiral_tf: str = "max"          # spiral-region tf guess: "max" (eq. 17 or 2S) or "paper" (eq. 17)
    method: str = "auto"            # "auto" | "single" (the paper's) | "multiple"

    def replace(self, **changes) -> "TransferRequest":
        values = {name: getattr(self, name) for name in self.__dataclass_fields__}
        values.update(changes)
        return TransferRequest(**values)


@dataclass
class Trajectory:
    """A sampled transfer, canonical units: t (N,), position/velocity/thrust_direction (N, 3), mass (N,),
    costates (N, k) named by ``costate_names``, thrust_angles: {'phi'} in 2D or {'alpha', 'beta'} (rad)."""
    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    thrust_direction: np.ndarray
    mass: np.ndarray
    costates: np.ndarray
    costate_names: tuple
    thrust_angles: dict


@dataclass
class TransferSolution:
    converged: bool
    tf: float
    costates: dict
    iterations: int
    history: list
    initial_guess: dict
    region: str
    formulation: str
    message: str
    residual_norm: float
    dimension: str
    request: TransferRequest
    fallback: str | None = None
    method: str = "single"
    transversality: dict | None = None
    reversed_costates: dict | None = None
    _case: Any = field(default=None, repr=False)
    _P: Any = field(default=None, repr=False)

    def trajectory(self, n: int = 200) -> Trajectory:
        """Sample the transfer at n times in [0, tf] (re-integrated from the solved initial costates)."""
        return self._case.trajectory(self._P, n)

    def to_dict(self) -> dict:
        """JSON-friendly summary (no trajectory)."""
        return {
            "converged": self.converged, "tf": self.tf, "costates": dict(self.costates),
            "iterations": self.iterations, "initial_guess": dict(self.initial_guess), "region": self.region,
            "formulation": self.formulation, "dimension": self.dimension, "method": self.method,
            "message": self.message,
            "residual_norm": self.residual_norm, "fallback": self.fallback,
            "transversality": self.transversality, "reversed_costates": self.reversed_costates,
            "history": self.history,
        }


# ---------------------------------------------------------------- validation

def _finite(name, value):
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected a number, got {value!r}") from None
    if not math.isfinite(value):
        raise ValueError(f"{name}: must be finite, got {value}")
    return value


def validate(req: TransferRequest) -> None:
    """Raise ValueError naming the offending field."""
    radius = _finite("radius", req.radius)
    if radius <= 0.0 or radius == 1.0:
        raise ValueError(f"radius: must be > 0 and != 1 (the initial orbit is r0 = 1 DU), got {radius}")
    if _finite("thrust", req.thrust) <= 0.0:
        raise ValueError(f"thrust: must be > 0, got {req.thrust}")
    if _finite("mdot", req.mdot) > 0.0:
        raise ValueError(f"mdot: mass-flow rate must be <= 0 (mass decreases), got {req.mdot}")
    inc = _finite("inclination_deg", req.inclination_deg)
    if not 0.0 <= inc < 180.0:
        raise ValueError(f"inclination_deg: out of range [0, 180), got {inc}")
    _finite("raan_deg", req.raan_deg)
    _finite("radial_velocity", req.radial_velocity)
    if _finite("tangential_velocity", req.tangential_velocity) < 0.0:
        raise ValueError(f"tangential_velocity: must be >= 0 (0 = circular), got {req.tangential_velocity}")
    if req.formulation not in FORMULATIONS:
        raise ValueError(f"formulation: expected one of {FORMULATIONS}, got {req.formulation!r}")
    if req.spiral_tf not in ("max", "paper"):
        raise ValueError(f"spiral_tf: expected 'max' or 'paper', got {req.spiral_tf!r}")
    if req.method not in METHODS:
        raise ValueError(f"method: expected one of {METHODS}, got {req.method!r}")
    if req.dimension not in DIMENSIONS:
        raise ValueError(f"dimension: expected one of {DIMENSIONS}, got {req.dimension!r}")
    if isinstance(req.max_iterations, bool) or not isinstance(req.max_iterations, (int, np.integer)) \
            or req.max_iterations < 1:
        raise ValueError(f"max_iterations: iteration limit must be an integer >= 1, got {req.max_iterations!r}")
    if not _finite("tol", req.tol) > 0.0:
        raise ValueError(f"tol: must be > 0, got {req.tol}")
    if req.dimension == "2d" and inc != 0.0:
        raise ValueError("dimension: '2d' needs inclination_deg = 0")
    if radius < 1.0 and inc != 0.0:
        raise ValueError("radius: orbit lowering (radius < 1) is supported for coplanar targets only")
    if req.method == "multiple" and radius < 1.0:
        raise ValueError("method: 'multiple' does not cover orbit lowering (its mass profile depends on tf); "
                         "use 'single' or 'auto'")


def _burnout(mdot: float) -> float:
    return -1.0 / mdot if mdot < 0.0 else math.inf


def _mass_error(field_name, tf, mdot):
    return ValueError(f"{field_name}: mass exhausted at t = {_burnout(mdot):.6g} TU, before tf = {tf:.6g} TU "
                      f"(mdot = {mdot})")


# ---------------------------------------------------------------- cases: one per coordinate set

class _Case:
    """A concrete shooting setup: builds the ShootingProblem and converts P <-> named costates."""
    dimension = "2d"
    formulation = "2d"
    tf_scale = 1.0          # real tf = tf_scale * P[-1]

    def problem(self, form: str = "momentum"):
        raise NotImplementedError

    def guess_from_model(self) -> tuple[np.ndarray, str]:
        raise NotImplementedError

    def guess_from_named(self, named: Mapping) -> np.ndarray:
        raise NotImplementedError

    def named(self, P) -> dict:
        raise NotImplementedError

    def tf_max(self) -> float:
        return math.inf


class _PolarCase(_Case):
    """2D raising (or any coplanar target with R > 1)."""

    def __init__(self, req: TransferRequest):
        self.req = req
        self.formulation = req.formulation      # coplanar: both formulations coincide
        self.radius = float(req.radius)
        self.u_f = float(req.radial_velocity)
        self.v_f = float(req.tangential_velocity) or math.sqrt(1.0 / self.radius)
        self.thrust = Thrust(float(req.thrust), float(req.mdot))

    def problem(self, form="momentum"):
        return problems.polar_problem(self.radius, self.u_f, self.v_f, problems.fixed_thrust(self.thrust))

    def guess_from_model(self):
        g = models.model_guess(self.radius, self.thrust.thrust, self.req.spiral_tf)
        return np.array([g.lambda_u, g.lambda_v, g.tf]), g.region

    def guess_from_named(self, named):
        lu = named.get("lambda_u", named.get("lambda_xdot"))
        lv = named.get("lambda_v", named.get("lambda_ydot"))
        scale = float(named.get("lambda_r", named.get("lambda_x", 1.0)))
        return np.array([float(lu) / scale, float(lv) / scale, float(named["tf"])])

    def guess_for_multiple(self):
        g = models.multiple_shooting_guess(self.radius, self.thrust.thrust)
        return np.array([g.lambda_u, g.lambda_v, g.tf]), g.region

    def named(self, P):
        return {"lambda_r": 1.0, "lambda_u": float(P[0]), "lambda_v": float(P[1])}

    def tf_max(self):
        return _burnout(self.thrust.mdot)

    def trajectory(self, P, n):
        z0 = self.problem().initial_state(P[:-1])
        t, states = _sample(lambda z, a: dynamics.polar_rhs(z, a), z0, self.thrust, float(P[-1]), n,
                            theta=True)
        return _polar_trajectory(t, states[:6], states[6], self.thrust.mass(t))


class _ReversedPolarCase(_PolarCase):
    """Orbit lowering (R < 1) by the paper's reversal and scaling: the lower orbit becomes r = 1 and the
    problem is solved backwards in time as a raising to 1/R with mass increasing from the final mass."""

    def __init__(self, req):
        super().__init__(req)
        R, mdot = self.radius, self.thrust.mdot
        self.time_unit = R ** 1.5                      # TU' / TU
        self.scaled_radius = 1.0 / R
        self.start = (1.0, -self.u_f * math.sqrt(R), self.v_f * math.sqrt(R))
        self.tf_scale = self.time_unit
        self.mdot_scaled = mdot * self.time_unit

    def thrust_for(self, tf_scaled):
        m_final = 1.0 + self.mdot_scaled * tf_scaled
        return Thrust(self.thrust.thrust * self.radius ** 2, -self.mdot_scaled, m_final)

    def problem(self, form="momentum"):
        return problems.polar_problem(self.scaled_radius, 0.0, math.sqrt(self.radius), self.thrust_for,
                                      start=self.start, dm_start_dtf=self.mdot_scaled)

    def guess_from_model(self):
        tf_scaled, m_final = 0.0, 1.0
        for _ in range(8):    # a(0) of the reversed problem depends on tf through the final mass
            g = models.model_guess(self.scaled_radius, self.thrust.thrust * self.radius ** 2 / m_final,
                                   self.req.spiral_tf)
            tf_scaled = g.tf
            m_final = 1.0 + self.mdot_scaled * tf_scaled
            if m_final <= 0.0:
                raise _mass_error("mdot", tf_scaled * self.time_unit, self.thrust.mdot)
        return np.array([g.lambda_u, g.lambda_v, g.tf]), g.region

    def guess_from_named(self, named):
        if "reversed_lambda_u" in named:
            return np.array([named["reversed_lambda_u"], named["reversed_lambda_v"],
                             float(named["tf"]) / self.time_unit])
        raise ValueError("initial_guess: orbit lowering needs reversed_lambda_u/v (a previous lowering solution)")

    def tf_max(self):
        return _burnout(self.thrust.mdot) / self.time_unit

    def _forward_costates(self, lam_rev):
        """lambda = -M lambda~ with the unit scaling of the reversal (M flips u)."""
        R = self.radius
        lam = np.array([-lam_rev[0] / R, lam_rev[1] * math.sqrt(R), -lam_rev[2] * math.sqrt(R)])
        return lam

    def named(self, P):
        t, states = self._reversed_samples(P, 2)
        lam = self._forward_costates(states[3:6, -1])
        lam = lam / abs(lam[0])
        return {"lambda_r": float(lam[0]), "lambda_u": float(lam[1]), "lambda_v": float(lam[2])}

    def _reversed_samples(self, P, n):
        z0 = self.problem().initial_state(P[:-1])
        return _sample(lambda z, a: dynamics.polar_rhs(z, a), z0, self.thrust_for(float(P[-1])), float(P[-1]),
                       n, theta=True)

    def trajectory(self, P, n):
        tau, states = self._reversed_samples(P, n)
        R, sq = self.radius, math.sqrt(self.radius)
        t = self.tf_scale * (float(P[-1]) - tau)
        lam = self._forward_costates(states[3:6])
        lam = lam / abs(lam[0, -1])
        fwd = np.vstack([R * states[0], -states[1] / sq, states[2] / sq, lam])
        theta = states[6, -1] - states[6]
        order = np.argsort(t)
        return _polar_trajectory(t[order], fwd[:, order], theta[order], self.thrust.mass(t[order]))


class _CartesianCase(_Case):
    dimension = "3d"

    def __init__(self, req: TransferRequest):
        self.req = req
        self.formulation = req.formulation
        self.radius = float(req.radius)
        self.u_f = float(req.radial_velocity)
        self.v_f = float(req.tangential_velocity) or math.sqrt(1.0 / self.radius)
        self.k = problems.orbit_normal(math.radians(req.inclination_deg), math.radians(req.raan_deg))
        self.h_target = self.k * self.radius * self.v_f
        self.thrust = Thrust(float(req.thrust), float(req.mdot))
        # The "radius" form (r, u, v_t, h_x, h_y) reduces to the 2D conditions when coplanar and converges
        # in far fewer iterates there and at 45 deg; it loses h_z to first order for (near-)polar targets,
        # where the full "momentum" form (h, u, v_t) is used.
        self.primary_form = "radius" if abs(self.k[2]) >= 0.1 else "momentum"

    def problem(self, form="momentum"):
        return problems.cartesian_problem(self.h_target, self.u_f, self.v_f, problems.fixed_thrust(self.thrust),
                                          self.formulation, form)

    def guess_from_model(self):
        g = models.model_guess(self.radius, self.thrust.thrust, self.req.spiral_tf)
        return self.guess_from_named({**models.cartesian_costates_from_polar(g.lambda_u, g.lambda_v),
                                      "tf": g.tf}), g.region

    def guess_from_named(self, named):
        if "lambda_xdot" not in named:   # from a 2D solution or guess
            scale = float(named.get("lambda_r", 1.0))
            named = {**models.cartesian_costates_from_polar(float(named["lambda_u"]) / scale,
                                                             float(named["lambda_v"]) / scale),
                     "tf": named["tf"]}
        else:
            scale = float(named.get("lambda_x", 1.0))
            named = {key: (float(value) / scale if key.startswith("lambda") else value)
                     for key, value in named.items()}
        return np.r_[problems.unknowns_from_costates(named, self.formulation), float(named["tf"])]

    def named(self, P):
        return problems.costates_from_unknowns(P[:-1], self.formulation)

    def tf_max(self):
        return _burnout(self.thrust.mdot)

    def transversality(self, P):
        """k . L at t = 0 and at tf (must both vanish for the optimal formulation)."""
        prob = self.problem()
        z0 = prob.initial_state(P[:-1])
        _, states = _sample(dynamics.cartesian_rhs, z0, self.thrust, float(P[-1]), 2)
        return {"k_dot_L0": float(self.k @ problems.angular_costate_momentum(states[:, 0])),
                "k_dot_Lf": float(self.k @ problems.angular_costate_momentum(states[:, -1])),
                "lambda_y_minus_lambda_xdot": float(z0[7] - z0[9])}

    def trajectory(self, P, n):
        z0 = self.problem().initial_state(P[:-1])
        t, states = _sample(dynamics.cartesian_rhs, z0, self.thrust, float(P[-1]), n)
        lam_v = states[9:12]
        direction = (lam_v / np.linalg.norm(lam_v, axis=0)).T
        alpha, beta = dynamics.cartesian_thrust_angles(*lam_v)
        return Trajectory(t, states[0:3].T, states[3:6].T, direction, self.thrust.mass(t), states[6:12].T,
                          problems.CARTESIAN_COSTATE_NAMES, {"alpha": alpha, "beta": beta})


def _sample(rhs, z0, thrust: Thrust, tf: float, n: int, theta: bool = False):
    """Integrate the state/costate system (no sensitivities) and sample it at n points of [0, tf]."""
    def fun(t, y):
        a = thrust.acceleration(t)
        f = np.asarray(rhs(y[:z0.size], a), dtype=float)
        return np.append(f, y[2] / y[0]) if theta else f      # theta' = v / r
    y0 = np.append(z0, 0.0) if theta else z0
    t_eval = np.linspace(0.0, tf, max(int(n), 2))
    sol = solve_ivp(fun, (0.0, tf), y0, method="DOP853", rtol=1e-12, atol=1e-12, t_eval=t_eval)
    return sol.t, sol.y


def _polar_trajectory(t, states, theta, mass):
    r, u, v, lam_r, lam_u, lam_v = states
    radial = np.stack([np.cos(theta), np.sin(theta), np.zeros_like(theta)], axis=1)
    along = np.stack([-np.sin(theta), np.cos(theta), np.zeros_like(theta)], axis=1)
    rho = np.hypot(lam_u, lam_v)
    direction = radial * (lam_u / rho)[:, None] + along * (lam_v / rho)[:, None]
    return Trajectory(t, radial * r[:, None], radial * u[:, None] + along * v[:, None], direction, mass,
                      np.stack([lam_r, lam_u, lam_v], axis=1), ("lambda_r", "lambda_u", "lambda_v"),
                      {"phi": dynamics.polar_thrust_angle(lam_u, lam_v)})


def _make_case(req: TransferRequest) -> _Case:
    three_d = req.dimension == "3d" or (req.dimension == "auto" and req.inclination_deg != 0.0)
    if three_d:
        return _CartesianCase(req)
    if req.radius < 1.0:
        return _ReversedPolarCase(req)
    return _PolarCase(req)


# ---------------------------------------------------------------- solving

def _history_rows(case: _Case, result: NewtonResult, stage: str, start: int) -> list[dict]:
    rows = []
    for i, it in enumerate(result.history):
        rows.append({"iteration": start + i + 1, "stage": stage, "tf": float(it.P[-1]) * case.tf_scale,
                     "unknowns": [float(x) for x in it.P[:-1]], "residual_norm": it.residual_norm,
                     "scale": it.scale, **({"rejected": True} if it.rejected else {})})
    return rows


def _initial_point(case: _Case, req: TransferRequest):
    guess = req.initial_guess
    if guess is None:
        P0, region = case.guess_from_model()
        return P0, region
    if isinstance(guess, TransferSolution):
        named = {**guess.costates, "tf": guess.tf}
        if guess.reversed_costates:
            named.update({f"reversed_{k}": v for k, v in guess.reversed_costates.items()})
    elif isinstance(guess, Mapping):
        named = dict(guess)
    elif isinstance(guess, (list, tuple, np.ndarray)) and len(guess) in (3, 7):
        names = ("tf", "lambda_u", "lambda_v") if len(guess) == 3 else ("tf",) + problems.CARTESIAN_COSTATE_NAMES
        named = dict(zip(names, (float(x) for x in guess)))
    else:
        raise ValueError("initial_guess: expected a TransferSolution, a mapping, or [tf, lambda_u, lambda_v] / "
                         f"[tf, lambda_x, ..., lambda_zdot], got {guess!r:.80}")
    if "tf" not in named:
        raise ValueError("initial_guess: needs 'tf'")
    tf = _finite("initial_guess", named["tf"])
    if tf <= 0.0:
        raise ValueError(f"initial_guess: tf must be > 0, got {tf}")
    if tf >= _burnout(float(req.mdot)):
        raise ValueError(f"initial_guess: tf = {tf} is beyond the mass burnout time {_burnout(float(req.mdot))}")
    try:
        P0 = case.guess_from_named(named)
    except KeyError as exc:
        raise ValueError(f"initial_guess: missing costate {exc.args[0]!r}") from None
    if not np.all(np.isfinite(P0)):
        raise ValueError("initial_guess: costates must be finite")
    return P0, "user"


STALL_WINDOW = 25      # iterates without a 10% drop of |F| that count as a stall (when a fallback exists)
CONTINUATION_TOL = 1e-8


def _newton(case, P0, req, form="momentum", max_iterations=None, tol=None, stall_window=None):
    return limited_newton(case.problem(form), P0, tol=tol or req.tol,
                          max_iterations=max_iterations or req.max_iterations, tf_max=case.tf_max(),
                          stall_window=stall_window)


def _method(case: _Case, req: TransferRequest) -> str:
    """``auto``: multiple shooting for 2D raising from the models and for 3D from a given solution
    (Table 3's polar ellipse from the 45 deg one: 9 iterates against single shooting's 35); single
    shooting for 3D from the models (its radius form is quicker there), for continuation in 2D (one or
    two iterates) and for orbit lowering (tf-dependent mass profile)."""
    if req.method != "auto":
        return req.method
    if isinstance(case, _ReversedPolarCase):
        return "single"
    given = req.initial_guess is not None
    if isinstance(case, _CartesianCase):
        return "multiple" if given else "single"
    return "single" if given else "multiple"


def _single(case: _Case, P0, req: TransferRequest, stall, start: int = 0):
    if isinstance(case, _CartesianCase):
        result, rows = _newton_in_form(case, P0, req, case.primary_form, stall)
        for i, row in enumerate(rows):
            row["iteration"] = start + i + 1
        return result, rows
    result = _newton(case, P0, req, stall_window=stall)
    return result, _history_rows(case, result, "newton", start)


def solve_transfer(req: TransferRequest) -> TransferSolution:
    """Solve the minimum-time transfer of ``req`` by shooting (see module doc for units).

    ``single`` (the paper's method): Newton + the limiter (18) from the costate models (or
    ``req.initial_guess``). ``multiple``: multiple shooting, then a single-shooting polish; in 2D from
    :func:`models.multiple_shooting_guess`. If that does not converge and ``req.fallback`` is set,
    falls back to: single shooting (after multiple), then for 3D multiple shooting and the alternative
    written form of the final conditions, then continuation (in thrust for 2D, in inclination/final
    velocity for 3D). Raises ValueError for invalid input and when the mass is exhausted before the
    transfer can end.
    """
    validate(req)
    case = _make_case(req)
    method = _method(case, req)
    if method == "multiple" and req.initial_guess is None and type(case) is _PolarCase:
        P0, region = case.guess_for_multiple()
    else:
        P0, region = _initial_point(case, req)
    if P0[-1] >= case.tf_max():
        raise _mass_error("mdot", P0[-1] * case.tf_scale, float(req.mdot))
    stall = STALL_WINDOW if req.fallback else None
    fallback = None
    if method == "multiple":
        result, history = _multiple_then_polish(case, P0, req)
        if not result.converged and req.fallback:
            method, fallback = "single", "single-shooting"
            P0, region = _initial_point(case, req)
            result, more = _single(case, P0, req, stall, len(history))
            history += more
    else:
        result, history = _single(case, P0, req, stall)
    if not result.converged and req.fallback and method == "single":
        result, extra_rows, more = _fallbacks(case, req, P0, result,
                                              multiple=fallback is None and req.method != "single")
        fallback = more if fallback is None or more is None else f"{fallback}, {more}"
        for row in extra_rows:
            row["iteration"] = len(history) + 1
            history.append(row)
    P = result.P
    if not result.converged and P[-1] > 0.95 * case.tf_max():
        raise _mass_error("mdot", P[-1] * case.tf_scale, float(req.mdot))
    guess_named = {**case.named(P0), "tf": float(P0[-1]) * case.tf_scale} if not isinstance(case, _ReversedPolarCase) \
        else {"reversed_lambda_u": float(P0[0]), "reversed_lambda_v": float(P0[1]), "tf": float(P0[-1]) * case.tf_scale}
    solution = TransferSolution(
        converged=result.converged, tf=float(P[-1]) * case.tf_scale, costates=case.named(P),
        iterations=len(history), history=history, initial_guess=guess_named, region=region,
        formulation=case.formulation, message=result.message, residual_norm=result.history[-1].residual_norm,
        dimension=case.dimension, request=req, fallback=fallback, method=method, _case=case, _P=P.copy())
    if isinstance(case, _CartesianCase):
        solution.transversality = case.transversality(P)
    if isinstance(case, _ReversedPolarCase):
        solution.reversed_costates = {"lambda_r": 1.0, "lambda_u": float(P[0]), "lambda_v": float(P[1])}
    return solution


def _multiple_then_polish(case: _Case, P0, req: TransferRequest, max_iterations: int | None = None):
    """Multiple shooting to MULTIPLE_TOL, then single shooting from its (p, tf) to req.tol, all within
    ``max_iterations`` (default req.max_iterations) iterates. The polish starts at the point multiple
    shooting ended on, so that point is counted once. 3D: the full h-vector ("momentum") form."""
    problem = case.problem()
    budget = max_iterations or req.max_iterations
    ms = multiple_shooting_newton(problem, P0, segments=SEGMENTS, tol=max(req.tol, MULTIPLE_TOL),
                                  max_iterations=budget, tf_max=case.tf_max())
    rows = _history_rows(case, ms, "multiple-shooting", 0)
    if not ms.converged:
        return ms, rows
    polish = limited_newton(problem, ms.P, tol=req.tol, tf_max=case.tf_max(),
                            max_iterations=max(1, budget - ms.iterations + 1))
    more = _history_rows(case, polish, "single-shooting-polish", ms.iterations - 1)[1:]
    polish.message = f"{ms.message}; single shooting: {polish.message}"
    polish.history = ms.history + polish.history[1:]
    return polish, rows + more


def _newton_in_form(case, P0, req, form, stall_window=None):
    """3D Newton in one written form of the final conditions; a ``radius``-form solution is then
    checked against the full ``momentum`` form (h vector, which also fixes the sign of h_z) and
    polished in it if needed (those iterates are counted)."""
    result = _newton(case, P0, req, form=form, stall_window=stall_window)
    rows = _history_rows(case, result, f"newton-{form}-form", 0)
    if not result.converged or form == "momentum":
        return result, rows
    check = limited_newton(case.problem("momentum"), result.P, tol=max(10.0 * req.tol, 1e-9), max_iterations=1)
    if check.converged:
        return result, rows
    polish = _newton(case, result.P, req, form="momentum", max_iterations=10)
    return polish, rows + _history_rows(case, polish, "polish-momentum-form", 0)


def _fallbacks(case, req, P0, first: NewtonResult, multiple: bool = True):
    """After single shooting failed. ``multiple``: 3D may try multiple shooting (not when the caller
    asked for the paper's single shooting, nor after multiple shooting already failed)."""
    rows: list[dict] = []
    if isinstance(case, _CartesianCase):
        # multiple shooting in the full h-vector form first: for polar targets it converges in a
        # fraction of the iterates the other written form needs (Table 3's polar ellipse: 8 against 30)
        if multiple:
            result, more = _multiple_then_polish(case, P0, req, max_iterations=MULTIPLE_FALLBACK_ITERATIONS)
            rows += more
            if result.converged:
                return result, rows, "multiple-shooting"
        other = "momentum" if case.primary_form == "radius" else "radius"
        if other == "momentum" or abs(case.k[2]) >= POLAR_RADIUS_FORM_LIMIT:
            second, more = _newton_in_form(case, P0, req, other, STALL_WINDOW)
            rows += more
            if second.converged:
                return second, rows, f"{other}-form"
        result, more = _inclination_continuation(case, req)
        rows += more
        return result, rows, "inclination-continuation"
    if first.message.startswith("iteration limit"):
        # still descending at the limit (no stall): (18) crawls when a large tf correction dominates
        # |dP| (R = 100, A = 0.01 needs ~160 iterates from eq. 17); give it more iterates first
        longer = limited_newton(case.problem(), first.P, tol=req.tol, max_iterations=3 * req.max_iterations,
                                tf_max=case.tf_max(), stall_window=STALL_WINDOW)
        rows += _history_rows(case, longer, "newton-extended", 0)[1:]     # its first iterate is first's last
        if longer.converged:
            return longer, rows, "extended-iterations"
    if isinstance(case, _ReversedPolarCase):
        return first, rows, None
    result, more = _thrust_continuation(case, req)
    rows += more
    return result, rows, "thrust-continuation"


def _continue(make_case, p_start, p_end, P_start, req, stage, first_step, extrapolate=None,
              max_steps: int = 200, multiple: bool = False):
    """Walk the scalar parameter from p_start to p_end, warm-starting Newton from the last solution
    (``multiple``: multiple shooting + polish, which takes far longer steps in inclination).
    The step grows by 1.5x after an easy step (<= 6 iterates; 10 for multiple shooting) and halves
    after a failure. Intermediate solves stop at CONTINUATION_TOL, the last one at req.tol."""
    easy = 10 if multiple else 6
    rows, P, p_done, previous = [], P_start, p_start, None
    step = first_step
    direction = 1.0 if p_end > p_start else -1.0
    result = None
    for _ in range(max_steps):
        p_next = p_done + direction * min(abs(step), abs(p_end - p_done))
        last = abs(p_next - p_end) <= 1e-12 * max(1.0, abs(p_end))
        case = make_case(p_end if last else p_next)
        P_guess = extrapolate(P, previous, p_done, p_next) if extrapolate else P
        tol = req.tol if last else CONTINUATION_TOL
        if multiple:
            result, more = _multiple_then_polish(case, P_guess, req.replace(tol=tol), max_iterations=30)
            for row in more:
                row["stage"] = f"{stage} {p_next:.6g} ({row['stage']})"
            rows += more
        else:
            result = _newton(case, P_guess, req, max_iterations=30, tol=tol)
            rows += _history_rows(case, result, f"{stage} {p_next:.6g}", 0)
        if result.converged:
            if last:
                return result, rows
            previous, P, p_done = (P, p_done), result.P, p_next
            if result.iterations <= easy:
                step *= 1.5
        else:
            step *= 0.5
            if abs(step) < 1e-6 * max(1.0, abs(p_end - p_start)):
                break
    return result, rows


def _thrust_continuation(case: _PolarCase, req: TransferRequest):
    """Continuation in log(thrust) from an easy case (S = 6, elliptic region) to the requested T."""
    R, T = case.radius, case.thrust.thrust
    T_easy = (R - 1.0) / 6.0 ** 2
    easy = _PolarCase(req.replace(thrust=T_easy))
    P_easy, _ = easy.guess_from_model()
    first = _newton(easy, P_easy, req, tol=CONTINUATION_TOL)
    rows = _history_rows(easy, first, f"thrust-continuation {T_easy:.6g}", 0)
    if not first.converged:
        return first, rows

    def extrapolate(P, previous, x_done, x_next):
        """Secant predictor in x = log T: costates linearly, tf in log (tf ~ 1/A to start with)."""
        P = P.copy()
        if previous is None:
            P[-1] *= math.exp(x_done - x_next)
            return P
        P_prev, x_prev = previous
        w = (x_next - x_done) / (x_done - x_prev)
        P[:-1] += w * (P[:-1] - P_prev[:-1])
        P[-1] *= math.exp(w * (math.log(P[-1]) - math.log(P_prev[-1])))
        return P

    result, more = _continue(lambda x: _PolarCase(req.replace(thrust=math.exp(x))), math.log(T_easy),
                             math.log(T), first.P, req, "thrust-continuation", first_step=math.log(1 / 0.7),
                             extrapolate=extrapolate)
    return result, rows + more


def _inclination_continuation(case: _CartesianCase, req: TransferRequest):
    """Continuation from the coplanar 2D solution in inclination and final velocity."""
    planar_req = req.replace(inclination_deg=0.0, dimension="2d", initial_guess=None,
                             radial_velocity=0.0, tangential_velocity=0.0)
    planar = solve_transfer(planar_req)
    rows = list(planar.history)
    if not planar.converged:
        first = NewtonResult(case.guess_from_named({**planar.costates, "tf": planar.tf}), False,
                             [], planar.message)
        return first, rows
    v_circ = math.sqrt(1.0 / case.radius)

    def case_at(s):
        return _CartesianCase(req.replace(inclination_deg=s * req.inclination_deg,
                                          radial_velocity=s * case.u_f,
                                          tangential_velocity=v_circ + s * (case.v_f - v_circ)))
    P0 = case_at(0.0).guess_from_named({**planar.costates, "tf": planar.tf})
    multiple = req.method != "single"
    step_deg = 30.0 if multiple else 10.0
    result, more = _continue(case_at, 0.0, 1.0, P0, req, "inclination-continuation",
                             first_step=min(1.0, step_deg / max(req.inclination_deg, 1e-9)), multiple=multiple)
    return result, rows + more
