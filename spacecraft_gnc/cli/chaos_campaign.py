"""A seeded chaos campaign: node processes killed at random during a long lock-step loop, and restarted.

:func:`plan` draws the campaign from its seed alone (the same seed gives the same faults): for each event
the node killed (one of ``VICTIMS``), the signal (SIGKILL or SIGTERM), how long the loop runs before the
kill and how long the node stays down. :class:`Campaign` flies it: the suite's nodes as processes
(recorder, plant in lock-step, tracker, planner, schedule, transfer, estimator), a loop kept flowing by
synthetic references published one after another (a new reference id each time the plant reports the run
done), and an observer node that records /diagnostics, every state and torque. After each event
(:mod:`.chaos_checks`): the loss named on /diagnostics by the peers that watch the killed node
(``WATCHERS``, :class:`spacecraft_gnc.ros.peers.PeerWatch`: its ``peer_<role>_lost_at`` against the kill's
wall time), the restarted node back (its first /diagnostics status) and, for the loop's own nodes, the loop
resumed (a torque for a state not answered before). At the end: no step twice in a run, no state of a run
after its plant died, every recorder bag repaired by ``gnc bag-repair``'s function, and the windows the
recorder's deaths lost. docs/reliability.md (Chaos) has the campaign's figures and its command.
"""
from __future__ import annotations

import random
import signal
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

from ..ros import names

VICTIMS = ("plant_node", "tracker_node", "planner_node", "schedule_node", "transfer_node", "recorder_node",
           "estimator_node")
#: who names a lost node on /diagnostics (PeerWatch) and as what: the loop's peers on the topics they
#: exchange, the other nodes on their ~/alive (names.ALIVE_WATCHERS; the role is the node's name)
ROLE = {"plant_node": "plant", "tracker_node": "tracker", "planner_node": "planner",
        **{n: n for n in names.ALIVE_WATCHED}}
WATCHERS = {"plant_node": ("tracker_node",), "tracker_node": ("plant_node",),
            "planner_node": ("plant_node", "tracker_node"),
            **{n: tuple(w for w, watched in names.ALIVE_WATCHERS.items() if n in watched) for n in names.ALIVE_WATCHED}}
LOOP_NODES = ("plant_node", "tracker_node")          # a death of these stops the loop until the restart
SIGNALS = {"SIGKILL": signal.SIGKILL, "SIGTERM": signal.SIGTERM}
DETECT_WITHIN = 2.0      # [s] the bound docs/reliability.md states for a lost peer
REPORT_WAIT = 10.0       # [s] how long the campaign waits for the report before it counts a miss
RECOVER_WAIT = 120.0     # [s] how long it waits for a restarted node and the loop
FLUSH_PERIOD = 0.1       # [s] the recorder's chunk flush period in a campaign


@dataclass(frozen=True)
class Fault:
    """One event of a campaign: kill ``victim`` with ``signal`` after the loop ran ``run_s`` (wall seconds
    since the previous recovery), restart it ``down_s`` later."""
    index: int
    victim: str
    signal: str
    run_s: float
    down_s: float


def plan(seed: int, events: int, victims=VICTIMS, run_s=(1.0, 6.0), down_s=(0.2, 3.0)) -> list[Fault]:
    """The campaign of ``seed``: ``events`` faults drawn with random.Random(seed) (uniform victim and
    signal, uniform run and down times in the given ranges [s])."""
    if events < 1:
        raise ValueError(f"events: at least 1, got {events}")
    unknown = sorted(set(victims) - set(VICTIMS))
    if unknown or not victims:
        raise ValueError(f"victims: one or more of {', '.join(VICTIMS)}, got {list(victims)}")
    rng = random.Random(seed)
    return [Fault(i, rng.choice(tuple(victims)), rng.choice(tuple(SIGNALS)), round(rng.uniform(*run_s), 3),
                  round(rng.uniform(*down_s), 3)) for i in range(events)]


@dataclass
class Outcome:
    """What one event did: kill and restart times (wall, epoch s), the detection latency [s] per watcher
    (None: not reported within REPORT_WAIT), when the node and the loop were back."""
    fault: Fault
    killed_at: float = 0.0
    restarted_at: float = 0.0
    detection_s: dict = field(default_factory=dict)
    back_s: float | None = None           # restart -> the new process's first /diagnostics status
    loop_s: float | None = None           # restart -> the first torque for a state not answered before
    watched_alive: bool = True            # every watcher saw the victim alive before the kill

    def as_dict(self) -> dict:
        return {**asdict(self.fault), **{k: v for k, v in asdict(self).items() if k != "fault"}}


