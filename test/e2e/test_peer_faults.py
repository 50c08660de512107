"""Deaths detected: the plant, the tracker and the planner SIGKILLed at three moments each (before the
reference, mid-run, mid-solve). Each time a surviving peer reports the lost node on /diagnostics within
2 s (DDS liveliness; the report's own ``peer_<role>_lost_at`` against the kill's wall time, so a slow test
client does not count against the node; the client must have it within 10 s), the node is restarted, and the loop resumes to a complete run: a new run id, and no
step twice within any run. ``gnc demo`` stops with a message naming a killed plant."""
from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time

import pytest

from support.contract import ContractClient
from test_nodes_planner import small_schedule

pytestmark = [pytest.mark.ros, pytest.mark.slow]

DETECT_WITHIN = 2.0   # [s] the bound docs/reliability.md states
WATCHERS = {"plant_node": ("tracker_node",), "tracker_node": ("plant_node",),
            "planner_node": ("plant_node", "tracker_node")}
ROLE = {"plant_node": "plant", "tracker_node": "tracker", "planner_node": "planner"}


def _schedule_pub(client):
    from spacecraft_gnc_msgs.msg import PlannerStatus, PointingSchedule
    from spacecraft_gnc.ros import names
    from spacecraft_gnc.ros.qos import LATCHED, STATUS
    client.planner_status = []
    client.node.create_subscription(PlannerStatus, names.PLANNER_STATUS, client.planner_status.append, STATUS)
    return client.node.create_publisher(PointingSchedule, names.SCHEDULE, LATCHED)


def _configure_restarted(client, name: str, timeout: float = 60.0):
    """Configure the restarted ``name``: the killed one's lifecycle services stay in the graph for DDS's
    participant lease, so a request may first reach only them (no answer); ask again until the new node
    answers. Returns its LifecycleClient."""
    from spacecraft_gnc.ros.lifecycle_client import LifecycleError
    node = client.lifecycle(name)
    deadline = time.monotonic() + timeout
    while True:
        try:
            if node.state(timeout=2.0) != "inactive":
                node.change("configure", timeout=5.0)
            return node
        except LifecycleError:
            if time.monotonic() > deadline:
                raise


def _lost_report(client, watcher: str, role: str, since: int) -> bool:
    """Whether ``watcher`` holds ``peer_<role>: lost`` and headlined the loss in one of its /diagnostics
    messages after the first ``since`` (the headline need not be the latest: a run that ends right after
    the loss says so next, while the key stays)."""
    name = client.names.absolute(watcher)
    return (client.values(watcher).get(f"peer_{role}") == "lost"
            and any(m.startswith(f"lost {role} ") for m in client.health_messages[name][since:]))


def _said_so_far(client, watchers) -> dict[str, int]:
    return {w: len(client.health_messages[client.names.absolute(w)]) for w in watchers}


def _health_of(client, watchers) -> str:
    return "; ".join(f"{w}: {client.health.get(client.names.absolute(w))}" for w in watchers)


