"""The demo run: start the nodes one by one (as a user would), bring the managed ones up through their
lifecycle services, watch progress, stop them, analyze the bag.

Order: the recorder (subscribed to every run topic before anything publishes); plant, tracker and planner
started with ``autostart:=false`` and configured; once the graph shows the tracker and the recorder
subscribed to the plant's state and the plant to the torques, and the recorder's diagnostics show every
publisher of the three matched (``publishers:<topic>``), they are activated (plant, tracker, planner);
then the schedule node. Every node but the plant runs on the plant's simulated time
(``use_sim_time``).
"""
from __future__ import annotations

import json
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from ..ros import names
from .demo_report import report_lines
from .run_monitor import RunMonitor
from ..ros.processes import ProcessGroup, ros_args, wait_for

RECORDED = tuple(names.absolute(t) for t in names.RUN_TOPICS)
MANAGED = (names.PLANT_NODE, names.TRACKER_NODE, names.PLANNER_NODE)
RECORDER_BATCH = 0.01   # [s] the recorder takes the loop's messages in batches (docs/performance_ros.md)
# planner and schedule nodes only receive /clock during the loop (every step): rclpy's EventsExecutor takes a
# tick for a fraction of what their Multi/SingleThreadedExecutor costs (docs/performance_ros.md)
EVENTS = {"GNC_EXECUTOR": "events"}


@dataclass
class DemoConfig:
    run_dir: Path
    dt: float = 0.1
    scheduler: str = "heuristic"
    schedule_file: str = ""
    timeout: float = 1800.0
    plots: bool = True
    command_timeout: float = 30.0
    accept_unconverged: bool = False
    viz_period: float = 0.0      # plant's and tracker's viz_period (0: viewer messages with every step)
    onboard: bool = False        # sensors, estimator_node, the tracker fed the estimate (docs/onboard.md)
    sensor_seed: int = 0         # the plant's sensor_seed and the estimator's seed
    dispersion_seed: int | None = None   # Monte Carlo run S through ROS (docs/montecarlo.md)
    dispersions_file: str = ""   # its dispersions (empty: config/dispersions.yaml)

    @property
    def dispersed(self) -> dict:
        """The plant's parameters of a dispersed run ({} for the plain one)."""
        if self.dispersion_seed is None:
            return {}
        out = {"dispersion_seed": int(self.dispersion_seed)}
        if self.dispersions_file:        # (an empty value is no parameter override for rcl)
            out["dispersions_file"] = str(Path(self.dispersions_file).resolve())
        return out

    @property
    def managed(self) -> tuple:
        return MANAGED + ((names.ESTIMATOR_NODE,) if self.onboard else ())


_NODE_LOGGER = []      # the monitor node's logger while it exists: the demo's lines then reach /rosout


def _say(text: str) -> None:
    if _NODE_LOGGER:
        _NODE_LOGGER[-1].info(text)
    else:
        print(f"[demo {time.strftime('%H:%M:%S')}] {text}", flush=True)


