"""The one-time-base check of a recorded run: every header stamp is on the clock of ``/clock``.

For each message with a ``header`` the ``/clock`` values recorded nearest to it (by record time) are
found, and the difference of its header stamp from the closest of them is taken. On one time base every
difference is within a control step; two bases (simulated time and the wall clock) differ by decades.

"Nearest" allows for the recorder's receive order: messages of different publishers reach it through
different readers, and in a lock-step loop running ~60x faster than real time one control step lasts
~1.6 ms of wall time, about the jitter of those receive times (a torque is sometimes received after the
clock tick of the step after next). The candidates are the clock values recorded within ``window_s`` of
the message, and always the single nearest one. ``window_s`` is 50 ms: with nine topics the largest delay
seen in a demo run was between 10 and 20 ms; with the viewer topics (pose, /tf, reference_sample,
reference_pose, line_of_sight: 2.25 times the messages per step) the recorder's receive delays of the
tracker's messages after the clock of their step reached 56 ms at the 99.9th percentile on a loaded
2-CPU machine, and 20 ms left one reference_sample per run 0.2 s off (none at 50 ms, in six runs). No
window covers a stall of the /clock delivery itself (seen once in six runs, with and without the viewer
topics: every message of ~1.6 s of wall time recorded before its clock tick).
"""
from __future__ import annotations

import numpy as np

from ..ros import names


def _ns(t) -> int:
    return int(t.sec) * 10**9 + int(t.nanosec)


WINDOW_S = 0.050


def stamp_offsets(run_dir, clock_topic: str = names.CLOCK, window_s: float = WINDOW_S) -> dict[str, np.ndarray]:
    """``{topic: header stamp - closest clock recorded near it [s]}`` for every recorded topic with headers
    (DiagnosticArray and PointingSchedule included); see the module docstring."""
    from .reader import read_run
    data = read_run(run_dir)
    clock = data.get(clock_topic, [])
    if not clock:
        raise ValueError(f"{run_dir}: no {clock_topic} recorded")
    record_ns = np.array([t for t, _ in clock], dtype=np.int64)
    order = np.argsort(record_ns, kind="stable")
    record_ns = record_ns[order]
    clock_ns = np.array([_ns(m.clock) for _, m in clock], dtype=np.int64)[order]
    out = {}
    for topic, messages in data.items():
        if topic == clock_topic or not messages or not hasattr(messages[0][1], "header"):
            continue
        t_rec = np.array([t for t, _ in messages], dtype=np.int64)
        stamps = np.array([_ns(m.header.stamp) for _, m in messages], dtype=np.int64)
        w = int(window_s * 1e9)
        lo = np.searchsorted(record_ns, t_rec - w, side="left")
        hi = np.searchsorted(record_ns, t_rec + w, side="right")
        nearest = np.clip(np.searchsorted(record_ns, t_rec), 0, len(record_ns) - 1)
        prev = np.clip(nearest - 1, 0, len(record_ns) - 1)
        nearest = np.where(np.abs(record_ns[prev] - t_rec) <= np.abs(record_ns[nearest] - t_rec), prev, nearest)
        offsets = np.empty(len(messages))
        for j in range(len(messages)):
            candidates = clock_ns[min(lo[j], nearest[j]):max(hi[j], nearest[j] + 1)]
            d = stamps[j] - candidates
            offsets[j] = d[np.argmin(np.abs(d))] * 1e-9
        out[topic] = offsets
    return out


#: /diagnostics are stamped from each node's own clock, which under use_sim_time follows /clock through the
#: node's own subscription; an idle node (planner, schedule, recorder) on a loaded machine takes those ticks
#: late, and in a lock-step loop 15-60x faster than real time half a second of wall time is several seconds
#: of simulated time (measured: up to 8 s). Their stamps are still simulated time, not the wall clock (which
#: is 1.8e9 s away): they are held to this bound instead of one control step.
HEALTH_TOLERANCE_S = 60.0


def time_base_report(run_dir, control_step: float) -> dict:
    """Per topic: messages, the largest |stamp - nearest clock| [s] and the bound it is held to (one control
    step; ``HEALTH_TOLERANCE_S`` for /diagnostics); ``one_base`` when every topic is within its bound."""
    offsets = stamp_offsets(run_dir)
    topics = {}
    for topic, d in offsets.items():
        bound = HEALTH_TOLERANCE_S if topic == names.DIAGNOSTICS else control_step
        worst = float(np.max(np.abs(d))) if len(d) else 0.0
        topics[topic] = {"messages": int(len(d)), "max_abs_offset_s": worst, "bound_s": bound,
                         "within": worst <= bound + 1e-9}
    return {"control_step_s": control_step, "topics": topics, "one_base": all(v["within"] for v in topics.values())}
