"""What a chaos campaign (:mod:`.chaos_campaign`) sees and checks: the :class:`Observer` node (/diagnostics, every
state and torque of the loop, the references it publishes), :func:`loop_invariants` (no step twice in a
run, no state of a run after its plant died) and :func:`bag_windows` (every recorder bag repaired, and the
window each recorder death lost)."""
from __future__ import annotations

import time
from pathlib import Path

from ..ros import names

GRACE = 0.5     # [s] after a plant's death, states of its run still in flight are not counted against it


class Observer:
    """An rclpy node of the campaign in its own context (the environment's ROS domain must be set)."""

    def __init__(self, name: str = "chaos_observer"):
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.executors import SingleThreadedExecutor
        from spacecraft_gnc_msgs.msg import GyrostatState, PlantStatus, ReferenceTrajectory, RotorTorque
        from ..ros.qos import DIAGNOSTICS, LATCHED, STREAM
        self.context = rclpy.context.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(name, namespace=names.NAMESPACE, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.values: dict[str, dict] = {}                 # node -> latest key-values
        self.arrivals: dict[str, list[float]] = {}        # node -> wall times of its statuses
        self.states: dict[tuple, tuple] = {}              # (run, step) -> (content, first arrival)
        self.reoffered, self.steps_twice, self.late_states = 0, [], []
        self.answers: list[float] = []                    # arrival of each torque for a new (run, step)
        self._answered: set = set()
        self.dead_runs: dict[str, float] = {}             # run id -> when its plant died
        self.current, self.done_for = "", set()
        self.node.create_subscription(DiagnosticArray, names.DIAGNOSTICS, self._on_diagnostics, DIAGNOSTICS)
        self.node.create_subscription(GyrostatState, names.STATE, self._on_state, STREAM)
        self.node.create_subscription(RotorTorque, names.TORQUE, self._on_torque, STREAM)
        self.node.create_subscription(PlantStatus, names.PLANT_STATUS, self._on_status, LATCHED)
        self.reference_pub = self.node.create_publisher(ReferenceTrajectory, names.REFERENCE, LATCHED)

    # -- callbacks -------------------------------------------------------------------------------------------
    def _on_diagnostics(self, msg) -> None:
        now = time.time()
        for s in msg.status:
            short = s.name.rsplit("/", 1)[-1]
            self.values[short] = {kv.key: kv.value for kv in s.values}
            self.arrivals.setdefault(short, []).append(now)

    def _on_state(self, m) -> None:
        key = (m.run_id, int(m.step))
        content = (m.header.stamp.sec, m.header.stamp.nanosec, m.orientation.x, m.orientation.y,
                   m.orientation.z, m.orientation.w, m.angular_velocity.x, m.angular_velocity.y,
                   m.angular_velocity.z, tuple(m.rotor_momentum))
        now = time.time()
        if m.run_id in self.dead_runs and now > self.dead_runs[m.run_id] + GRACE:
            self.late_states.append(key)
        if key not in self.states:
            self.states[key] = (content, now)
        elif self.states[key][0] == content:
            self.reoffered += 1          # offered again (its command was lost, or a new subscriber matched)
        else:
            self.steps_twice.append(key)

    def _on_torque(self, m) -> None:
        key = (m.run_id, int(m.step))
        if key not in self._answered:
            self._answered.add(key)
            self.answers.append(time.time())

    def _on_status(self, m) -> None:
        if m.done and m.reference_id == self.current:
            self.done_for.add(m.reference_id)

    # -- what the campaign asks ------------------------------------------------------------------------------
    def spin(self, seconds: float) -> None:
        self.executor.spin_once(timeout_sec=seconds)

    def wait(self, predicate, timeout: float, what: str) -> None:
        deadline = time.monotonic() + timeout
        while not predicate():
            if time.monotonic() > deadline:
                raise TimeoutError(f"chaos: timed out after {timeout} s waiting for {what}")
            self.spin(0.05)

    def subscribed(self) -> bool:
        """The plant and the tracker take references, and the tracker's torques and the plant's states flow
        to this node."""
        n = self.node
        return (n.count_subscribers(names.absolute(names.REFERENCE)) >= 2
                and n.count_publishers(names.absolute(names.STATE)) >= 1
                and n.count_publishers(names.absolute(names.TORQUE)) >= 1)

    def publish_reference(self, reference, reference_id: str) -> None:
        from ..ros.conversions import reference_msg
        self.current = reference_id
        self.reference_pub.publish(reference_msg(reference, 0.0, reference_id=reference_id))

    def run_done(self) -> bool:
        return self.current in self.done_for

    def peer(self, watcher: str, role: str) -> str:
        return self.values.get(watcher, {}).get(f"peer_{role}", "")

    def lost_at(self, watcher: str, role: str) -> float:
        """The wall time ``watcher`` last reported ``role`` lost at (0.0: never)."""
        return float(self.values.get(watcher, {}).get(f"peer_{role}_lost_at", 0.0) or 0.0)

    def back_since(self, node: str, since: float) -> float:
        """The arrival (wall time) of ``node``'s first /diagnostics status at or after ``since``, or 0.0."""
        return next((t for t in self.arrivals.get(node, ()) if t >= since), 0.0)

    def answered_count(self) -> int:
        return len(self.answers)

    def first_new_answer_since(self, count: int) -> float:
        return self.answers[count] if len(self.answers) > count else 0.0

    def mark_dead(self, victim: str, killed_at: float) -> None:
        """The plant's runs so far end with its death: a later state of one of them is a fault."""
        if victim == "plant_node":
            for run_id, _ in self.states:
                self.dead_runs.setdefault(run_id, killed_at)

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()


def loop_invariants(obs: Observer) -> dict:
    """The loop's own checks over the whole campaign (``ok`` when none failed)."""
    runs = {run for run, _ in obs.states}
    out = {"runs": len(runs), "states": len(obs.states), "reoffered": obs.reoffered,
           "steps_twice": obs.steps_twice[:20], "states_after_plant_death": obs.late_states[:20]}
    out["ok"] = not obs.steps_twice and not obs.late_states
    return out


def _log_times(bag: Path) -> list[int]:
    """The record times [ns] of every message of ``bag``'s MCAP file(s), sorted."""
    from mcap.reader import make_reader
    times = []
    for file in sorted(bag.glob("*.mcap")):
        with open(file, "rb") as f:
            times += [m.log_time for _, _, m in make_reader(f).iter_messages()]
    return sorted(times)


def bag_windows(bags: list[Path], deaths: list[dict]) -> dict:
    """Repair every bag (``repair_bag``, what ``gnc bag-repair`` runs; a complete one is left alone) and
    verify it with both readers; per recorder death, what was lost: from the killed bag's last message to
    the kill (``before_kill_s``) and to the next bag's first message (``window_s``)."""
    from ..bag import BagError, repair_bag, verify_bag
    repaired, problems, times = [], [], {}
    for bag in bags:
        try:
            report = repair_bag(bag)
            check = verify_bag(report["path"])
        except BagError as exc:
            problems.append(f"{bag}: {exc}")
            continue
        repaired.append({"bag": str(bag), "repaired": report["repaired"], "recovered": report["recovered"],
                         "verified": check["agree"]})
        if not check["agree"]:
            problems.append(f"{bag}: the readers disagree: {check['problems']}")
        times[str(bag)] = _log_times(Path(report["path"]))
    windows = []
    for i, d in enumerate(deaths):
        killed, following = times.get(d["bag"], []), times.get(str(bags[i + 1]), []) if i + 1 < len(bags) else []
        if not killed or not following:
            problems.append(f"{d['bag']}: no messages to bound its window")
            continue
        windows.append({"bag": d["bag"], "signal": d["signal"],
                        "before_kill_s": round(d["killed_at"] - killed[-1] * 1e-9, 3),
                        "down_s": round(d["restarted_at"] - d["killed_at"], 3),
                        "window_s": round((following[0] - killed[-1]) * 1e-9, 3)})
    return {"bags": repaired, "windows": windows, "problems": problems, "ok": not problems}