def run_demo(config: DemoConfig, domain_id: int) -> dict:
    from ..ros.environment import apply_ros_environment
    apply_ros_environment(domain_id)
    run_dir = Path(config.run_dir)
    if (run_dir / "bag").exists():
        raise FileExistsError(f"{run_dir}/bag exists: choose another --run-dir")
    run_dir.mkdir(parents=True, exist_ok=True)
    _say(f"run folder {run_dir}, ROS_DOMAIN_ID={domain_id}, discovery LOCALHOST")
    wall0 = time.monotonic()
    group = ProcessGroup(domain_id, log_dir=run_dir / "logs")
    try:
        from ..nodes.recorder_node import READY_TEXT, recorder_ros_args
        recorder = group.start("recorder_node", ros_args=recorder_ros_args(run_dir / "bag", list(RECORDED),
                                                                           log_period=0.5, use_sim_time=True,
                                                                           record_time="receive",
                                                                           batch_period=RECORDER_BATCH),
                               env={"RCUTILS_LOGGING_BUFFERED_STREAM": "0"})
        wait_for(lambda: READY_TEXT in recorder.log_text() or not recorder.alive(), 60,
                 what="the recorder to subscribe")
        group.check_alive()
        onboard = {"sensors": True, "sensor_seed": config.sensor_seed} if config.onboard else {}
        group.start("plant_node", ros_args=ros_args(mode="lockstep", autostart=False,
                                                    accept_unconverged=config.accept_unconverged,
                                                    command_timeout=config.command_timeout,
                                                    viz_period=config.viz_period, **onboard,
                                                    **config.dispersed))
        group.start("tracker_node", ros_args=ros_args(dt=config.dt, accept_unconverged=config.accept_unconverged,
                                                      autostart=False, use_sim_time=True,
                                                      viz_period=config.viz_period,
                                                      feedback=_feedback(config)))
        if config.onboard:
            group.start("estimator_node", ros_args=ros_args(seed=config.sensor_seed, autostart=False,
                                                            use_sim_time=True))
        group.start("planner_node", ros_args=ros_args(publish_unconverged=config.accept_unconverged,
                                                      autostart=False, use_sim_time=True), env=EVENTS)
        with Monitor(config, wall0) as monitor:
            monitor.bring_up(group)
            schedule = {"schedule_file": Path(config.schedule_file).resolve()} if config.schedule_file else {}
            group.start("schedule_node", ros_args=ros_args(scheduler=config.scheduler, use_sim_time=True,
                                                           **schedule), env=EVENTS)
            _say("started recorder_node, plant_node, tracker_node, planner_node, schedule_node "
                 f"(pids {', '.join(str(p.pid) for p in group.processes)}); logs in {run_dir / 'logs'}")
            result = monitor.watch(group)
            monitor.bring_down()
            # the recorder may lag the lock-step: stop it only once it has written every state
            if not monitor.wait_recorded(timeout=5.0):
                _wait_recorder_idle(recorder)
        loop_wall = result["loop_wall_s"]
    finally:
        codes = group.stop_all(timeout=15.0)
    _say(f"nodes stopped (exit codes {codes})")
    from ..bag.analysis import evaluate_run
    evaluation = evaluate_run(run_dir, dt=config.dt, onboard_seed=config.sensor_seed if config.onboard else None,
                              dispersion=config.dispersed or None)
    summary = evaluation.summary
    sim_time = summary["reference"]["horizon_s"]
    summary.update({
        "run_dir": str(run_dir), "domain_id": domain_id, "exit_codes": codes,
        "wall_time_s": time.monotonic() - wall0, "loop_wall_time_s": loop_wall,
        "sim_time_s": sim_time, "real_time_factor": sim_time / loop_wall if loop_wall else None,
        "planner_wall_s": result["planner_wall_s"],
        "loop_cpu_ms_per_step": result["loop_cpu_ms_per_step"],
    })
    _check_bag(summary, run_dir, group, config.dt)
    (run_dir / "summary.json").write_text(json.dumps(summary, indent=1, default=float))
    for line in report_lines(summary):
        _say(line)
    sys.stdout.flush()
    if config.plots:
        from .run_plots import plot_run
        paths = plot_run(run_dir, run_dir / "plots", dt=config.dt, evaluation=evaluation)
        _say(f"{len(paths)} figures in {run_dir / 'plots'}")
    return summary


def _feedback(config: DemoConfig) -> str:
    """The tracker's feedback: the estimate (onboard), the measured state (dispersed), or the truth."""
    return "estimate" if config.onboard else "measured" if config.dispersed else "truth"


def _check_bag(summary: dict, run_dir: Path, group: ProcessGroup, dt: float) -> None:
    """The bag's own checks into ``summary``: both readers agree, every published message recorded, one time
    base; ``ok`` when those hold and the loop completed and equals the in-process loop."""
    from ..bag import verify_bag
    from ..bag.accounting import message_accounting, published_from_logs
    from ..bag.timebase import time_base_report
    check = verify_bag(run_dir)
    summary["bag_check"] = {k: check[k] for k in ("agree", "problems", "metadata_counts", "mcap_message_count",
                                                  "profile")}
    published = published_from_logs({p.name: p.log_text() for p in group.processes})
    summary["messages"] = message_accounting(run_dir, published)
    summary["time_base"] = time_base_report(run_dir, dt, run_nodes=[p.name for p in group.processes])
    summary["ok"] = bool(summary.get("lockstep_complete") and summary.get("closed_loop")
                         and summary.get("transport_max_state_diff", float("inf")) <= 1e-6 and check["agree"]
                         and summary["messages"]["complete"])


def recorder_publishers_needed(nodes, onboard: bool = False, dispersed: bool = False) -> dict[str, int]:
    """Per recorded topic (fully qualified), how many publishers ``nodes`` (managed: they send nothing before
    activation) have on it, from ``names.ENDPOINTS``; /diagnostics aside (every node reports from its start,
    TRANSIENT_LOCAL with a history for the recorder's late match), and the onboard topics (sensors, estimate,
    wheel status, /tf_static) only with ``onboard`` (the plant publishes its sensors only with sensors:=true),
    the measured state only when ``dispersed``."""
    skip = ({names.DIAGNOSTICS} | (set() if onboard else set(names.ONBOARD_TOPICS))
            | (set() if dispersed else set(names.DISPERSED_TOPICS)))
    need: dict[str, int] = {}
    for node in nodes:
        for topic in names.ENDPOINTS[node]["publishes"]:
            full = names.absolute(topic)
            if topic not in skip and full in RECORDED:
                need[full] = need.get(full, 0) + 1
    return need


