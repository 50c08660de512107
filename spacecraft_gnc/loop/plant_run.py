"""One run of the simulated plant (``plant_node``): the run's state in one place, its rules as methods.

* **Start** (:meth:`PlantRun.start`): a converged reference (or any, with ``accept_unconverged``) starts a
  run with a new run id, step 0 at the reference's initial state, at the reference's start time, or now if
  that has passed (:func:`run_start_ns`: time never runs backwards, and a run must end within
  builtin_interfaces/Time's int32 seconds).
* **Command gate** (:meth:`PlantRun.check_command`): a command is applied only when its torque and duration
  are finite, its duration is in [0, MAX_STEP_NODES node intervals of the reference] (0: the plant's
  ``dt``), and it names the run's reference, run and current step; every other command is counted by
  reason (:class:`RunCounts`).
* **Missing command** (:meth:`PlantRun.missing_command`): once the loop has started (its first command), a
  step whose command has not come is advanced with the last applied torque (``hold``) or zero (``zero``),
  for the last step's duration, and counted.
* **After a step** (:meth:`PlantRun.advance`): the step is counted, the peak rotor momentum kept, and the
  run is done at the reference's last node. With sensors (``adcs_tracker.sensors`` through
  :class:`spacecraft_gnc.loop.plant_sensors.PlantSensors`) the plant steps tick by tick inside the command
  (its duration a whole number of ticks, else ``rejected_duration``) and the samples of each tick are kept
  for the node to publish (``last_samples``).
* **Continuation** (:meth:`PlantRun.continuation`, :meth:`PlantRun.hand_over`): a reference whose first
  node lies inside the run in flight (after step 0, before the end: a replan of the rest of the schedule)
  continues the run when that node is the plant's current time on both clocks (the reference's time and
  the stamp its start time gives it): same plant, faults, sensors, run id and step count; the run follows
  the new reference id to its last node. Otherwise it is refused and the run flies on
  (docs/onboard.md, Reconfiguration through ROS).
* **The plant** that flies it: :func:`plant_class` (the builtin RK4 gyrostat, or Basilisk's).

Plain values in and out (numpy arrays, ids, times): simulated time [s] on the reference's node times,
stamps [ns] on the plant's clock, wall times [s] from a monotonic clock the caller passes in. The plant is
anything with GyrostatPlant's interface (``x``, ``t``, ``max_duration``, ``last_applied``,
``step(u, dt)``).
"""
from __future__ import annotations

import dataclasses
import math
import uuid
from dataclasses import dataclass, field
from typing import Callable, NamedTuple

import numpy as np

from adcs_planner.state import MOMENTUM, NU

TIME_LIMIT_S = 2.0**31 - 1  # builtin_interfaces/Time seconds are int32: a run must end before them
MAX_AHEAD_S = 86400.0       # after its first run, a plant takes references starting at most a day ahead
MAX_STEP_NODES = 2          # a command may hold for at most this many of the reference's node intervals
END_TOL = 1e-6              # [s] a run is done this close to the reference's last node
OFFER_PERIOD = 5.0          # [s] wall: before the first command, the state is offered again this often
                            # (longer than a gain design takes, so a normal start sends it once)
STATUS_PERIOD = 1.0         # [s] wall, between progress reports
RULES = ("hold", "zero")    # the missing-command rules
APPLIED, IGNORED = "applied", "ignored"
HANDOVER_TOL_NS = 1000      # [ns] a continuing reference's first node is the plant's now within this


def run_start_ns(start_ns: int, now_ns: int, horizon_s: float, first_run: bool) -> int:
    """When a run starts [ns]: the reference's start time ``start_ns``, or now if that has passed (time never
    runs backwards). ValueError naming ``start_time`` when the run would end past int32 seconds
    (builtin_interfaces/Time), or, after the first run, when it starts more than MAX_AHEAD_S after now (one
    stray reference would otherwise push the clock decades ahead for every later run)."""
    start_ns = int(start_ns)
    if not first_run and start_ns - now_ns > MAX_AHEAD_S * 1e9:
        raise ValueError(f"start_time: {start_ns * 1e-9:.0f} s is more than {MAX_AHEAD_S:.0f} s after the "
                         f"plant's time {now_ns * 1e-9:.0f} s")
    start_ns = max(start_ns, now_ns)
    if start_ns * 1e-9 + horizon_s >= TIME_LIMIT_S:
        raise ValueError(f"start_time: the run would end after {TIME_LIMIT_S:.0f} s, beyond "
                         f"builtin_interfaces/Time's int32 seconds (it starts at {start_ns * 1e-9:.0f} s)")
    return start_ns


