"""The hand-over after a wheel fault through ROS (ROS-free): when, from which state, and on which steps.

docs/onboard.md (Reconfiguration through ROS) tells the whole hand-over; this module holds its rules so
the tracker and the planner apply the same ones:

* :func:`handover_time`: the replan's start node t_s, the first node of the flown reference strictly after
  the detection time t_d (the state at t_d itself may already be answered when the news comes);
* :func:`continuation_step`: a new reference whose first node is a node of the reference flown, after its
  start, continues the run there: the run's step of that node (its gains are indexed from it);
* :class:`ReplanWatch` (the planner's): from the wheel status and the states it sees, the one replan to
  solve: the schedule in flight, t_s, the state at t_s (the estimate when an estimator publishes one for
  the run, else the plant's state: what the tracker flies on, as ``adcs_tracker.recovery``'s
  ``replan_from="measured"``), the failed wheels and the plan in flight (the warm start).

Times are on the schedule's clock: a run of a planner's reference starts at the schedule's node 0, so a
state's ``time_from_start`` is its schedule time (a continued run keeps its run id and its clock).
"""
from __future__ import annotations

from collections import deque
from typing import NamedTuple

import numpy as np

from adcs_planner.wheels import WHEEL_NAMES, failed_wheel_indices

TIME_TOL = 1e-6          # [s] a time within this of a node is at the node
KEEP_STATES = 64         # recent states kept per source (the state at t_s may come before the news)


def handover_time(node_times, t_detect: float) -> float | None:
    """The first node strictly after ``t_detect`` [s] and before the last node; None if there is none
    (nothing left to replan)."""
    t = np.asarray(node_times, dtype=float)
    later = t[(t > float(t_detect) + TIME_TOL) & (t < t[-1] - TIME_TOL)]
    return float(later[0]) if later.size else None


def continuation_step(step_times, first_step: int, new_t0: float) -> int | None:
    """The run step at which a reference starting at ``new_t0`` continues the one whose gains have the step
    times ``step_times`` (from run step ``first_step``): None unless ``new_t0`` is one of those times after
    the first."""
    t = np.asarray(step_times, dtype=float)
    k = np.flatnonzero(np.abs(t - float(new_t0)) <= TIME_TOL)
    if not k.size or k[0] == 0:
        return None
    return int(first_step) + int(k[0])


class Replan(NamedTuple):
    """One replan to solve: the rest of ``schedule`` from ``x_start`` at ``t_start`` without ``failed``."""
    schedule: object             # adcs_planner PointingSchedule in flight
    previous: object             # its ReferenceTrajectory in flight (the warm start)
    t_start: float               # [s] t_s, on the schedule's clock
    x_start: np.ndarray          # (11,) the state at t_s
    source: str                  # "estimate" or "truth"
    failed: tuple                # failed wheel indices
    run_id: str
    stamp_ns: int                # [ns] the plant's time at t_s (the new reference's start time follows it)


class ReplanWatch:
    """The planner's side of the hand-over: ``flying(...)`` for each reference published, ``wheels(...)`` on
    each wheel status, ``state(...)`` on each state; both return the :class:`Replan` due, if any."""

    def __init__(self, A_r):
        self.A_r = np.asarray(A_r, dtype=float)
        self.flight = None               # (schedule, reference) of the reference published last
        self.failed: set = set()         # wheels known failed
        self.due = None                  # (run_id, t_s, failed) waiting for its state
        self.states = {"estimate": deque(maxlen=KEEP_STATES), "truth": deque(maxlen=KEEP_STATES)}
        self.note = ""                   # why the last news started no replan ('' when one is due)

    def flying(self, schedule, reference) -> None:
        self.flight = (schedule, reference)

    def wheels(self, run_id: str, failed: dict) -> Replan | None:
        """A wheel status: {index: (what, detected_at [s])} of the failed wheels in run ``run_id``."""
        new = {i: d for i, d in failed.items() if i not in self.failed}
        self.note = ""
        if not new:
            return None
        self.failed |= set(new)
        t_d = max(float(d[1]) for d in new.values())
        try:
            failed_idx = failed_wheel_indices(self.failed, self.A_r)
        except ValueError as exc:
            self.note, self.due = f"no replan: {exc}", None
            return None
        if self.flight is None:
            self.note = "no replan: no schedule in flight"
            return None
        t_s = handover_time(self.flight[1].t, t_d)
        if t_s is None:
            self.note = f"no replan: no node of the reference in flight after t = {t_d:.2f} s"
            return None
        self.note, self.due = "", (run_id, t_s, failed_idx)
        return self._ready()

    def state(self, source: str, run_id: str, time_from_start: float, x, stamp_ns: int) -> Replan | None:
        self.states[source].append((run_id, float(time_from_start), np.asarray(x, dtype=float), int(stamp_ns)))
        return self._ready() if self.due is not None else None

    def _ready(self) -> Replan | None:
        run_id, t_s, failed = self.due
        with_estimate = any(s[0] == run_id for s in self.states["estimate"])
        source = "estimate" if with_estimate else "truth"
        hit = next((s for s in self.states[source] if s[0] == run_id and abs(s[1] - t_s) <= TIME_TOL), None)
        if hit is None:
            return None
        self.due = None
        schedule, reference = self.flight
        return Replan(schedule, reference, t_s, hit[2], source, failed, run_id, hit[3])


