"""The gain designs a tracker flew in a recorded run, redone for the analysis (ROS-free: rosbags messages).

The tracker sends each design once on ``tracker_design`` (TrackerDesign), with its first command, stamped
with the stamp of the state that command answered (docs/nodes.md, tracker_node). A plant's time never runs
backwards, so the design that commanded a recorded state is the newest design of the state's reference
stamped at or before it. :func:`flown_designs` finds them for a run and redoes each with its recorded
parameters (:func:`adcs_tracker.controllers.design_controller`), one after the other where a parameter was
changed during the run (:class:`adcs_tracker.controllers.SwitchedController`). A bag without designs
(recorded before the tracker sent them), or whose designs do not reach the run's first step, is said to be
so: the analysis then compares nothing rather than a design made from its caller's parameters.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..ros import names
from ..ros.conversions import design_options


@dataclass
class FlownDesigns:
    """What a run was commanded by: ``controller`` (one design, or a SwitchedController of several) when
    the recording tells, else None and ``problem`` says why; ``flown``: each design in force, in order."""
    controller: object | None
    flown: list[dict] = field(default_factory=list)
    recorded: int = 0                # designs of the run's reference in the bag
    problem: str = ""

    def summary(self) -> dict:
        return {"recorded": self.recorded, "flown": self.flown, "problem": self.problem}


def stamp_ns(header) -> int:
    """A header's stamp [ns]."""
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def recorded_designs(data: dict, namespace: str, reference_id: str) -> list | None:
    """The TrackerDesign messages of ``reference_id`` recorded under ``namespace``, by stamp then design
    number; None when the bag has no ``tracker_design`` topic there."""
    topic = names.absolute(names.TRACKER_DESIGN, namespace)
    if topic not in data:
        return None
    found = [m for _, m in data[topic] if m.reference_id == reference_id]
    return sorted(found, key=lambda m: (stamp_ns(m.header), int(m.design)))


def flown_designs(data: dict, run, spacecraft) -> FlownDesigns:
    """The designs that commanded ``run`` (a RecordedRun: its reference, reference id, steps and their
    stamps), redone on the design model ``spacecraft``."""
    from adcs_tracker.controllers import SwitchedController, design_controller
    topic = names.absolute(names.TRACKER_DESIGN, run.namespace)
    designs = recorded_designs(data, run.namespace, run.reference_id)
    if not designs:
        why = "no such topic" if designs is None else f"none for reference {run.reference_id!r}"
        return FlownDesigns(None, problem=f"no gain design recorded on {topic} ({why}; a bag recorded before "
                                          f"the tracker sent its designs): the designs flown are unknown")
    if not len(run.steps):
        return FlownDesigns(None, recorded=len(designs), problem="no state recorded")
    stamps = np.array([stamp_ns(m.header) for m in designs], dtype=np.int64)
    in_force = np.searchsorted(stamps, run.stamps, side="right") - 1       # per recorded step
    if in_force[0] < 0:
        return FlownDesigns(None, recorded=len(designs),
                            problem=f"no design on {topic} stamped at or before step {int(run.steps[0])}'s state")
    change = np.flatnonzero(np.r_[True, np.diff(in_force) != 0])
    used = [designs[i] for i in in_force[change]]
    first_steps = [0] + [int(run.steps[i]) for i in change[1:]]
    flown = [{"design": int(m.design), "reason": str(m.reason), "controller": str(m.controller),
              "alpha": float(m.alpha), "first_step": k} for m, k in zip(used, first_steps)]
    try:
        laws = [design_controller(run.reference, spacecraft, **design_options(m)) for m in used]
        controller = laws[0] if len(laws) == 1 else SwitchedController(laws, first_steps)
    except ValueError as exc:
        return FlownDesigns(None, flown, len(designs), f"the recorded designs cannot be redone: {exc}")
    return FlownDesigns(controller, flown, len(designs))