def process_cpu_s(pid: int) -> float | None:
    """User + system CPU time of process ``pid`` so far [s] (Linux /proc; None where unavailable)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return None
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def process_rss_kib(pid: int) -> int | None:
    """Resident memory of process ``pid`` (VmRSS) [KiB] (Linux /proc; None where unavailable)."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    except (OSError, IndexError, ValueError):
        return None
    return None


def _cpu_snapshot(group: ProcessGroup) -> dict[str, float | None]:
    return {p.name: process_cpu_s(p.pid) for p in group.processes}


def loop_cpu_per_step(first: tuple, last: tuple) -> dict[str, float]:
    """CPU ms per closed-loop step of each process between two (step, snapshot) points."""
    (s0, c0), (s1, c1) = first, last
    if s1 <= s0:
        return {}
    return {name: round(1e3 * (c1[name] - c0[name]) / (s1 - s0), 4) for name in c1
            if c1.get(name) is not None and c0.get(name) is not None}


def _wait_recorder_idle(recorder, quiet: float = 1.5, timeout: float = 30.0) -> None:
    """Wait until the recorder's periodic 'recorded N messages' count stops changing."""
    import re
    pattern = re.compile(r"recorded (\d+) messages")
    last, since, deadline = None, time.monotonic(), time.monotonic() + timeout
    while time.monotonic() < deadline and recorder.alive():
        counts = pattern.findall(recorder.log_text())
        now = counts[-1] if counts else None
        if now != last:
            last, since = now, time.monotonic()
        elif time.monotonic() - since >= quiet:
            return
        time.sleep(0.2)