def node_args(exe: str, bag_dir: Path) -> list[str]:
    """The ``--ros-args`` of each node in a campaign (all autostart)."""
    from ..nodes.recorder_node import recorder_ros_args
    from ..ros.processes import ros_args
    if exe == "recorder_node":
        return recorder_ros_args(bag_dir, list(names.RUN_TOPICS), flush_period=FLUSH_PERIOD, log_period=0.5,
                                 record_time="receive")
    if exe == "plant_node":
        return ros_args(mode="lockstep", command_timeout=0.5)
    if exe == "transfer_node":
        return ros_args(workers=1)
    if exe == "schedule_node":       # off the loop: its schedule would start a planner solve of its own
        return ["-r", f"{names.SCHEDULE}:=chaos_{names.SCHEDULE}"]
    return []


class Campaign:
    """Fly the faults of :func:`plan` against the nodes of ``group`` (a ProcessGroup) with ``observer``
    (a :class:`spacecraft_gnc.cli.chaos_checks.Observer`); ``reference`` is flown again and again."""

    def __init__(self, group, observer, reference, run_dir: Path, log=print):
        self.group, self.obs, self.reference, self.run_dir, self.log = group, observer, reference, run_dir, log
        self.procs: dict = {}
        self.bags: list[Path] = []
        self.outcomes: list[Outcome] = []
        self.recorder_deaths: list[dict] = []
        self.segment = 0

    def start(self, exe: str) -> None:
        bag = self.run_dir / "bags" / f"{len(self.bags):03d}"
        if exe == "recorder_node":
            self.bags.append(bag)
        self.procs[exe] = self.group.start(exe, name=f"{exe}.{len(self.group.processes)}",
                                           ros_args=node_args(exe, bag))

    def start_all(self) -> None:
        from ..nodes.recorder_node import READY_TEXT
        from ..ros.processes import wait_for
        self.start("recorder_node")
        rec = self.procs["recorder_node"]
        wait_for(lambda: READY_TEXT in rec.log_text() or not rec.alive(), 120, what="the recorder")
        for exe in VICTIMS:
            if exe != "recorder_node":
                self.start(exe)
        self.obs.wait(lambda: all(self.obs.back_since(n, 0.0) for n in VICTIMS), 180, "every node's diagnostics")
        self.obs.wait(lambda: self.obs.subscribed(), 60, "the loop's subscriptions")
        self.next_reference()

    def next_reference(self) -> None:
        self.segment += 1
        self.obs.publish_reference(self.reference, f"chaos-{self.segment:04d}")

    def fly(self, seconds: float) -> None:
        """Spin the observer for ``seconds``, publishing the next reference whenever a run is done."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.obs.spin(0.02)
            if self.obs.run_done():
                self.next_reference()

    def event(self, fault: Fault) -> Outcome:
        out = Outcome(fault)
        watchers = WATCHERS.get(fault.victim, ())
        role = ROLE.get(fault.victim)
        self.fly(fault.run_s)
        if watchers:                     # a watcher reports a loss only of a peer it has seen alive
            deadline = time.monotonic() + 10.0
            while not all(self.obs.peer(w, role) == "alive" for w in watchers) and time.monotonic() < deadline:
                self.fly(0.05)
            out.watched_alive = all(self.obs.peer(w, role) == "alive" for w in watchers)
        proc = self.procs[fault.victim]
        out.killed_at = time.time()
        proc.signal(SIGNALS[fault.signal])
        proc.stop(timeout=5.0)                                   # reaps it (SIGTERM: it shuts down)
        self.obs.mark_dead(fault.victim, time.time())            # its runs end when it is gone
        if fault.victim == "recorder_node":
            self.recorder_deaths.append({"bag": str(self.bags[-1]), "killed_at": out.killed_at,
                                         "signal": fault.signal})
        end = time.monotonic() + max(fault.down_s, REPORT_WAIT if watchers else 0.0)
        restart_due = time.monotonic() + fault.down_s
        while time.monotonic() < end:
            if not out.restarted_at and time.monotonic() >= restart_due:
                out.restarted_at = time.time()
                self.start(fault.victim)
            if watchers and all(self.obs.lost_at(w, role) > out.killed_at - 0.05 for w in watchers) \
                    and out.restarted_at:
                break
            self.fly(0.02)
        if not out.restarted_at:
            out.restarted_at = time.time()
            self.start(fault.victim)
        for w in watchers:
            lost = self.obs.lost_at(w, role)
            out.detection_s[w] = round(lost - out.killed_at, 3) if lost > out.killed_at - 0.05 else None
        self._recover(out)
        if fault.victim == "recorder_node":
            self.recorder_deaths[-1]["restarted_at"] = out.restarted_at
        return out

    def _recover(self, out: Outcome) -> None:
        victim, t0 = out.fault.victim, out.restarted_at
        answered = self.obs.answered_count()
        deadline = time.monotonic() + RECOVER_WAIT
        while time.monotonic() < deadline and (out.back_s is None or out.loop_s is None):
            self.fly(0.02)
            back = self.obs.back_since(victim, t0)
            if out.back_s is None and back:
                out.back_s = round(back - t0, 3)
            first = self.obs.first_new_answer_since(answered)
            if out.loop_s is None and first:
                out.loop_s = round(max(0.0, first - t0), 3)
            if victim not in LOOP_NODES and out.back_s is not None:
                break

    def run(self, faults: list[Fault], budget_s: float = float("inf")) -> list[Outcome]:
        """Fly ``faults`` in order; stop early (the events flown so far) once ``budget_s`` wall seconds
        have passed."""
        end = time.monotonic() + budget_s
        for fault in faults:
            if time.monotonic() > end:
                self.log(f"[chaos] time budget spent: {len(self.outcomes)} of {len(faults)} events flown")
                break
            out = self.event(fault)
            self.outcomes.append(out)
            self.log(f"[chaos] {fault.index + 1}/{len(faults)} {fault.signal} {fault.victim}: detected "
                     f"{out.detection_s or 'not watched'}, back after {out.back_s} s, loop after {out.loop_s} s")
        self.fly(2.0)
        return self.outcomes


def _quantiles(values) -> dict:
    import numpy as np
    v = np.asarray([x for x in values if x is not None], dtype=float)
    if v.size == 0:
        return {"n": 0}
    return {"n": int(v.size), "p50": round(float(np.percentile(v, 50)), 3),
            "p99": round(float(np.percentile(v, 99)), 3), "max": round(float(v.max()), 3)}


def summary(outcomes: list[Outcome], invariants: dict, bags: dict) -> dict:
    """The campaign's figures: events by victim, detection latency (every watcher's report), the misses
    (a watched node not reported within REPORT_WAIT, or after DETECT_WITHIN), recovery, lost windows."""
    detections = [s for o in outcomes for s in o.detection_s.values()]
    missed = [{"index": o.fault.index, "victim": o.fault.victim, "signal": o.fault.signal, "watcher": w,
               "detection_s": s, "watched_alive": o.watched_alive}
              for o in outcomes for w, s in o.detection_s.items() if s is None or s > DETECT_WITHIN]
    by_signal = {sig: _quantiles(s for o in outcomes if o.fault.signal == sig for s in o.detection_s.values())
                 for sig in SIGNALS}
    by_victim: dict = {}
    for o in outcomes:
        by_victim[o.fault.victim] = by_victim.get(o.fault.victim, 0) + 1
    unrecovered = [o.fault.index for o in outcomes if o.back_s is None
                   or (o.fault.victim in LOOP_NODES and o.loop_s is None)]
    return {"events": len(outcomes), "by_victim": by_victim, "detection_s": _quantiles(detections),
            "detection_by_signal_s": by_signal,
            "late_or_missed": missed, "back_s": _quantiles(o.back_s for o in outcomes),
            "loop_resumed_s": _quantiles(o.loop_s for o in outcomes if o.fault.victim in LOOP_NODES),
            "unrecovered": unrecovered, "lost_window_s": _quantiles(w["window_s"] for w in bags["windows"]),
            "before_kill_s": _quantiles(w["before_kill_s"] for w in bags["windows"]),
            "invariants": invariants, "bags": bags}


def run_campaign(seed: int, events: int, run_dir: Path, domain_id: int, reference_s: float = 60.0,
                 victims=VICTIMS, log=print, budget_s: float = float("inf")) -> dict:
    """Plan the campaign of ``seed``, fly it in ``domain_id`` with the nodes' logs and bags under
    ``run_dir`` (at most ``budget_s`` wall seconds of events), and return :func:`summary` with every event
    (``outcomes``) and ``planned`` (the number of events planned)."""
    from adcs_tracker.synthetic import synthetic_reference
    from ..ros.environment import apply_ros_environment
    from ..ros.processes import ProcessGroup
    from .chaos_checks import Observer, bag_windows, loop_invariants
    faults = plan(seed, events, victims)
    reference = synthetic_reference("smooth", T=reference_s, h=1.0, seed=seed, level=0.5)
    reference.report.converged = True        # dynamically consistent by construction
    apply_ros_environment(int(domain_id))
    group = ProcessGroup(int(domain_id), log_dir=Path(run_dir) / "logs")
    obs = Observer()
    campaign = Campaign(group, obs, reference, Path(run_dir), log=log)
    t0 = time.monotonic()
    try:
        campaign.start_all()
        outcomes = campaign.run(faults, budget_s)
        invariants = loop_invariants(obs)
    finally:
        obs.close()
        codes = group.stop_all(timeout=10.0)
    report = summary(outcomes, invariants, bag_windows(campaign.bags, campaign.recorder_deaths))
    report.update(seed=seed, planned=events, wall_s=round(time.monotonic() - t0, 1), segments=campaign.segment,
                  exit_codes=codes, outcomes=[o.as_dict() for o in outcomes])
    return report
