"""Reference trajectories: the planner's output and the tracker's input.

A reference is the PTR solution at its K nodes: times ``t`` [s], states ``x`` (K x 11: q scalar-last,
w [rad/s], rotor momenta r [N m s], eq. 1) and rotor torques ``u`` (K x 4 [N m], first-order hold between
nodes, eq. 41), plus which nodes are observations (for the LQR alpha-scaling, eq. 82) and the solver report.
Mirrors ``spacecraft_gnc_msgs/ReferenceTrajectory``. Files: ``.npz`` (compact) or ``.json``.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np


@dataclass
class SolverReport:
    converged: bool = False
    iterations: int = 0
    solve_time_s: float = 0.0
    J_vc: float = float("nan")               # virtual-control cost at the last iteration
    J_tr: float = float("nan")               # trust-region cost at the last iteration
    cost: float = float("nan")
    status: str = ""


@dataclass
class ReferenceTrajectory:
    t: np.ndarray                             # (K,) [s]
    x: np.ndarray                             # (K, 11)
    u: np.ndarray                             # (K, 4)  FOH node values
    observe: np.ndarray | None = None         # (K,) bool: node is an observation instant
    schedule_id: str = ""
    report: SolverReport = field(default_factory=SolverReport)

    def __post_init__(self):
        self.t = np.asarray(self.t, dtype=float).reshape(-1)
        self.x = np.asarray(self.x, dtype=float).reshape(len(self.t), 11)
        self.u = np.asarray(self.u, dtype=float).reshape(len(self.t), 4)
        if self.observe is None:
            self.observe = np.zeros(len(self.t), dtype=bool)
        self.observe = np.asarray(self.observe, dtype=bool).reshape(len(self.t))

    @property
    def K(self) -> int:
        return len(self.t)

    def u_at(self, t: np.ndarray | float) -> np.ndarray:
        """Rotor torques at time(s) ``t`` by the first-order hold of eq. 41 (clamped outside [t0, tf])."""
        t = np.asarray(t, dtype=float)
        return np.stack([np.interp(t, self.t, self.u[:, j]) for j in range(4)], axis=-1)

    def save(self, path: str | Path) -> Path:
        path = Path(path)
        rep = self.report.__dict__
        if path.suffix.lower() == ".json":
            path.write_text(json.dumps({
                "schedule_id": self.schedule_id, "t": self.t.tolist(), "x": self.x.tolist(),
                "u": self.u.tolist(), "observe": self.observe.tolist(),
                "report": {k: (None if isinstance(v, float) and not np.isfinite(v) else v)
                           for k, v in rep.items()}}))
        else:
            np.savez_compressed(path, t=self.t, x=self.x, u=self.u, observe=self.observe,
                                schedule_id=self.schedule_id, report=json.dumps(rep))
        return path

    @classmethod
    def load(cls, path: str | Path) -> "ReferenceTrajectory":
        path = Path(path)
        if path.suffix.lower() == ".json":
            d = json.loads(path.read_text())
            rep = {k: (float("nan") if v is None else v) for k, v in d.get("report", {}).items()}
            return cls(t=d["t"], x=d["x"], u=d["u"], observe=d.get("observe"),
                       schedule_id=d.get("schedule_id", ""), report=SolverReport(**rep))
        with np.load(path, allow_pickle=False) as z:
            rep = json.loads(str(z["report"])) if "report" in z else {}
            return cls(t=z["t"], x=z["x"], u=z["u"], observe=z["observe"] if "observe" in z else None,
                       schedule_id=str(z["schedule_id"]) if "schedule_id" in z else "",
                       report=SolverReport(**rep))