class Monitor(RunMonitor):
    """The demo's own node: drives the lifecycles, follows the planner and the plant, returns when the
    plant reports its run done."""
    NODE_NAME = "demo_monitor"

    def __init__(self, config: DemoConfig, wall0: float):
        self.config, self.wall0 = config, wall0

    def setup(self) -> None:
        from diagnostic_msgs.msg import DiagnosticArray
        from spacecraft_gnc_msgs.msg import PlannerStatus, PlantStatus
        from ..ros.qos import LATCHED, STATUS
        self.state = {"step": -1, "t": 0.0, "done": None, "planner": None, "loop_start": None,
                      "planner_done": None}
        # progress comes from the plant's once-a-second status, not from the state stream: an observer on
        # the state would be one more subscriber on the lock-step's critical path
        self.node.create_subscription(PlannerStatus, names.PLANNER_STATUS, self._on_planner, STATUS)
        self.node.create_subscription(PlantStatus, names.PLANT_STATUS, self._on_plant, LATCHED)
        self.health: dict[str, dict] = {}
        self.errors: dict[str, tuple] = {}
        self.node.create_subscription(DiagnosticArray, names.DIAGNOSTICS, self._on_diagnostics, STATUS)
        _NODE_LOGGER.append(self.node.get_logger())

    def _close(self) -> None:
        _NODE_LOGGER.clear()
        super()._close()

    def bring_up(self, group: ProcessGroup) -> None:
        """Configure plant, tracker, planner; wait until the loop's subscriptions are in the graph;
        activate them in order."""
        managed = self.config.managed
        for name in managed:
            self._lifecycle(name).change("configure")
            group.check_alive()
        # state: tracker + recorder; torque: plant + recorder; reference: plant + tracker + recorder;
        # /clock: recorder, tracker, planner (use_sim_time). Onboard: the estimator takes the state (the
        # step's marker), the sensors, the reference and /clock; the tracker and the recorder the estimate
        need = {names.STATE: 2, names.TORQUE: 2, names.REFERENCE: 3, names.CLOCK: 3}
        if self.config.onboard:
            need.update({names.REFERENCE: 4, names.CLOCK: 4, names.GYRO: 2, names.STAR_TRACKER: 2,
                         names.TACHOMETERS: 2, names.STATE_ESTIMATE: 2, names.TORQUE: 3})
        if self.config.dispersed:        # the tracker answers the measured state; the recorder takes both
            need.update({names.STATE: 1, names.MEASURED_STATE: 2})
        # and nothing is sent before the recorder has matched it: every publisher of the three (their
        # first statuses and states would otherwise race discovery)
        recorded = recorder_publishers_needed(managed, self.config.onboard, bool(self.config.dispersed))
        deadline = time.monotonic() + 30.0
        while (any(self.node.count_subscribers(names.absolute(t)) < n for t, n in need.items())
               or self.recorder_unmatched(recorded)):
            if time.monotonic() > deadline:
                raise TimeoutError("demo: the loop's subscriptions did not appear in the ROS graph in 30 s "
                                   f"(recorder still to match: {self.recorder_unmatched(recorded) or 'none'})")
            self.executor.spin_once(timeout_sec=0.05)
        for name in managed:
            self._lifecycle(name).change("activate")
        _say("configured and activated " + ", ".join(managed) + " through their lifecycle services")

    def bring_down(self) -> None:
        self.deactivate(self.config.managed)

    def _on_planner(self, m) -> None:
        from spacecraft_gnc_msgs.msg import PlannerStatus
        self.state["planner"] = m
        if m.state in (PlannerStatus.CONVERGED, PlannerStatus.FAILED, PlannerStatus.REJECTED):
            self.state["planner_done"] = self.state["planner_done"] or time.monotonic()
            _say(f"planner: {m.message}")
            if m.state != PlannerStatus.CONVERGED and not (self.config.accept_unconverged
                                                           and m.state == PlannerStatus.FAILED):
                self.state["done"] = {"error": f"planner: {m.message}"}

    def _on_diagnostics(self, m) -> None:
        from diagnostic_msgs.msg import DiagnosticStatus
        for status in m.status:
            self.health[status.name] = {kv.key: kv.value for kv in status.values}
            if status.level == DiagnosticStatus.ERROR and status.message.startswith("lost "):
                self.errors[status.name] = (status.level, status.message, None)

    def _check_peers(self) -> None:
        """Stop when a node reports a lost peer on /diagnostics (before its process is seen gone)."""
        for name, (level, message, _) in self.errors.items():
            raise RuntimeError(f"demo stopped: {name} reports '{message}'")

    def recorder_unmatched(self, need: dict[str, int]) -> dict[str, int]:
        """The topics on which the recorder's diagnostics show fewer matched publishers than ``need``."""
        values = self.health.get(names.absolute(names.RECORDER_NODE), {})
        return {t: n for t, n in need.items() if int(float(values.get(f"publishers:{t}", 0))) < n}

    def recorded(self, topic: str) -> int | None:
        """What the recorder's diagnostics say it wrote of ``topic`` (None before it says)."""
        values = self.health.get(names.absolute(names.RECORDER_NODE), {})
        for key in (f"messages:{topic}", f"written:{topic}"):
            if key in values:
                return int(float(values[key]))
        return None

    def wait_recorded(self, timeout: float = 60.0) -> bool:
        """Spin until the recorder has written every state the plant published; False when it never says."""
        done = self.state["done"] or {}
        want = done.get("states_published")
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            got = self.recorded(names.absolute(names.STATE))
            if want is not None and got is not None and got >= want:
                return True
            self.executor.spin_once(timeout_sec=0.1)
        return False

    def _on_plant(self, m) -> None:
        if m.done:
            self.state["done"] = {"wall_time": m.wall_time, "steps": m.steps, "missing": m.missing,
                                  "states_published": m.states_published}
            return
        if self.state["loop_start"] is None:
            self.state["loop_start"] = time.monotonic()
        self.state["step"], self.state["t"] = int(m.step), float(m.sim_time)

    def watch(self, group: ProcessGroup) -> dict:
        from spacecraft_gnc_msgs.msg import PlannerStatus
        state, last_print, last_iter = self.state, 0.0, -1
        cpu_first = None                            # (step, CPU of each process) once the loop runs
        while state["done"] is None:
            self.executor.spin_once(timeout_sec=0.1)
            if cpu_first is None and state["step"] > 0:
                cpu_first = (state["step"], _cpu_snapshot(group))
            now = time.monotonic()
            if now - self.wall0 > self.config.timeout:
                raise TimeoutError(f"demo: no result after {self.config.timeout} s")
            group.check_alive()                     # a dead node process, named with its log's tail
            self._check_peers()
            if now - last_print >= 2.0:
                last_print = now
                p = state["planner"]
                if state["step"] > 0:
                    _say(f"closed loop: sim t = {state['t']:6.1f} s, step {state['step']}")
                elif p is not None and p.state == PlannerStatus.SOLVING and p.iteration != last_iter:
                    last_iter = p.iteration
                    _say(f"planner: PTR iteration {p.iteration}, J_vc = {p.j_vc:.3g}, J_tr = {p.j_tr:.3g}, "
                         f"{p.elapsed:.1f} s")
                elif state["step"] <= 0:
                    _say("waiting for the schedule, the PTR solve and the tracker's gains ...")
        if "error" in state["done"]:
            raise RuntimeError(state["done"]["error"])
        cpu = loop_cpu_per_step(cpu_first, (int(state["done"]["steps"]), _cpu_snapshot(group))) \
            if cpu_first else {}
        return {"loop_wall_s": float(state["done"]["wall_time"]), "loop_cpu_ms_per_step": cpu,
                "planner_wall_s": (state["planner_done"] - self.wall0) if state["planner_done"] else None,
                "plant": state["done"]}
