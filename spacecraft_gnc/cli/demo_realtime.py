"""gnc demo --realtime: the onboard loop at wall-clock rate, and its deadlines.

The plant in ``mode:=realtime`` at the chosen rate with its sensors, estimator_node, and the tracker fed the
estimate fly a synthetic smooth reference (``adcs_tracker.synthetic``, nodes every second) for ``seconds``;
meanwhile the planner solves the default scenario's 601-node problem (schedule_node started as the loop
starts builds the schedule, the planner solves it) and one CPU-bound process (a Python busy loop started here, stopped by its pid)
competes for the cores. The planner's reference goes to ``planned_reference_trajectory`` instead of the
loop's: the loop keeps flying its reference while the planner works, as an onboard planner prepares the next
segment. At 10 Hz the sensors are config/sensors.yaml's; at another rate the gyro and tachometers are sampled
at the control rate (a sensors file written to the run folder).

The figures come from the nodes' ``/diagnostics`` at the end of the run: the plant's sample-to-torque
latency (``latency_*``: from the wall time its samples of a step go out to the arrival of the torque naming
that step, spacecraft_gnc.loop.deadlines), its steps with no fresh torque (``missing``) and late torques
(``rejected_step``), and where the time goes: the plant's step work, the estimator's marker-to-estimate time
and its filter's share, the tracker's state-to-torque time; the rest is transport (DDS, three hops).
docs/onboard.md (Deadlines at wall-clock rate).
"""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from ..ros import names
from ..ros.processes import ProcessGroup, ros_args
from .run_monitor import RunMonitor

PLANNED = "planned_reference_trajectory"   # where the planner's reference goes in this run
REFERENCE_ID = "realtime-smooth"
MANAGED = (names.PLANT_NODE, names.ESTIMATOR_NODE, names.TRACKER_NODE, names.PLANNER_NODE)
STAGES = {"latency": names.PLANT_NODE, "plant_step": names.PLANT_NODE,
          "estimator_step": names.ESTIMATOR_NODE, "estimator_filter": names.ESTIMATOR_NODE,
          "estimator_filter_cpu": names.ESTIMATOR_NODE, "tracker_answer": names.TRACKER_NODE,
          "tracker_answer_cpu": names.TRACKER_NODE}
BUSY_LOOP = "while True:\n    pass\n"
LOOP_NODES = (names.PLANT_NODE, names.ESTIMATOR_NODE, names.TRACKER_NODE)
EVENTS = {"GNC_EXECUTOR": "events"}   # as gnc demo runs planner and schedule node (docs/performance_ros.md)


def executor_env(kind: str) -> dict:
    """The environment choosing a node's rclpy executor (``default``: the node's own choice)."""
    return {} if kind == "default" else {"GNC_EXECUTOR": kind}


@dataclass
class RealtimeConfig:
    run_dir: Path
    rate: float = 10.0           # [Hz] the control rate (plant dt, tracker dt, gyro rate)
    seconds: float = 120.0       # [s] the run's length (the reference's horizon)
    planner_after: float = 0.0   # [s] wall into the loop: schedule_node starts (it builds the schedule, the
                                 #   planner then solves it); at most a fifth of the run
    busy: bool = True            # one CPU-bound process beside the loop
    planner: bool = True         # the planner solves the default scenario during the run
    timeout: float = 600.0
    estimator_executor: str = "events"   # the estimator's rclpy executor (GNC_EXECUTOR): events or default
    loop_priority: str = ""      # the loop's processes (plant, estimator, tracker): "nice:N" or "fifo:N"
                                 #   (SCHED_FIFO); raising either needs CAP_SYS_NICE; "": as started

    @property
    def dt(self) -> float:
        return 1.0 / self.rate


def _say(text: str) -> None:
    print(f"[demo {time.strftime('%H:%M:%S')}] {text}", flush=True)


def sensors_file(config: RealtimeConfig) -> str:
    """'' (config/sensors.yaml) at 10 Hz; else a file in the run folder with the gyro and tachometers at the
    control rate (ValueError naming the rate when the sensor models refuse it)."""
    if math.isclose(config.rate, 10.0):
        return ""
    from ..loop.plant_sensors import PlantSensors
    path = Path(config.run_dir) / "sensors.yaml"
    path.write_text(f"gyro:\n  sample_rate_hz: {config.rate:g}\ntachometers:\n  sample_rate_hz: {config.rate:g}\n")
    try:
        PlantSensors.load(str(path))
    except ValueError as exc:
        raise ValueError(f"rate: the sensors cannot run at {config.rate:g} Hz: {exc}") from None
    return str(path.resolve())


