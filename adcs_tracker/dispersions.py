"""Monte Carlo dispersions of the closed loop (ROS-free): what ``config/dispersions.yaml`` describes, one
run's sampled values, and the sensor / actuator / disturbance models both simulation paths share.

A run is named by its seed S. Its values come from ``numpy.random.default_rng([S, 0])`` in a fixed
order (inertia, wheel axes, torque scales, initial errors, constant torque), its sensor noise from
``default_rng([S, 1])``, with the estimator in the loop its sensor units' noise factors
(:meth:`Dispersions.sensor_scales`) from ``default_rng([S, 2])``, so the same (file, S) is the same run on any machine, in any batch, on any worker.

Inertia is physical by construction: principal moments satisfying the triangle inequality
(J1 + J2 >= J3, :func:`adcs_planner.spacecraft.inertia_violation`) with randomly rotated principal axes,
or element-wise percentage perturbations (moments: of themselves; products of inertia: of the mean
moment) redrawn until physical. Eq. 76's J~ (the paper's plant) is not
physical and is never sampled.

The loop the models describe (``adcs_tracker.simulate.simulate`` serially, ``adcs_tracker.batch``
vectorized): the tracker sees y_k = :func:`measure` (x_k) (noise, rate quantization), commands
c_k = sat(u_ff_k - K_k dx(y_k)); the plant receives c_{k-d} (d = command delay, c_{-1} = c_0) through
:func:`actuate` (torque quantization, then the motor scale 1 + e_i), then saturates and cuts it at the
momentum limit as ever; the body feels tau_d = constant + gravity gradient (:func:`disturbance_torque`).
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from adcs_planner.config_paths import find_config
from adcs_planner.config_reader import ConfigFileError, merge_sections, read_config_file
from adcs_planner.quaternion import axis_angle_to_quat, quat_exp, quat_multiply, quat_to_dcm
from adcs_planner.scenario.earth import MU_EARTH
from adcs_planner.spacecraft import Spacecraft, inertia_violation
from adcs_planner.state import MOMENTUM, QUAT, RATE

DEFAULT_CONFIG = "dispersions.yaml"
ARCSEC = math.pi / (180.0 * 3600.0)
N_NOISE = 10                    # [attitude (3) rad, rate (3) rad/s, momentum (4) N m s]

DEFAULTS = {
    "inertia": {"mode": "principal", "moment_sigma": 0.05, "axis_sigma_deg": 2.0, "percent": 0.10,
                "max_draws": 100},
    "wheels": {"misalignment_deg": 0.5, "torque_scale_sigma": 0.02},
    "actuators": {"torque_lsb": 1.0e-5, "command_delay_steps": 1},
    "sensors": {"attitude_noise_arcsec": 10.0, "rate_noise": 1.0e-5, "rate_lsb": 1.0e-6,
                "momentum_noise": 1.0e-4},
    "initial": {"attitude_error_deg": 0.5, "rate_error": 1.0e-3},
    "disturbances": {"constant_torque": 1.0e-5, "gravity_gradient": True, "scenario": "scenario_default.yaml"},
    "onboard_sensors": {"gyro_arw_sigma": 0.10, "gyro_rrw_sigma": 0.20, "star_tracker_noise_sigma": 0.10},
}
ONBOARD_SENSORS = "onboard_sensors"     # read only with the estimator in the loop (gnc montecarlo --onboard)
_TEXT = {("inertia", "mode"), ("disturbances", "scenario")}
_FLAGS = {("disturbances", "gravity_gradient")}
INERTIA_MODES = ("principal", "percent", "none")


def _check(cfg: dict, source: str) -> dict:
    for sec, vals in cfg.items():
        for key, v in vals.items():
            where = f"{sec}.{key}"
            if (sec, key) in _TEXT:
                if not isinstance(v, str):
                    raise ConfigFileError(source, where, f"expected text, got {v!r:.60}")
            elif (sec, key) in _FLAGS:
                if not isinstance(v, bool):
                    raise ConfigFileError(source, where, f"expected true or false, got {v!r:.60}")
            elif isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                raise ConfigFileError(source, where, f"expected a finite number >= 0, got {v!r:.60}")
    if cfg["inertia"]["mode"] not in INERTIA_MODES:
        raise ConfigFileError(source, "inertia.mode", f"expected one of {INERTIA_MODES}, "
                                                      f"got {cfg['inertia']['mode']!r}")
    if cfg["actuators"]["command_delay_steps"] not in (0, 1):
        raise ConfigFileError(source, "actuators.command_delay_steps", "expected 0 or 1")
    if cfg["inertia"]["max_draws"] < 1:
        raise ConfigFileError(source, "inertia.max_draws", "expected at least 1")
    return cfg


@dataclass(frozen=True, eq=False)
class Dispersions:
    """The campaign's dispersion settings (the file's sections, defaults filled in)."""
    config: dict = field(default_factory=lambda: copy.deepcopy(DEFAULTS))
    source: str = "defaults"

    @classmethod
    def from_dict(cls, data: dict | None, source: str = "dispersions") -> "Dispersions":
        return cls(_check(merge_sections(data, DEFAULTS, source), source), source)

    @classmethod
    def load(cls, path: str | Path | None = None) -> "Dispersions":
        path = Path(path) if path is not None else find_config(DEFAULT_CONFIG)
        return cls.from_dict(read_config_file(path, "dispersions"), str(path))

    @classmethod
    def none(cls) -> "Dispersions":
        """Nothing dispersed (the nominal spacecraft in the plant, exact sensors and actuators)."""
        zero = {sec: {k: (v if isinstance(v, (str, bool)) else 0) for k, v in vals.items()}
                for sec, vals in DEFAULTS.items()}
        zero["inertia"].update(mode="none", max_draws=1)
        zero["disturbances"]["gravity_gradient"] = False
        return cls(zero, "none")

    def __getitem__(self, sec: str) -> dict:
        return self.config[sec]

    @property
    def delay(self) -> int:
        return int(self["actuators"]["command_delay_steps"])

    def orbit(self):
        """The scenario's orbit (for the gravity gradient), or None when that is off."""
        if not self["disturbances"]["gravity_gradient"]:
            return None
        from adcs_planner.scenario import load_scenario
        name = self["disturbances"]["scenario"]
        path = Path(name) if Path(name).is_file() else find_config(name)
        return load_scenario(path).orbit

    def sensor_scales(self, seeds) -> np.ndarray:
        """(B, 4) factors of the sensors' datasheet noise for runs ``seeds``: [ARW, RRW, star-tracker
        cross-boresight, roll], each exp(sigma N(0, 1)) (log-normal: a unit is never noiseless), from
        ``default_rng([S, 2])`` in that order (``onboard_sensors``; the filter keeps the datasheet values)."""
        c = self[ONBOARD_SENSORS]
        sigma = np.array([c["gyro_arw_sigma"], c["gyro_rrw_sigma"]] + [c["star_tracker_noise_sigma"]] * 2)
        z = np.stack([np.random.default_rng([int(s), 2]).standard_normal(4) for s in seeds])
        return np.exp(sigma * z)

    def sample(self, seed: int, nominal: Spacecraft, x0, orbit=None) -> "RunDispersion":
        """The dispersed run ``seed`` about the nominal spacecraft and initial state x0 (11,)."""
        rng = np.random.default_rng([int(seed), 0])
        J = sample_inertia(rng, nominal.J, self["inertia"])
        A_r = misalign_axes(rng, nominal.A_r, math.radians(self["wheels"]["misalignment_deg"]))
        scale = 1.0 + self["wheels"]["torque_scale_sigma"] * rng.standard_normal(4)
        dphi = math.radians(self["initial"]["attitude_error_deg"]) * rng.standard_normal(3)
        dw = self["initial"]["rate_error"] * rng.standard_normal(3)
        tau = self["disturbances"]["constant_torque"] * rng.standard_normal(3)
        x = np.array(x0, dtype=float)
        x[QUAT] = quat_multiply(x[QUAT], quat_exp(dphi))
        x[RATE] += dw
        s = self["sensors"]
        sigma = np.array([s["attitude_noise_arcsec"] * ARCSEC] * 3 + [s["rate_noise"]] * 3
                         + [s["momentum_noise"]] * 4)
        a = self["actuators"]
        return RunDispersion(seed=int(seed), spacecraft=replace(nominal, J=J, A_r=A_r, name=f"{nominal.name}-mc{seed}"),
                             x0=x, torque_scale=scale, tau_const=tau, initial_attitude_error=dphi,
                             initial_rate_error=dw, noise_sigma=sigma, rate_lsb=float(s["rate_lsb"]),
                             torque_lsb=float(a["torque_lsb"]), delay=self.delay, orbit=orbit)