@pytest.mark.parametrize("moment", ["before_reference", "mid_solve", "mid_run"])
@pytest.mark.parametrize("victim", ["plant_node", "tracker_node", "planner_node"])
def test_killed_node_is_reported_and_the_loop_resumes(ros_context, node_processes, victim, moment):
    from spacecraft_gnc.ros import names
    from spacecraft_gnc.ros.conversions import schedule_msg
    from spacecraft_gnc_msgs.msg import PlannerStatus
    client = ContractClient(ros_context, f"faults_{victim}_{moment}")
    # the client's own reference publisher (never used here) would count as a live "planner" for the watches,
    # so that a watch could say "alive" before it had matched the real planner, and miss its death
    client.node.destroy_publisher(client.ref_pub)
    try:
        schedule_pub = _schedule_pub(client)
        procs = {exe: node_processes.start(exe, ros_args=["-p", "command_timeout:=0.5"] if exe == "plant_node"
                                           else [])
                 for exe in ("plant_node", "tracker_node", "planner_node")}
        role = ROLE[victim]
        # every watcher has seen the victim alive before it dies
        try:
            client.spin_until(lambda: all(client.values(w).get(f"peer_{role}") == "alive" for w in WATCHERS[victim]),
                              60, f"the watchers to see {victim}")
        except TimeoutError as exc:        # say what they do report
            raise TimeoutError(f"{exc}: {_health_of(client, WATCHERS[victim])}") from None
        # mid-run needs a loop long enough to be killed in (the compiled loop runs 1,200 steps in ~2 s), and
        # the test's own subscriptions must be in the graph before it starts
        schedule = small_schedule(f"faults-{victim}-{moment}", K=601 if moment == "mid_run" else 121, n=6,
                                  angle_deg=40.0)
        client.spin_until(lambda: client.node.count_publishers(names.absolute(names.TORQUE)) >= 1
                          and client.node.count_publishers(names.absolute(names.STATE)) >= 1, 30, "the loop's topics")
        client.spin_for(0.5)
        if moment != "before_reference":
            schedule_pub.publish(schedule_msg(schedule))
            if moment == "mid_solve":
                client.spin_until(lambda: any(s.state == PlannerStatus.SOLVING for s in client.planner_status), 60,
                                  "the solve to start")
            else:
                client.spin_until(lambda: len(client.torques) >= 30, 120, "the loop to run")
        said = _said_so_far(client, WATCHERS[victim])
        killed_at = time.time()
        os.kill(procs[victim].pid, signal.SIGKILL)
        procs[victim].stop()                              # reaps it
        client.spin_until(lambda: all(_lost_report(client, w, role, said[w]) for w in WATCHERS[victim]), 10,
                          lambda: f"{victim}'s death to be reported ({_health_of(client, WATCHERS[victim])})")
        received = time.time() - killed_at
        detected = max(float(client.values(w)[f"peer_{role}_lost_at"]) for w in WATCHERS[victim]) - killed_at
        print(f"{victim} killed {moment}: lost reported after {detected:.3f} s (received after {received:.3f} s)")
        assert 0.0 < detected <= DETECT_WITHIN, f"{victim} lost reported after {detected:.2f} s"
        assert all(victim in client.values(w)[f"peer_{role}_nodes"] for w in WATCHERS[victim])

        if victim == "plant_node":
            # the restarted plant runs as soon as it is active (the reference is latched): it is activated
            # only once this client's state subscription has matched its publisher, or a loaded machine
            # could finish the run before the client hears any of it
            matched = client.state_matches
            node_processes.start(victim, name=f"{victim}_restarted",
                                 ros_args=["-p", "command_timeout:=0.5", "-p", "autostart:=false"])
            plant = _configure_restarted(client, victim)
            client.spin_until(lambda: client.state_matches > matched, 30, "the restarted plant's state stream")
            plant.change("activate")
        else:
            node_processes.start(victim, name=f"{victim}_restarted")
        if moment == "before_reference":
            client.spin_until(lambda: client.node.count_publishers("/gnc/state") >= 1, 30, "the plant's stream")
            schedule_pub.publish(schedule_msg(schedule))
        client.spin_until(lambda: any(m.done for m in client.plant_status), 240, "a complete run after the restart")
        done = next(m for m in client.plant_status if m.done)
        assert done.schedule_id == schedule.schedule_id
        client.spin_until(lambda: any(s.run_id == done.run_id and s.step == done.steps for s in client.states),
                          30, "the run's last state")
        assert done.steps == round(schedule.horizon / 0.1) and done.commands + done.missing == done.steps
        # the client may have joined the restarted plant's stream late: what it got is one unbroken tail
        run_steps = sorted({s.step for s in client.states if s.run_id == done.run_id})
        assert run_steps == list(range(run_steps[0], done.steps + 1)), "a gap in the finished run"
        for run_id in {s.run_id for s in client.states}:
            # before the loop's first command the plant offers step 0 again to a newly matched subscriber
            # (a late tracker); that is the same message again, and no other step appears twice
            run = [s for s in client.states if s.run_id == run_id]
            steps = [s.step for s in run if s.step > 0]
            assert len(steps) == len(set(steps)), f"a step twice in run {run_id}"
            firsts = [s for s in run if s.step == 0]
            assert all(s == firsts[0] for s in firsts), f"two different step-0 states in run {run_id}"
        if victim == "plant_node" and moment == "mid_run":
            assert len({s.run_id for s in client.states}) == 2, "the restarted plant did not start a new run"
        client.spin_until(lambda: all(client.values(w).get(f"peer_{role}") == "alive" for w in WATCHERS[victim]),
                          30, f"the watchers to see {victim} back")
    finally:
        client.close()


def test_demo_stops_naming_a_killed_plant(tmp_path, domain_id):
    from adcs_planner.pointing_schedule import save_schedule
    path = save_schedule(small_schedule("demo-fault", K=301, n=8, angle_deg=40.0), tmp_path / "s.json")
    gnc = os.path.join(os.path.dirname(sys.executable), "gnc")
    demo = subprocess.Popen([gnc, "demo", "--run-dir", str(tmp_path / "run"), "--domain-id", str(domain_id),
                             "--schedule", str(path), "--no-plots"], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, start_new_session=True)
    out, plant_pid = [], None
    try:
        for line in demo.stdout:
            out.append(line)
            m = re.search(r"\(pids (\d+), (\d+),", line)
            if m:
                plant_pid = int(m.group(2))               # recorder, plant, tracker, planner, schedule
            if plant_pid and "closed loop: sim t" in line:
                os.kill(plant_pid, signal.SIGKILL)
                killed = time.monotonic()
                break
        rest, _ = demo.communicate(timeout=120)
        out.append(rest)
    finally:
        if demo.poll() is None:
            os.killpg(demo.pid, signal.SIGKILL)
            demo.wait()
    text = "".join(out)
    assert demo.returncode == 1, text[-2000:]
    assert re.search(r"gnc demo: failed: .*plant", text), text[-2000:]
    assert time.monotonic() - killed < 60
