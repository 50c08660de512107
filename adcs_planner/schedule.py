"""Pointing schedules: the input of the Minimum-Effort Multi-Target Pointing OPT (eq. 17).

A schedule is a sequence of desired attitudes ``{t_k, q_bar(t_k), w_bar(t_k)}`` at times measured from the
schedule start, plus the problem settings. SI units; quaternions scalar-last ``[x, y, z, w]`` (eq. 5),
body frame w.r.t. the inertial (ECI) frame. Mirrors ``spacecraft_gnc_msgs/PointingSchedule``.

Files: YAML (``.yaml``/``.yml``) or JSON (``.json``), written by :func:`save_schedule`.
"""
from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

FORMS = ("penalty", "constraint")


@dataclass
class AttitudeTarget:
    """One desired attitude sample (a term of eq. 17, or a constraint of eqs. 25-26)."""
    t: float                                  # [s] from schedule start
    q: tuple[float, float, float, float]      # desired orientation, scalar-last, unit norm
    w: tuple[float, float, float] = (0.0, 0.0, 0.0)  # desired body rate [rad/s]
    rate_constrained: bool = True             # include the gamma * ||w - w_bar|| term / eq. 26
    observation: bool = True                  # an observation instant (LQR alpha-scaling, eq. 82)
    label: str = ""                           # e.g. "region-3/point-17"


@dataclass
class PointingSchedule:
    schedule_id: str
    horizon: float                            # t_f [s] (fixed final time)
    K: int                                    # number of temporal nodes (eq. 38)
    q0: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)
    w0: tuple[float, float, float] = (0.0, 0.0, 0.0)
    r0: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)  # rotor momenta [N m s]
    targets: list[AttitudeTarget] = field(default_factory=list)
    gamma: float = 1e5                        # rate-error weight (eq. 17)
    rho: float = 1.0                          # control-effort weight (eq. 17)
    form: str = "penalty"                     # "penalty" (eq. 17) or "constraint" (eqs. 25-26)
    eps_q: float = 1e-3                       # eq. 25 tolerance (constraint form)
    eps_w: float = 1e-3                       # eq. 26 tolerance [rad/s] (constraint form)
    q_final: tuple[float, float, float, float] | None = None  # eq. 24; None leaves q(t_f) free
    w_final_zero: bool = True                 # eq. 24: w(t_f) = 0
    p_max: float | None = None                # eq. 27 [W]
    e_max: float | None = None                # eq. 28 [J]

    # -- views -------------------------------------------------------------------------------------
    @property
    def times(self) -> np.ndarray:
        return np.array([tg.t for tg in self.targets], dtype=float)

    @property
    def quaternions(self) -> np.ndarray:
        return np.array([tg.q for tg in self.targets], dtype=float).reshape(-1, 4)

    @property
    def rates(self) -> np.ndarray:
        return np.array([tg.w for tg in self.targets], dtype=float).reshape(-1, 3)

    @property
    def node_times(self) -> np.ndarray:
        """The K equally spaced node times on [0, horizon] (eq. 38)."""
        return np.linspace(0.0, self.horizon, self.K)

    @property
    def n_observations(self) -> int:
        return sum(1 for tg in self.targets if tg.observation)

    # -- (de)serialization ---------------------------------------------------------------------------
    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> "PointingSchedule":
        data = dict(data)
        targets = [AttitudeTarget(**{**tg, "q": tuple(tg["q"]), "w": tuple(tg.get("w", (0, 0, 0)))})
                   for tg in data.pop("targets", [])]
        for key in ("q0", "w0", "r0", "q_final"):
            if data.get(key) is not None:
                data[key] = tuple(float(v) for v in data[key])
        known = {f for f in cls.__dataclass_fields__}
        unknown = set(data) - known
        if unknown:
            raise ValueError(f"schedule: unknown field(s) {sorted(unknown)}")
        return cls(targets=targets, **data)


def save_schedule(schedule: PointingSchedule, path: str | Path) -> Path:
    path = Path(path)
    data = schedule.to_dict()
    if path.suffix.lower() in (".yaml", ".yml"):
        import yaml
        path.write_text(yaml.safe_dump(_plain(data), sort_keys=False))
    else:
        path.write_text(json.dumps(_plain(data), indent=1))
    return path


def load_schedule(path: str | Path) -> PointingSchedule:
    path = Path(path)
    text = path.read_text()
    if path.suffix.lower() in (".yaml", ".yml"):
        import yaml
        data = yaml.safe_load(text)
    else:
        data = json.loads(text)
    if not isinstance(data, dict):
        raise ValueError(f"{path}: a schedule file holds one mapping")
    return PointingSchedule.from_dict(data)


def _plain(obj):
    if isinstance(obj, dict):
        return {k: _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, np.ndarray)):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return str(obj)
    return obj