def sample_inertia(rng, J_nominal, cfg: dict) -> np.ndarray:
    """A physical inertia about J_nominal (module docstring); ValueError after ``max_draws`` failures."""
    J0 = np.asarray(J_nominal, dtype=float)
    mode = cfg["mode"]
    if mode == "none":
        return J0.copy()
    m0, V0 = np.linalg.eigh(J0)
    for _ in range(int(cfg["max_draws"])):
        if mode == "principal":
            m = m0 * (1.0 + cfg["moment_sigma"] * rng.standard_normal(3))
            R = quat_to_dcm(axis_angle_to_quat(_unit(rng), math.radians(cfg["axis_sigma_deg"]) * rng.standard_normal()))
            V = R @ V0
            J = V @ np.diag(m) @ V.T
        else:
            e = cfg["percent"] * rng.uniform(-1.0, 1.0, 6)
            iu = np.triu_indices(3)
            D = np.zeros((3, 3))
            D[iu] = e
            D = D + np.triu(D, 1).T
            J = J0 + np.where(np.eye(3, dtype=bool), D * J0, D * np.trace(J0) / 3.0)
        J = 0.5 * (J + J.T)
        if np.linalg.eigvalsh(J).min() > 0.0 and not inertia_violation(J):
            return J
    raise ValueError(f"dispersions: inertia: no physical inertia in {cfg['max_draws']} draws "
                     f"(mode {mode}); lower the dispersion")


