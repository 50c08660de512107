"""The one-time-base check of a recorded run: every header stamp is on the clock of ``/clock``.

For each message with a ``header`` the ``/clock`` value recorded nearest to it (by record time) is found,
and the difference of its header stamp from that clock value is taken. On one time base every difference
is within a control step or so; two bases (simulated time and the wall clock) differ by decades.
"""
from __future__ import annotations

import numpy as np

from ..ros import names


def _ns(t) -> int:
    return int(t.sec) * 10**9 + int(t.nanosec)


def stamp_offsets(run_dir, clock_topic: str = names.CLOCK) -> dict[str, np.ndarray]:
    """``{topic: header stamp - nearest recorded clock [s]}`` for every recorded topic with headers
    (DiagnosticArray and PointingSchedule included)."""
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
        i = np.clip(np.searchsorted(record_ns, t_rec), 1, len(record_ns) - 1) if len(record_ns) > 1 else \
            np.zeros(len(t_rec), dtype=int)
        if len(record_ns) > 1:
            before = np.abs(t_rec - record_ns[i - 1]) <= np.abs(record_ns[i] - t_rec)
            i = np.where(before, i - 1, i)
        out[topic] = (stamps - clock_ns[i]) * 1e-9
    return out


def time_base_report(run_dir, control_step: float) -> dict:
    """Per topic: messages and the largest |stamp - nearest clock| [s]; ``one_base`` when every topic is
    within one control step."""
    offsets = stamp_offsets(run_dir)
    topics = {t: {"messages": int(len(d)), "max_abs_offset_s": float(np.max(np.abs(d))) if len(d) else 0.0}
              for t, d in offsets.items()}
    return {"control_step_s": control_step, "topics": topics,
            "one_base": all(v["max_abs_offset_s"] <= control_step + 1e-9 for v in topics.values())}
