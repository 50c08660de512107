"""The gyrostat plant flown in Basilisk (AVS Lab; ``bsk`` on PyPI, an extra: ``make setup-basilisk``),
with the interface of :class:`adcs_tracker.plant.GyrostatPlant`, so a caller (``simulate.simulate``'s
``plant_factory``, ``gnc track --backend basilisk``, a plant node's backend choice) can pick either.

The mapping that makes Basilisk's rigid hub with balanced reaction wheels the gyrostat of eq. 3:

* spin axes g_i = a_i / |a_i| (the A_r columns of Table 1 have norm 0.99619; Basilisk normalizes them);
* hub inertia I_hub = J + J_r sum_i g_i g_i^T: Basilisk's balanced-wheel model expects the wheels inside
  the hub and adds only their spin momentum J_r Omega_i g_i (Omega_i the wheel speed relative to the
  body), so the total momentum I_hub w + sum J_r Omega_i g_i equals eq. 3's J w + A_r r when
* wheel momentum h_i = J_r (g_i . w + Omega_i) = |a_i| r_i, and motor torque u_s,i = |a_i| u_i;
* attitude as the MRP sigma_BN = q_v / (1 + q_s) (q body -> ECI, scalar-last), and back
  q = [2 sigma, 1 - |sigma|^2] / (1 + |sigma|^2), put in the hemisphere of the previous q.

The commanded torque goes through the same saturation and momentum cut as the built-in plant
(``plant.limit_torque``) before Basilisk sees it. Basilisk integrates with its RK4 at the same substeps
(at most ``max_substep``). A disturbance torque is applied through ``extForceTorque``, evaluated at the
start of every substep (the built-in plant evaluates it at every RK4 stage: equal for a constant torque).

Basilisk also models what the built-in plant does not; ``friction`` (a dict of the factory's ``fCoulomb``,
``fStatic``, ``betaStatic``, ``cViscous``) turns on its wheel friction. A non-physical inertia such as
eq. 76's J~ is refused by Basilisk ("not a valid inertia tensor"): a ValueError here, before Basilisk runs.
"""
from __future__ import annotations

import math

import numpy as np

from adcs_planner.propagate import DEFAULT_MAX_SUBSTEP, n_substeps
from adcs_planner.quaternion import quat_align
from adcs_planner.spacecraft import Spacecraft, default_spacecraft, inertia_violation
from adcs_planner.state import MOMENTUM, NU, QUAT, RATE

from .limits import default_max_duration
from .plant import check_initial_state, disturbance_fn, limit_torque

RPM = 60.0 / (2.0 * math.pi)
NANO = 1_000_000_000


def available() -> bool:
    try:
        import Basilisk  # noqa: F401
    except ImportError:
        return False
    return True


def quat_to_mrp(q) -> np.ndarray:
    q = np.asarray(q, dtype=float)
    return q[..., :3] / (1.0 + q[..., 3:])


def mrp_to_quat(s) -> np.ndarray:
    s = np.asarray(s, dtype=float)
    s2 = np.sum(s * s, axis=-1, keepdims=True)
    return np.concatenate([2.0 * s, 1.0 - s2], axis=-1) / (1.0 + s2)