def _whole(duration: float, tick: float) -> bool:
    n = duration / tick
    return abs(n - round(n)) <= 1e-6 * max(1.0, n) and round(n) >= 1


def plant_class(backend: str, spacecraft, inertia: str):
    """The plant class that flies a run for ``backend``: ``builtin`` (adcs_tracker.plant.GyrostatPlant) or
    ``basilisk`` (adcs_tracker.basilisk_plant.BasiliskPlant); ValueError naming ``backend`` when Basilisk is
    not installed, or ``inertia`` when Basilisk cannot take ``spacecraft``'s (not a physical rigid body)."""
    if backend == "builtin":
        from adcs_tracker.plant import GyrostatPlant
        return GyrostatPlant
    if backend != "basilisk":
        raise ValueError(f"backend: builtin or basilisk, got {backend!r}")
    from adcs_planner.spacecraft import inertia_violation
    from adcs_tracker import basilisk_plant
    if not basilisk_plant.available():
        raise ValueError("backend: basilisk is not installed here (make setup-basilisk)")
    problem = inertia_violation(spacecraft.J)
    if problem:
        raise ValueError(f"inertia: {inertia}: {problem}; Basilisk needs a physical rigid body (inertia:=nominal, "
                         f"or a spacecraft_file with a physical J)")
    return basilisk_plant.BasiliskPlant


@dataclass
class RunCounts:
    """What happened in one run (the counts of PlantStatus)."""
    steps: int = 0               # steps advanced
    commands: int = 0            # commands applied
    missing: int = 0             # steps advanced by the missing-command rule
    rejected_nan: int = 0        # commands with a non-finite torque or duration
    rejected_duration: int = 0   # commands with a negative duration, or one above MAX_STEP_NODES intervals
    rejected_step: int = 0       # commands for another step
    rejected_reference: int = 0  # commands computed for another reference or run
    states_published: int = 0    # states published in this run (the node counts them)

    def as_dict(self) -> dict[str, int]:
        return dataclasses.asdict(self)


class Verdict(NamedTuple):
    """What the gate made of a command: ``outcome`` APPLIED (with the torque and duration to step by),
    IGNORED (the run is done), or the count it went to (``rejected_*``); ``log`` says why ('' when not worth
    a line: only the first three commands of another run are), at error level when ``error``."""
    outcome: str
    log: str = ""
    error: bool = False
    u: np.ndarray | None = None
    duration: float = 0.0

    @property
    def applied(self) -> bool:
        return self.outcome == APPLIED