def unmatched_answers(health: dict[str, dict]) -> int:
    """The plant's torques that answered no step waiting (answered already, or older than its window)."""
    return int(float(health.get(names.absolute(names.PLANT_NODE), {}).get("latency_unmatched", "0")))


def stage_figures(health: dict[str, dict]) -> dict[str, dict]:
    """Per stage (STAGES), its count / p50_ms / p99_ms / max_ms from the nodes' key-values (NaN: not seen)."""
    out = {}
    for stage, node in STAGES.items():
        values = health.get(names.absolute(node), {})
        out[stage] = {k: float(values.get(f"{stage}_{k}", "nan")) for k in ("count", "p50_ms", "p99_ms", "max_ms")}
    return out


def run_realtime(config: RealtimeConfig, domain_id: int) -> dict:
    """Run the loop (module docstring); the summary (also summary.json in the run folder)."""
    if config.loop_priority:
        parse_priority(config.loop_priority)
    from ..ros.environment import apply_ros_environment
    apply_ros_environment(domain_id)
    run_dir = Path(config.run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    sensors = sensors_file(config)
    _say(f"real time at {config.rate:g} Hz for {config.seconds:g} s, run folder {run_dir}, ROS_DOMAIN_ID={domain_id}")
    group = ProcessGroup(domain_id, log_dir=run_dir / "logs")
    busy = None
    try:
        _start_nodes(group, config, sensors)
        with RealtimeMonitor(config) as monitor:
            monitor.bring_up(group)
            if config.loop_priority:
                set_priority(group, LOOP_NODES, config.loop_priority)
            busy = _start_busy(config)
            result = monitor.watch(group)
            monitor.bring_down()
    finally:
        if busy is not None:
            busy.kill()
            busy.wait()
        codes = group.stop_all(timeout=15.0)
    summary = {"rate_hz": config.rate, "seconds": config.seconds, "busy_process": config.busy,
               "loop_priority": config.loop_priority,
               "domain_id": domain_id, "run_dir": str(run_dir), "exit_codes": codes, **result}
    summary["ok"] = _complete(summary)
    (run_dir / "summary.json").write_text(json.dumps(summary, indent=1, default=float))
    for line in realtime_lines(summary):
        _say(line)
    return summary


def _start_nodes(group: ProcessGroup, config: RealtimeConfig, sensors: str) -> None:
    dt, file = config.dt, ({"sensors_file": sensors} if sensors else {})
    group.start("plant_node", ros_args=ros_args(mode="realtime", dt=dt, sensors=True, autostart=False, **file))
    group.start("estimator_node", ros_args=ros_args(star_tracker_wait=0.0, autostart=False, **file),
                env=executor_env(config.estimator_executor))
    group.start("tracker_node", ros_args=ros_args(dt=dt, feedback="estimate", autostart=False))
    group.start("planner_node", ros_args=ros_args(autostart=False) + ["-r", f"{names.REFERENCE}:={PLANNED}"],
                env=EVENTS)


def parse_priority(text: str) -> tuple[str, int]:
    """("nice", N) or ("fifo", N) from "nice:N" / "fifo:N" (ValueError naming ``loop_priority``)."""
    kind, _, value = text.partition(":")
    try:
        n = int(value)
    except ValueError:
        n = None
    if kind not in ("nice", "fifo") or n is None or (kind == "nice" and not -20 <= n <= 19) or \
            (kind == "fifo" and not 1 <= n <= 99):
        raise ValueError(f"loop_priority: nice:N (-20..19) or fifo:N (1..99), got {text!r}")
    return kind, n


def set_priority(group: ProcessGroup, nodes, priority: str) -> None:
    """Every thread of the ``nodes``' processes at ``priority`` (parse_priority; OSError when not permitted)."""
    kind, n = parse_priority(priority)
    for proc in group.processes:
        if proc.name in nodes:
            for task in Path(f"/proc/{proc.pid}/task").iterdir():
                if kind == "nice":
                    os.setpriority(os.PRIO_PROCESS, int(task.name), n)
                else:
                    os.sched_setscheduler(int(task.name), os.SCHED_FIFO, os.sched_param(n))


def _start_busy(config: RealtimeConfig):
    if not config.busy:
        return None
    return subprocess.Popen([sys.executable, "-c", BUSY_LOOP], stdin=subprocess.DEVNULL)


def _complete(summary: dict) -> bool:
    """The run is complete: the plant reached the reference's end and the latencies were measured (whether the
    planner finished within the run is reported beside: ``planner.solved_in_run``)."""
    lat = summary["stages"]["latency"]
    return bool(summary["plant"].get("done") and lat["count"] > 0 and math.isfinite(lat["p99_ms"]))


def realtime_lines(summary: dict) -> list[str]:
    """The printed summary: the deadline figures, where the time goes, the planner and the load."""
    st, plant = summary["stages"], summary["plant"]
    lat = st["latency"]
    nice = f"; loop processes at {summary['loop_priority']}" if summary.get("loop_priority") else ""
    lines = [f"real time {summary['rate_hz']:g} Hz, {summary['seconds']:g} s, sensors + estimator, tracker on the "
             f"estimate; busy process: {'yes' if summary['busy_process'] else 'no'}{nice}",
             f"sample-to-torque latency over {lat['count']:.0f} steps: p50 {lat['p50_ms']:.2f} ms, p99 "
             f"{lat['p99_ms']:.2f} ms, max {lat['max_ms']:.2f} ms",
             f"control steps without a fresh torque: {plant.get('missing')} of {plant.get('steps')} "
             f"(late torques: {plant.get('rejected_step')}; answers matching no step: "
             f"{plant.get('latency_unmatched')})"]
    parts = [f"{name} p50 {st[name]['p50_ms']:.2f} / p99 {st[name]['p99_ms']:.2f} ms"
             for name in STAGES if name != "latency"]
    lines.append("where the time goes: " + "; ".join(parts))
    p = summary["planner"]
    if p.get("solved_in_run"):
        lines.append(f"planner: {p['state']}, solving from {p['solve_start_s']:.1f} s into the loop for "
                     f"{p['solve_wall_s']:.1f} s")
    elif summary.get("planner_expected"):
        since = ("solving from {:.1f} s into the loop to its end".format(p["solve_start_s"])
                 if p.get("solve_start_s") is not None else "no solve started")
        after = f"{p['state']} after the run" if p["state"] else "still solving"
        lines.append(f"planner: no result within the run ({since}; {after})")
    lines.append("load average (1, 5, 15 min) at the end: " + " ".join(f"{v:.2f}" for v in summary["load_average"]))
    return lines


class RealtimeMonitor(RunMonitor):
    """The run's own node: lifecycles, the reference, the schedule's start, the figures at the end."""
    NODE_NAME = "demo_realtime"

    def __init__(self, config: RealtimeConfig):
        self.config = config

    def setup(self) -> None:
        from diagnostic_msgs.msg import DiagnosticArray
        from spacecraft_gnc_msgs.msg import PlannerStatus, PlantStatus, ReferenceTrajectory
        from ..ros.qos import LATCHED, STATUS
        self.plant, self.planner, self.health = {}, {"state": "", "solving": None, "done": None}, {}
        self.loop_start = self.loop_end = None
        self.node.create_subscription(PlantStatus, names.PLANT_STATUS, self._on_plant, LATCHED)
        self.node.create_subscription(PlannerStatus, names.PLANNER_STATUS, self._on_planner, STATUS)
        self.node.create_subscription(DiagnosticArray, names.DIAGNOSTICS, self._on_diagnostics, STATUS)
        self.ref_pub = self.node.create_publisher(ReferenceTrajectory, names.REFERENCE, LATCHED)

    def _on_plant(self, m) -> None:
        self.plant = {"done": bool(m.done), "step": int(m.step), "steps": int(m.steps), "missing": int(m.missing),
                      "rejected_step": int(m.rejected_step), "commands": int(m.commands),
                      "wall_time_s": float(m.wall_time), "sim_time_s": float(m.sim_time)}
        if self.loop_start is None and m.step > 0:
            self.loop_start = time.monotonic()

    def _on_planner(self, m) -> None:
        from spacecraft_gnc_msgs.msg import PlannerStatus
        now = time.monotonic()
        if m.state == PlannerStatus.SOLVING and self.planner["solving"] is None:
            self.planner["solving"] = now
        if m.state in (PlannerStatus.CONVERGED, PlannerStatus.FAILED, PlannerStatus.REJECTED):
            self.planner["done"] = self.planner["done"] or now
            self.planner["state"] = {PlannerStatus.CONVERGED: "converged", PlannerStatus.FAILED: "failed"}.get(
                m.state, "rejected")

    def _on_diagnostics(self, m) -> None:
        for status in m.status:
            self.health[status.name] = {kv.key: kv.value for kv in status.values}

    def _spin_until(self, cond, timeout: float, what: str, group: ProcessGroup) -> None:
        deadline = time.monotonic() + timeout
        while not cond():
            if time.monotonic() > deadline:
                raise TimeoutError(f"demo --realtime: no {what} within {timeout:g} s")
            group.check_alive()
            self.executor.spin_once(timeout_sec=0.05)

    def bring_up(self, group: ProcessGroup) -> None:
        """Configure and activate the managed nodes once the loop's subscriptions are in the graph, then publish
        the loop's reference."""
        for name in MANAGED:
            self._lifecycle(name).change("configure")
        need = {names.STATE: 1, names.GYRO: 1, names.STAR_TRACKER: 1, names.TACHOMETERS: 1,
                names.STATE_ESTIMATE: 1, names.TORQUE: 2, names.REFERENCE: 3}
        self._spin_until(lambda: all(self.node.count_subscribers(names.absolute(t)) >= n for t, n in need.items()),
                         30.0, "loop subscriptions in the graph", group)
        for name in MANAGED:
            self._lifecycle(name).change("activate")
        from adcs_tracker.synthetic import synthetic_reference
        from ..ros.conversions import reference_msg
        ref = synthetic_reference("smooth", T=self.config.seconds, h=1.0, seed=3)
        ref.schedule_id = REFERENCE_ID
        ref.report.converged, ref.report.status = True, "converged"   # (a synthetic, feasible reference)
        now_s = self.node.get_clock().now().nanoseconds * 1e-9         # the loop's time base: the wall clock
        self.ref_pub.publish(reference_msg(ref, now_s, reference_id=REFERENCE_ID))
        _say(f"configured and activated {', '.join(MANAGED)}; reference {REFERENCE_ID!r} published")

    def bring_down(self) -> None:
        self.deactivate(MANAGED)

    def watch(self, group: ProcessGroup) -> dict:
        cfg = self.config
        self._spin_until(lambda: self.loop_start is not None, 120.0, "loop start (the gain design, the first "
                         "estimate)", group)
        _say("the loop runs")
        if cfg.planner:
            after = min(cfg.planner_after, 0.2 * cfg.seconds)
            self._spin_until(lambda: time.monotonic() - self.loop_start >= after, after + 5, "wait", group)
            group.start("schedule_node", ros_args=ros_args(scheduler="heuristic"), env=EVENTS)
            _say("schedule_node started: the planner solves the default scenario")
        self._spin_until(lambda: self.plant.get("done"), cfg.timeout, "end of the run", group)
        self.loop_end = time.monotonic()
        plant_key = names.absolute(names.PLANT_NODE)
        self._spin_until(lambda: self.health.get(plant_key, {}).get("done") == "True", 10.0,
                         "final plant diagnostics", group)
        end = time.monotonic()
        self._spin_until(lambda: time.monotonic() - end > 1.5, 5.0, "wait", group)   # the others' last figures
        self.plant["latency_unmatched"] = unmatched_answers(self.health)
        return {"plant": self.plant, "stages": stage_figures(self.health), "planner": self._planner_figures(),
                "planner_expected": cfg.planner, "load_average": list(os.getloadavg())}

    def _planner_figures(self) -> dict:
        p, start = self.planner, self.loop_start
        solving, done = p["solving"], p["done"]
        return {"state": p["state"], "solve_start_s": None if solving is None else solving - start,
                "solve_wall_s": None if solving is None or done is None else done - solving,
                "solved_in_run": done is not None and done <= self.loop_end}