class BasiliskPlant:
    """GyrostatPlant's interface (``x``, ``t``, ``step_index``, ``last_applied``, ``reset``, ``step``)
    on a Basilisk simulation (module docstring)."""

    def __init__(self, spacecraft: Spacecraft | None = None, x0=None, dt: float = 1.0, disturbance=None,
                 t0: float = 0.0, max_substep: float = DEFAULT_MAX_SUBSTEP, momentum_limit: bool = True,
                 max_duration: float | None = None, friction: dict | None = None):
        self.spacecraft = spacecraft if spacecraft is not None else default_spacecraft()
        problem = inertia_violation(self.spacecraft.J)
        if problem:
            raise ValueError(f"basilisk plant: J: {problem}; Basilisk needs a physical inertia")
        self.dt = float(dt)
        if not (math.isfinite(self.dt) and self.dt > 0.0):
            raise ValueError(f"plant: dt must be positive, got {dt}")
        self.max_duration = default_max_duration(self.dt) if max_duration is None else float(max_duration)
        self.max_substep = float(max_substep)
        self.momentum_limit = bool(momentum_limit)
        self.disturbance = disturbance_fn(disturbance)
        self.friction = dict(friction or {})
        A = self.spacecraft.A_r
        self._norm = np.linalg.norm(A, axis=0)
        self._g = A / self._norm
        self.reset(x0, t0)

    def reset(self, x0=None, t0: float = 0.0) -> np.ndarray:
        from adcs_planner.state import make_state
        self.x = make_state() if x0 is None else check_initial_state(x0)
        self.t = float(t0)
        self.step_index = 0
        self.last_applied = np.zeros(NU)
        self._sim_ns = 0
        self._task_ns = None
        self._build()
        return self.x.copy()

    def _build(self) -> None:
        from Basilisk.architecture import messaging
        from Basilisk.simulation import extForceTorque, reactionWheelStateEffector, spacecraft
        from Basilisk.utilities import SimulationBaseClass, macros, simIncludeRW
        sc, x = self.spacecraft, self.x
        self._sim = SimulationBaseClass.SimBaseClass()
        proc = self._sim.CreateNewProcess("plant")
        n = n_substeps(self.dt, self.max_substep)
        self._task_ns = int(round(self.dt / n * NANO))
        proc.addTask(self._sim.CreateNewTask("dyn", self._task_ns))
        hub = spacecraft.Spacecraft()
        hub.ModelTag = "gyrostat"
        I_hub = sc.J + sc.J_r * self._g @ self._g.T
        hub.hub.mHub = float(sc.extra.get("mass", 100.0))
        hub.hub.r_BcB_B = [[0.0], [0.0], [0.0]]
        hub.hub.IHubPntBc_B = I_hub.tolist()
        hub.hub.r_CN_NInit = [[7.0e6], [0.0], [0.0]]
        hub.hub.v_CN_NInit = [[0.0], [0.0], [0.0]]
        hub.hub.sigma_BNInit = [[v] for v in quat_to_mrp(x[QUAT]).tolist()]
        hub.hub.omega_BN_BInit = [[v] for v in x[RATE].tolist()]
        factory = simIncludeRW.rwFactory()
        h = self._norm * x[MOMENTUM]                                   # wheel momentum |a_i| r_i
        omega = h / sc.J_r - self._g.T @ x[RATE]                       # wheel speed relative to the body
        fr = self.friction
        for i in range(NU):
            kw = {k: float(v) for k, v in fr.items()}
            factory.create("custom", self._g[:, i].tolist(), Js=float(sc.J_r), Omega=float(omega[i] * RPM),
                           RWModel=messaging.BalancedWheels, useRWfriction=bool(fr), useMaxTorque=False,
                           rWB_B=[0.0, 0.0, 0.0], label=f"rw{i}", **kw)
        self._rw = reactionWheelStateEffector.ReactionWheelStateEffector()
        factory.addToSpacecraft("wheels", self._rw, hub)
        self._cmd = messaging.ArrayMotorTorqueMsgPayload()
        self._cmd.motorTorque = [0.0] * NU
        self._cmd_msg = messaging.ArrayMotorTorqueMsg().write(self._cmd)
        self._rw.rwMotorCmdInMsg.subscribeTo(self._cmd_msg)
        self._ext = extForceTorque.ExtForceTorque()
        self._ext.ModelTag = "disturbance"
        hub.addDynamicEffector(self._ext)
        self._sim.AddModelToTask("dyn", self._rw, 2)
        self._sim.AddModelToTask("dyn", self._ext, 1)
        self._sim.AddModelToTask("dyn", hub, 0)
        self._hub = hub
        self._sim.InitializeSimulation()
        self._macros = macros

    def _read(self) -> np.ndarray:
        s = self._hub.scStateOutMsg.read()
        w = np.array(s.omega_BN_B, dtype=float)
        q = quat_align(mrp_to_quat(np.array(s.sigma_BN, dtype=float)), self.x[QUAT])
        Om = np.array(self._rw.rwSpeedOutMsg.read().wheelSpeeds[:NU], dtype=float)
        r = self.spacecraft.J_r * (self._g.T @ w + Om) / self._norm
        return np.concatenate([q, w, r])

    def step(self, u, dt: float | None = None) -> np.ndarray:
        """Apply torque command u (4,) [N m] (ZOH) for one step, as GyrostatPlant.step."""
        dt = self.dt if dt is None else float(dt)
        if not (math.isfinite(dt) and 0.0 < dt <= self.max_duration):
            raise ValueError(f"duration: a step must be finite, > 0 and <= max_duration = "
                             f"{self.max_duration:g} s, got {dt:g}")
        ua = limit_torque(u, self.x[MOMENTUM], self.spacecraft, dt, self.momentum_limit)
        self._cmd.motorTorque = (self._norm * ua).tolist()              # u_s,i = |a_i| u_i
        self._cmd_msg.write(self._cmd)
        steps = max(1, int(round(dt * NANO / self._task_ns)))
        for j in range(steps):
            if self.disturbance is not None:
                x_now = self.x if j == 0 else self._read()
                tau = np.asarray(self.disturbance(self.t + j * self._task_ns / NANO, x_now), dtype=float)
                self._ext.extTorquePntB_B = [[v] for v in tau.tolist()]
            self._sim_ns += self._task_ns
            self._sim.ConfigureStopTime(self._sim_ns)
            self._sim.ExecuteSimulation()
        self.x = self._read()
        self.t += dt
        self.step_index += 1
        self.last_applied = ua
        return self.x.copy()