@dataclass(eq=False)
class PlantRun:
    """The state of one run and its rules (module docstring). Build it with :meth:`start`."""
    plant: object                # stepped by the run (GyrostatPlant's interface)
    run_id: str
    reference_id: str
    schedule_id: str
    t0: float                    # [s] the reference's first node time: step 0
    t_end: float                 # [s] its last node time: the run is done there
    start_ns: int                # [ns] the plant's time at step 0 (real time: rebased until the loop starts)
    dt: float                    # [s] the step of a command of duration 0, and of a missing first command
    wall_start: float            # [s] wall: the loop's first command (until it comes: the run's start)
    step: int = 0                # the step whose command the run waits for
    started: bool = False        # the first command has come
    done: bool = False           # the reference's last node is reached
    last_u: np.ndarray = field(default_factory=lambda: np.zeros(NU))   # [N m] the last applied torque
    last_duration: float = 0.0   # [s] the last step's duration (the missing-command rule steps by it)
    pending: tuple | None = None  # real time: (torque, duration) taken since the last tick
    tick: float | None = None    # [s] with sensors: the plant steps by ticks inside a command
    last_samples: list = field(default_factory=list)   # the sensor samples of the last advance
    peak_momentum: float = 0.0   # [N m s] max |r_i| so far
    counts: RunCounts = field(default_factory=RunCounts)
    wait_since: float = 0.0      # [s] wall: the last step (the missing-command timeout counts from it)
    last_status: float = 0.0     # [s] wall: the last progress report
    offered_at: float = 0.0      # [s] wall: the last offer of the state before the first command
    matched: int = -1            # subscribers of the state at the last offer
    handovers: int = 0           # references the run continued with (hand_over)

    @classmethod
    def start(cls, reference, reference_id: str, *, start_ns: int, now_ns: int, first_run: bool,
              make_plant: Callable, dt: float, wall_now: float, accept_unconverged: bool = False,
              run_id: str | None = None) -> PlantRun:
        """A run of ``reference`` (an adcs_planner ReferenceTrajectory) whose start time is ``start_ns`` on
        the plant's clock, which reads ``now_ns``; ``make_plant(x0, t0, max_duration)`` builds its plant.
        ValueError saying why the reference is refused: its solve did not converge, its start time
        (:func:`run_start_ns`), or what the plant refuses (its initial state)."""
        report = reference.report
        if not report.converged and not accept_unconverged:
            raise ValueError(f"its solve did not converge ({report.status!r}); set accept_unconverged to run it")
        t = np.asarray(reference.t, dtype=float)
        t0, t_end = float(t[0]), float(t[-1])
        start_ns = run_start_ns(start_ns, now_ns, t_end - t0, first_run)
        plant = make_plant(reference.x[0], t0, max(dt, MAX_STEP_NODES * float(np.max(np.diff(t)))))
        return cls(plant=plant, run_id=run_id or uuid.uuid4().hex[:12], reference_id=reference_id,
                   schedule_id=reference.schedule_id, t0=t0, t_end=t_end, start_ns=start_ns, dt=float(dt),
                   wall_start=wall_now, last_duration=float(dt),
                   peak_momentum=float(np.max(np.abs(np.asarray(reference.x[0])[MOMENTUM]))),
                   wait_since=wall_now, last_status=wall_now, offered_at=wall_now)

    # -- continuation --------------------------------------------------------------------------------------
    def continuation(self, reference, start_ns: int) -> str | None:
        """None: ``reference`` (its start time ``start_ns``) does not continue this run (it starts a run of
        its own); '': it does, now; else why it cannot (too late or early for the plant's time)."""
        t0_new = float(np.asarray(reference.t, dtype=float)[0])
        if self.done or not self.started or not self.t0 + END_TOL < t0_new < self.t_end - END_TOL:
            return None
        node_ns = int(start_ns) + int(round(t0_new * 1e9))
        if abs(t0_new - self.plant.t) > END_TOL or abs(node_ns - self.stamp_ns) > HANDOVER_TOL_NS:
            return (f"it continues the run from t = {t0_new:g} s (stamp {node_ns * 1e-9:.3f} s) but the plant is "
                    f"at t = {self.plant.t:g} s (stamp {self.stamp_ns * 1e-9:.3f} s)")
        return ""

    def hand_over(self, reference, reference_id: str) -> None:
        """Fly on with ``reference`` from here (``continuation`` said ''): the commands must name it."""
        self.reference_id, self.schedule_id = reference_id, reference.schedule_id
        self.t_end = float(np.asarray(reference.t, dtype=float)[-1])
        self.handovers += 1

    # -- time ----------------------------------------------------------------------------------------------
    @property
    def elapsed(self) -> float:
        """[s] simulated since step 0."""
        return self.plant.t - self.t0

    @property
    def stamp_ns(self) -> int:
        """[ns] the plant's time at the current state."""
        return self.stamp_at(self.plant.t)

    # -- commands ------------------------------------------------------------------------------------------
    def check_command(self, torque, duration: float, reference_id: str, run_id: str, step: int,
                      wall_now: float) -> Verdict:
        """The gate (module docstring): count the command by its outcome; the first applied one starts the
        loop (its wall time counts from then). ValueError when ``torque`` is not NU values."""
        if self.done:
            return Verdict(IGNORED)
        u = np.asarray(torque, dtype=float)
        if u.shape != (NU,):
            raise ValueError(f"torque: {NU} values, got shape {u.shape}")
        duration = float(duration)
        if not (math.isfinite(duration) and np.isfinite(u).all()):   # (the method: np.all costs 3x more)
            self.counts.rejected_nan += 1
            return Verdict("rejected_nan", f"command for step {step} rejected: torque/duration not finite "
                                           f"({u.tolist()}, {duration})", error=True)
        whole = self.tick is None or _whole(duration if duration > 0.0 else self.dt, self.tick)
        if duration < 0.0 or duration > self.plant.max_duration or not whole:
            self.counts.rejected_duration += 1
            why = "is negative" if duration < 0.0 else (f"is above max {self.plant.max_duration:g} s "
                                                        f"({MAX_STEP_NODES} node intervals)" if whole else
                                                        f"is not a whole number of sensor ticks ({self.tick:g} s)")
            return Verdict("rejected_duration", f"command for step {step} rejected: duration {duration:g} s "
                                                f"{why}", error=True)
        if reference_id != self.reference_id or run_id != self.run_id:
            self.counts.rejected_reference += 1
            log = (f"command for reference {reference_id!r} run {run_id!r} ignored: the plant runs "
                   f"{self.reference_id!r} run {self.run_id}") if self.counts.rejected_reference <= 3 else ""
            return Verdict("rejected_reference", log)
        if step != self.step:
            self.counts.rejected_step += 1
            return Verdict("rejected_step", f"command for step {step} ignored: the plant is at step {self.step}")
        if not self.started:
            self.started = True
            self.wall_start = wall_now
        self.counts.commands += 1
        return Verdict(APPLIED, "", False, u, duration if duration > 0.0 else self.dt)   # (positional: faster)

    def missing_command(self, rule: str) -> tuple[np.ndarray, float]:
        """The missing-command rule's torque and duration for the current step, counted as missing."""
        if rule not in RULES:
            raise ValueError(f"missing_command: one of {', '.join(RULES)}, got {rule!r}")
        self.counts.missing += 1
        return (self.last_u if rule == "hold" else np.zeros(NU)), self.last_duration

    def overdue(self, wall_now: float, timeout: float) -> bool:
        """Lock-step: the loop has started and the current step's command is more than ``timeout`` late."""
        return self.started and not self.done and wall_now - self.wait_since > timeout

    def take_pending(self, rule: str) -> tuple[np.ndarray, float]:
        """Real time, at a tick: the command applied since the last tick, else the missing-command rule's."""
        pending, self.pending = self.pending, None
        return pending if pending is not None else self.missing_command(rule)

    # -- stepping ------------------------------------------------------------------------------------------
    def advance(self, u, duration: float, wall_now: float, sensors=None) -> bool:
        """Step the plant by ``duration`` with torque ``u`` (with ``sensors``, a PlantSensors: tick by tick,
        sampling after each tick into ``last_samples``) and keep the books; True when the run is done."""
        if sensors is None:
            self.plant.step(u, dt=duration)
        else:
            self.last_samples = []
            for _ in range(sensors.ticks(duration)):
                x = self.plant.step(u, dt=sensors.tick)
                self.last_samples += sensors.step(x, self.plant.t)
        self.last_u = np.asarray(self.plant.last_applied, dtype=float)
        self.last_duration = duration
        self.step += 1
        self.counts.steps += 1
        self.peak_momentum = max(self.peak_momentum, float(np.abs(self.plant.x[MOMENTUM]).max()))
        self.wait_since = wall_now
        self.done = self.plant.t >= self.t_end - END_TOL
        return self.done

    # -- reports -------------------------------------------------------------------------------------------
    def offer_due(self, matched: int, wall_now: float) -> bool:
        """Before the first command: whether to publish the current state again, because a new subscriber
        has matched (``matched`` now) or OFFER_PERIOD has passed with one matched (the first command can be
        lost to discovery; the same state again is answered again)."""
        if self.started or self.done:
            return False
        if matched > max(self.matched, 0) or (matched and wall_now - self.offered_at >= OFFER_PERIOD):
            self.matched, self.offered_at = max(matched, self.matched), wall_now
            return True
        return False

    def status_due(self, wall_now: float) -> bool:
        """Whether a progress report is due (every STATUS_PERIOD once the loop has started)."""
        if self.started and wall_now - self.last_status >= STATUS_PERIOD:
            self.last_status = wall_now
            return True
        return False

    @property
    def rejected(self) -> int:
        """Commands rejected for any reason."""
        c = self.counts
        return c.rejected_nan + c.rejected_duration + c.rejected_step + c.rejected_reference

    def stamp_at(self, t: float) -> int:
        """[ns] the plant's time at time ``t`` [s] of the reference's clock."""
        return self.start_ns + int(round((float(t) - self.t0) * 1e9))

    def status(self, wall_now: float) -> dict:
        """The run's progress as plain values, named as PlantStatus' fields."""
        wall = wall_now - self.wall_start
        sim = self.elapsed
        return dict(run_id=self.run_id, reference_id=self.reference_id, schedule_id=self.schedule_id,
                    done=self.done, step=self.step, sim_time=sim, sim_time_end=self.t_end - self.t0,
                    wall_time=wall, real_time_factor=sim / wall if wall > 0 else math.inf,
                    peak_rotor_momentum=self.peak_momentum, **self.counts.as_dict())