HOLD, DROP, EXPIRED = "hold", "drop", "expired"


class HandoverHold:
    """The tracker's side: the state of the flown reference at t_s is held (not answered, so in lock-step
    the loop waits there, as the in-process replan takes no simulated time) until a reference continuing
    the run there is accepted, then dropped (the plant offers that state again naming the new reference),
    or until ``wait`` wall seconds have passed, then answered (the loop flies on with the three-wheel
    redesign of the flown reference)."""

    def __init__(self, wait: float):
        self.wait = float(wait)
        self.at = None                  # (run_id, reference_id, t_s) of the state to hold
        self.deadline = None            # [s] wall, from the first hold
        self.handed = False

    def expect(self, run_id: str, reference_id: str, t_s: float) -> None:
        self.at, self.deadline, self.handed = (run_id, reference_id, float(t_s)), None, False

    def hand_over(self, reference_id: str) -> None:
        """A reference continuing the held one is accepted."""
        if self.at is not None and reference_id != self.at[1]:
            self.handed = True

    def active(self, run_id: str) -> bool:
        """A hand-over of run ``run_id`` is under way (a state naming a reference not yet known waits)."""
        return self.at is not None and self.at[0] == run_id

    def verdict(self, run_id: str, reference_id: str, t: float, wall_now: float) -> str:
        """What to do with a state (its run, reference and time [s]): '' answer it, HOLD, DROP, or EXPIRED
        (answer it: the wait is over)."""
        if self.at is None or (run_id, reference_id) != self.at[:2]:
            if self.at is not None and run_id == self.at[0] and self.handed:
                self.at = None          # the new reference flies: the hand-over is done
            return ""
        if abs(float(t) - self.at[2]) > TIME_TOL:
            return ""
        if self.handed:
            return DROP
        if self.deadline is None:
            self.deadline = wall_now + self.wait
        if wall_now < self.deadline:
            return HOLD
        self.at = None
        return EXPIRED


class TrackerWheels:
    """The tracker's books of a wheel fault: the failed wheels (designed out, their command masked to
    exactly 0), the redesigns and hand-overs, and the :class:`HandoverHold` of the run."""

    def __init__(self, names=WHEEL_NAMES):
        self.failed: tuple = ()
        self.names = list(names)
        self.hold = HandoverHold(0.0)
        self.redesigns = self.handovers = 0

    def report(self, failed: dict, names, run_id: str, flown, wait: float) -> str:
        """A wheel status ({index: (what, detected_at)}) while ``flown`` (reference_id, reference) flies or
        None: '' if it names no new failed wheel, else the failed wheels' names (a redesign is due; with
        ``wait`` > 0 the state at the hand-over node is then held, see HandoverHold)."""
        if set(failed) <= set(self.failed):
            return ""
        self.names = list(names) or self.names
        self.failed = tuple(sorted(set(self.failed) | set(failed)))
        t_s = None if flown is None else handover_time(flown[1].t, max(d[1] for d in failed.values()))
        if flown is not None:
            self.redesigns += 1
        if wait > 0 and t_s is not None:
            self.hold = HandoverHold(wait)
            self.hold.expect(run_id, flown[0], t_s)
        return ", ".join(self.names[i] for i in self.failed)

    def continues(self, step_times, first_step: int, reference_id: str, t0: float) -> int:
        """The run step a new reference (first node ``t0``) continues the installed gains at; 0: it does not
        (a run of its own)."""
        step0 = continuation_step(step_times, first_step, t0)
        if step0 is None:
            return 0
        self.handovers += 1
        self.hold.hand_over(reference_id)
        return step0

    def verdict(self, state, step_times, first_step: int, wall_now: float) -> str:
        """HandoverHold.verdict of a GyrostatState-like ``state`` (run_id, reference_id, step) whose time is
        read off the installed gains' step times (from run step ``first_step``)."""
        k = min(max(int(state.step) - int(first_step), 0), len(step_times) - 1)
        return self.hold.verdict(state.run_id, state.reference_id, float(step_times[k]), wall_now)

    def mask(self, torque) -> None:
        if self.failed:
            torque[list(self.failed)] = 0.0

    def in_use(self) -> list:
        return [n for i, n in enumerate(self.names) if i not in self.failed]
