"""The plant node's dispersed run (ROS-free): Monte Carlo run S of a dispersions file flown through ROS
exactly as ``gnc track --dispersion-seed S`` flies it in process (``adcs_tracker.campaign.replay``).

What ``adcs_tracker.simulate.simulate`` does to a dispersed run, and where the ROS loop does it:

* the plant (:meth:`PlantDispersion.make_plant`): run S's inertia and rotor axes
  (:meth:`adcs_tracker.dispersions.Dispersions.sample` about the node's nominal spacecraft and the
  reference's initial state, as ``campaign.make_setup`` samples about ``gains.x_ref[0]``, the same
  state), its initial errors, and its disturbance (constant + gravity gradient along the scenario's orbit);
* the command delay and the actuator (:class:`DispersedPlant`): the command of state k acts on step
  k + 1 (step 0 gets the command of state 0), quantized and scaled by the motors
  (``dispersions.actuate``) before the plant's saturation and momentum cut;
* the sensor (:meth:`DispersedPlant.measured`): what the tracker sees of state k, ``dispersions.measure``
  with row k of run S's noise stream (``default_rng([S, 1])``, read in step order, one row per state:
  the same numbers as ``RunDispersion.noise`` draws at once). The plant node publishes it on
  ``measured_state`` beside the true ``state``; the tracker answers it (``feedback:=measured``).

So both loops call the same functions with the same numbers in the same order; docs/montecarlo.md.
"""
from __future__ import annotations

import numpy as np

from adcs_tracker.dispersions import Dispersions, RunDispersion, actuate, measure


class DispersedPlant:
    """A plant (GyrostatPlant's interface) flying run ``run``: ``step(u)`` hands the plant the delayed,
    actuated command; ``measured(k)`` is state k as the run's sensor gives it (call it in step order, with
    the plant at step k: k is the run's step, re-asking a step gives its row again)."""

    def __init__(self, plant, run: RunDispersion):
        self.plant, self.run = plant, run
        self.held = None                          # the command waiting for its step (delay 1)
        self._draw = run.noise_stream()
        self._rows: list[np.ndarray] = []

    def __getattr__(self, name):
        if name == "plant":                       # not set yet (copying, unpickling)
            raise AttributeError(name)
        return getattr(self.plant, name)

    def step(self, u, dt: float | None = None) -> np.ndarray:
        u = np.array(u, dtype=float)
        if self.run.delay:                        # (as simulate.simulate: c_k = u_{k-1}, c_0 = u_0)
            u, self.held = (u if self.held is None else self.held), u
        return self.plant.step(actuate(u, self.run.torque_scale, self.run.torque_lsb), dt)

    def measured(self, k: int) -> np.ndarray:
        """State k through the run's sensor (noise row k, rate quantization)."""
        while len(self._rows) <= k:
            self._rows.append(self._draw(1)[0])
        return measure(self.plant.x, self._rows[k], self.run.rate_lsb)


class PlantDispersion:
    """Run ``seed`` of ``dispersions``: the plants the node's runs fly (each run starts the seed's run
    again, from its first noise row)."""

    def __init__(self, dispersions: Dispersions, seed: int):
        if int(seed) < 0:
            raise ValueError(f"dispersion_seed: a seed >= 0, got {seed}")
        self.dispersions, self.seed = dispersions, int(seed)
        self.orbit = dispersions.orbit()          # the scenario file, read once

    @classmethod
    def load(cls, path: str, seed: int) -> "PlantDispersion":
        """The dispersions file ``path`` (empty: config/dispersions.yaml); ValueError naming the parameter
        (``dispersions_file``: unreadable or a bad value, ``dispersion_seed``)."""
        from adcs_planner.config_reader import ConfigFileError
        try:
            dispersions = Dispersions.load(path or None)
        except (OSError, ConfigFileError, ValueError) as exc:
            raise ValueError(f"dispersions_file: {exc}") from None
        return cls(dispersions, seed)

    def sample(self, nominal, x0) -> RunDispersion:
        return self.dispersions.sample(self.seed, nominal, x0, self.orbit)

    def make_plant(self, plant_class, nominal, x0, dt: float, t0: float, momentum_limit: bool,
                   max_duration: float) -> DispersedPlant:
        """The run's plant: ``plant_class`` with the run's spacecraft, initial state and disturbance."""
        run = self.sample(nominal, x0)
        inner = plant_class(run.spacecraft, run.x0, dt, disturbance=run.disturbance(), t0=t0,
                            momentum_limit=momentum_limit, max_duration=max_duration)
        return DispersedPlant(inner, run)