def _unit(rng) -> np.ndarray:
    v = rng.standard_normal(3)
    return v / np.linalg.norm(v)


def misalign_axes(rng, A_r, sigma: float) -> np.ndarray:
    """Each column a_i tilted by an angle ~ N(0, sigma) about a random axis perpendicular to it (|a_i| kept)."""
    A = np.array(A_r, dtype=float)
    for i in range(A.shape[1]):
        a = A[:, i]
        p = np.cross(a, _unit(rng))
        p /= np.linalg.norm(p)
        A[:, i] = quat_to_dcm(axis_angle_to_quat(p, sigma * rng.standard_normal())) @ a
    return A


def gravity_gradient(q, J, r_eci) -> np.ndarray:
    """Gravity-gradient torque 3 mu / R^3 (n x J n) [N m], n the unit nadir-to-satellite vector in the body
    frame, n = R(q)^T r / R (q body -> ECI (..., 4), normalized here; J (..., 3, 3); r_eci (3,) [m])."""
    r_eci = np.asarray(r_eci, dtype=float)
    R = math.sqrt(float(r_eci @ r_eci))
    n0, n1, n2 = (r_eci / R).tolist()
    q = np.asarray(q, dtype=float)
    s = 1.0 / np.sum(q * q, axis=-1)
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    xx, yy, zz, xy, xz, yz, xw, yw, zw = x * x, y * y, z * z, x * y, x * z, y * z, x * w, y * w, z * w
    b0 = n0 + 2.0 * s * (-(yy + zz) * n0 + (xy + zw) * n1 + (xz - yw) * n2)        # R(q)^T n (columns)
    b1 = n1 + 2.0 * s * ((xy - zw) * n0 - (xx + zz) * n1 + (yz + xw) * n2)
    b2 = n2 + 2.0 * s * ((xz + yw) * n0 + (yz - xw) * n1 - (xx + yy) * n2)
    J = np.asarray(J, dtype=float)
    h0 = J[..., 0, 0] * b0 + J[..., 0, 1] * b1 + J[..., 0, 2] * b2
    h1 = J[..., 1, 0] * b0 + J[..., 1, 1] * b1 + J[..., 1, 2] * b2
    h2 = J[..., 2, 0] * b0 + J[..., 2, 1] * b1 + J[..., 2, 2] * b2
    k = 3.0 * MU_EARTH / R ** 3
    return k * np.stack([b1 * h2 - b2 * h1, b2 * h0 - b0 * h2, b0 * h1 - b1 * h0], axis=-1)


