"""The one-time-base check of a recorded run: every header stamp is on the clock of ``/clock``.

Each message's header stamp is compared with the recorded ``/clock`` values: on one time base every stamp
is within one control step of a simulated time the plant published (the clock is dense: one tick per
step); on two bases (simulated time and the wall clock) they differ by decades. The comparison is by value,
not by record time: in a lock-step loop 15-60x faster than real time the recorder's receipt of /clock can
stall for about 1.5 s of wall time (measured), i.e. 30 s of simulated time, and an idle node's health is
stamped from its own, lagging /clock subscription; neither is a second time base.
"""
from __future__ import annotations

import numpy as np

from ..ros import names


def _ns(t) -> int:
    return int(t.sec) * 10**9 + int(t.nanosec)


def stamp_offsets(run_dir, clock_topic: str = names.CLOCK) -> dict[str, np.ndarray]:
    """``{topic: header stamp - nearest recorded clock value [s]}`` for every recorded topic with headers
    (DiagnosticArray and PointingSchedule included); see the module docstring."""
    from .reader import read_run
    data = read_run(run_dir)
    clock = data.get(clock_topic, [])
    if not clock:
        raise ValueError(f"{run_dir}: no {clock_topic} recorded")
    values = np.unique(np.array([_ns(m.clock) for _, m in clock], dtype=np.int64))
    out = {}
    for topic, messages in data.items():
        if topic == clock_topic or not messages or not hasattr(messages[0][1], "header"):
            continue
        stamps = np.array([_ns(m.header.stamp) for _, m in messages], dtype=np.int64)
        i = np.clip(np.searchsorted(values, stamps), 1, len(values) - 1) if len(values) > 1 else \
            np.zeros(len(stamps), dtype=int)
        if len(values) > 1:
            below = np.abs(stamps - values[i - 1]) <= np.abs(values[i] - stamps)
            i = np.where(below, i - 1, i)
        out[topic] = (stamps - values[i]) * 1e-9
    return out


def time_base_report(run_dir, control_step: float) -> dict:
    """Per topic: messages, the largest |stamp - nearest recorded clock value| [s] and the bound it is held
    to (one control step); ``one_base`` when every topic is within it."""
    offsets = stamp_offsets(run_dir)
    topics = {}
    for topic, d in offsets.items():
        bound = control_step
        worst = float(np.max(np.abs(d))) if len(d) else 0.0
        topics[topic] = {"messages": int(len(d)), "max_abs_offset_s": worst, "bound_s": bound,
                         "within": worst <= bound + 1e-9}
    return {"control_step_s": control_step, "topics": topics, "one_base": all(v["within"] for v in topics.values())}