def measure(x, noise, rate_lsb: float) -> np.ndarray:
    """What the tracker sees of state(s) x (..., 11): attitude rotated by the noise's small body rotation,
    rates plus noise quantized to ``rate_lsb``, rotor momenta plus noise (noise (..., 10))."""
    y = np.array(x, dtype=float)
    y[..., QUAT] = quat_multiply(y[..., QUAT], quat_exp(noise[..., 0:3]))
    w = y[..., RATE] + noise[..., 3:6]
    y[..., RATE] = rate_lsb * np.round(w / rate_lsb) if rate_lsb > 0.0 else w
    y[..., MOMENTUM] += noise[..., 6:10]
    return y


def actuate(c, torque_scale, torque_lsb: float) -> np.ndarray:
    """The torque the motors are driven with for command(s) c (..., 4): quantized, then scaled (1 + e_i)."""
    c = np.asarray(c, dtype=float)
    if torque_lsb > 0.0:
        c = torque_lsb * np.round(c / torque_lsb)
    return c * torque_scale


@dataclass(eq=False)
class RunDispersion:
    """One run's sampled values (see :meth:`Dispersions.sample`)."""
    seed: int
    spacecraft: Spacecraft        # the plant: dispersed J (physical) and misaligned A_r
    x0: np.ndarray                # (11,) initial state with the initial errors
    torque_scale: np.ndarray      # (4,) 1 + e_i
    tau_const: np.ndarray         # (3,) constant body disturbance [N m]
    initial_attitude_error: np.ndarray   # (3,) [rad] body rotation applied to the reference's q0
    initial_rate_error: np.ndarray       # (3,) [rad/s]
    noise_sigma: np.ndarray       # (10,) 1-sigma of the sensor noise
    rate_lsb: float
    torque_lsb: float
    delay: int
    orbit: object = None          # CircularOrbit for the gravity gradient, or None

    def noise(self, steps: int) -> np.ndarray:
        """Sensor noise (steps + 1, 10) for states 0..steps (stream [seed, 1])."""
        return self.noise_stream()(steps + 1)

    def noise_stream(self):
        """``draw(n)`` -> the next n rows of this run's sensor noise (n, 10): drawing in blocks gives the
        same numbers as :meth:`noise` at once (one generator, read in order)."""
        rng = np.random.default_rng([self.seed, 1])
        return lambda n: rng.standard_normal((n, N_NOISE)) * self.noise_sigma

    def disturbance(self):
        """The plant's disturbance callable (t, x) -> (3,) [N m] (constant + gravity gradient)."""
        return disturbance_torque(self.tau_const, self.spacecraft.J, self.orbit)

    def sensor(self, steps: int):
        noise = self.noise(steps)
        return lambda k, x: measure(x, noise[k], self.rate_lsb)

    def actuator(self):
        return lambda k, c: actuate(c, self.torque_scale, self.torque_lsb)

    def summary(self) -> dict:
        """The sampled values as plain floats (one results-store row's ``sampled`` part)."""
        sc = self.spacecraft
        return {"J_principal": np.linalg.eigvalsh(sc.J).tolist(), "J": sc.J.tolist(),
                "A_r": sc.A_r.tolist(), "torque_scale": self.torque_scale.tolist(),
                "tau_const": self.tau_const.tolist(),
                "initial_attitude_error_deg": math.degrees(float(np.linalg.norm(self.initial_attitude_error))),
                "initial_rate_error": float(np.linalg.norm(self.initial_rate_error))}


def disturbance_torque(tau_const, J, orbit):
    """(t, x) -> constant + gravity-gradient torque (vectorized over x (..., 11) with J (..., 3, 3))."""
    tau_const = np.asarray(tau_const, dtype=float)
    if orbit is None:
        return lambda t, x: np.broadcast_to(tau_const, np.shape(x)[:-1] + (3,))

    def f(t, x):
        r, _ = orbit.state(float(t))
        return tau_const + gravity_gradient(np.asarray(x)[..., QUAT], J, r)
    return f
