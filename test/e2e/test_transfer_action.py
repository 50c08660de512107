"""The ``solve_transfer`` action of transfer_node, end to end: the node as its own process, an in-process
rclpy action client, and ``gnc transfer-call --action`` as a subprocess.

* Bryson-Ho (Table 2): one feedback per Newton iterate, numbered 1..N with N the result's iterations,
  each |F| and limiter factor equal to the core's own history of the same solve run here in-process; the
  result equals the service's answer; a second goal is a cache hit and gets no feedback.
* A slow case (the real core on the scipy engine, ~30 s, one worker): a cancel mid-solve is answered
  within 1 s, the goal ends CANCELED, the solving worker process is gone, and the next goal is solved by
  a live worker.
* The CLI: feedback lines and a JSON count equal to the iterations; Ctrl-C cancels (exit 130).
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import time

import pytest

from spacecraft_gnc.ros.environment import ros_environment
from spacecraft_gnc.ros.processes import executable
from spacecraft_gnc.ros.names import NAMESPACE, SOLVE_TRANSFER
from support.transfer_client import BRYSON_HO, ServiceClient, make_request, pool_workers, process_alive

pytestmark = pytest.mark.ros

# the real core, slow: 3D, 45.8 deg, ~30 s and ~57 iterates on the scipy engine (DOP853, Python RHS)
SLOW_CASE = dict(final_radius=8.1, thrust=0.003, mass_flow_rate=-0.0005, inclination=0.7994, max_iterations=500)
SLOW_ENV = {"GNC_TRANSFER_ENGINE": "scipy"}


class ActionClient:
    """An in-process client of the action (namespace /gnc, so the relative name is /gnc/solve_transfer)."""

    def __init__(self, context):
        import rclpy
        from rclpy.action import ActionClient as RclpyActionClient
        from rclpy.executors import SingleThreadedExecutor
        from spacecraft_gnc_msgs.action import SolveTransfer
        self.type = SolveTransfer
        self.node = rclpy.create_node("transfer_action_test_client", namespace=NAMESPACE, context=context)
        self.client = RclpyActionClient(self.node, SolveTransfer, SOLVE_TRANSFER)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)

    def spin_until(self, predicate, timeout, what):
        deadline = time.monotonic() + timeout
        while not predicate():
            if time.monotonic() > deadline:
                raise TimeoutError(f"timed out after {timeout} s waiting for {what}")
            self.executor.spin_once(timeout_sec=0.02)

    def send(self, fields: dict, feedback: list, timeout=30.0):
        self.spin_until(self.client.server_is_ready, 30.0, "the action server")
        goal = self.type.Goal()
        for name, value in fields.items():
            setattr(goal, name, value)
        sent = self.client.send_goal_async(goal, feedback_callback=lambda m: feedback.append(m.feedback))
        self.spin_until(sent.done, timeout, "the goal response")
        handle = sent.result()
        assert handle.accepted
        return handle

    def result(self, handle, timeout=60.0):
        """The result. No waiting for feedback after it: rclpy drops a goal's feedback handled after its
        result, so the node must have sent every iterate's first (transfer_action.FEEDBACK_SETTLE)."""
        future = handle.get_result_async()
        self.spin_until(future.done, timeout, "the result")
        return future.result()

    def close(self):
        self.client.destroy()
        self.executor.shutdown()
        self.node.destroy_node()


@pytest.fixture
def action_client(ros_context):
    c = ActionClient(ros_context)
    yield c
    c.close()


def core_history(**fields):
    """The core's solve of the same validated request, in-process: its history rows."""
    from orbit_transfer import solve_transfer
    from spacecraft_gnc.service.transfer_request import core_request, validate_request
    return solve_transfer(core_request(validate_request(fields)))


def test_bryson_ho_feedback_for_each_iterate(node_processes, action_client, ros_context):
    from action_msgs.msg import GoalStatus
    node_processes.start("transfer_node")
    feedback: list = []
    got = action_client.result(action_client.send(BRYSON_HO, feedback))
    assert got.status == GoalStatus.STATUS_SUCCEEDED
    result = got.result
    assert result.success, result.message
    assert result.time_of_flight == pytest.approx(3.31926, abs=5e-5)       # Table 2
    assert [f.iteration for f in feedback] == list(range(1, result.iterations + 1))
    own = core_history(**BRYSON_HO)
    assert own.iterations == result.iterations
    for fb, row in zip(feedback, own.history):
        assert fb.residual_norm == pytest.approx(row["residual_norm"], rel=1e-9, abs=1e-15)
        assert fb.time_of_flight == pytest.approx(row["tf"], rel=1e-12)
    # the factor of the step that led to each iterate (eq. 18), 0 at the initial point
    factors = [0.0] + [row["scale"] for row in own.history[:-1]]
    assert [f.limiter_factor for f in feedback] == pytest.approx(factors, rel=1e-9)
    assert feedback[0].stage == action_client.type.Feedback.STAGE_MODEL_GUESS
    assert {f.stage for f in feedback[1:]} <= {"multiple shooting", "polish"}
    assert all(0.0 < f.limiter_factor <= 1.0 for f in feedback[1:])
    assert all(b.elapsed >= a.elapsed for a, b in zip(feedback, feedback[1:]))

    # the service answers the same (from the cache); a second goal too, without feedback
    service = ServiceClient(ros_context)
    try:
        service.wait_ready()
        resp = service.call(make_request(**BRYSON_HO))
    finally:
        service.close()
    assert (resp.time_of_flight, list(resp.initial_costates), resp.iterations) == \
           (result.time_of_flight, list(result.initial_costates), result.iterations)
    again: list = []
    second = action_client.result(action_client.send(BRYSON_HO, again)).result
    assert not again and second.time_of_flight == result.time_of_flight


def test_cancel_mid_solve_answers_within_a_second_and_frees_the_worker(node_processes, action_client):
    from action_msgs.msg import GoalStatus
    proc = node_processes.start("transfer_node", ros_args=["-p", "workers:=1"], env=SLOW_ENV)
    feedback: list = []
    handle = action_client.send(SLOW_CASE, feedback)
    action_client.spin_until(lambda: len(feedback) >= 3, 60.0, "three iterates of the slow case")
    (worker,) = pool_workers(proc.pid)
    t0 = time.monotonic()
    cancel = handle.cancel_goal_async()
    result = handle.get_result_async()
    action_client.spin_until(lambda: cancel.done() and result.done(), 5.0, "the canceled result")
    answered = time.monotonic() - t0
    print(f"cancel answered in {answered:.3f} s after {len(feedback)} iterates")     # shown with pytest -s
    assert answered < 1.0, f"cancel answered after {answered:.2f} s"
    assert cancel.result().goals_canceling
    assert result.result().status == GoalStatus.STATUS_CANCELED
    assert not result.result().result.success and "cancel" in result.result().result.message
    deadline = time.monotonic() + 5.0
    while process_alive(worker) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not process_alive(worker), "the canceled solve's worker still runs"
    # the next goal needs a worker (workers:=1): a live one solves it
    nxt: list = []
    done = action_client.result(action_client.send(BRYSON_HO, nxt), timeout=60.0)
    assert done.status == GoalStatus.STATUS_SUCCEEDED and done.result.success
    assert len(nxt) == done.result.iterations
    assert worker not in pool_workers(proc.pid)
    node_processes.check_alive()


def _gnc(domain_id, *args, env=None):
    return subprocess.Popen([executable("gnc"), "transfer-call", "--action", *args],
                            env=ros_environment(domain_id, {**os.environ, **(env or {})}),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def test_cli_action_feedback_and_ctrl_c_cancels(node_processes, domain_id):
    proc = node_processes.start("transfer_node", env=SLOW_ENV)
    cli = _gnc(domain_id, "--radius", "1.525", "--thrust", "0.1405", "--mdot", "-0.07488", "--json",
               "--heartbeat-timeout", "10")      # a loaded machine may delay the 1-Hz heartbeat past 1.5 s
    out, err = cli.communicate(timeout=120)
    assert cli.returncode == 0, err
    summary = json.loads(out.strip().splitlines()[-1])
    assert summary["success"] and summary["feedback"] == summary["iterations"] > 1
    assert err.count("]: iterate ") == summary["iterations"]           # one line per iterate without a terminal

    slow = _gnc(domain_id, "--radius", "8.2", "--thrust", "0.003", "--mdot", "-0.0005", "--inclination", "45.8",
                "--max-iterations", "500", "--heartbeat-timeout", "10")
    lines = []
    deadline = time.monotonic() + 60.0
    while sum("]: iterate " in line for line in lines) < 2:
        assert time.monotonic() < deadline, "".join(lines)
        line = slow.stderr.readline()
        assert line, "the CLI ended before two iterates: " + "".join(lines)
        lines.append(line)
    slow.send_signal(signal.SIGINT)
    try:
        out, err = slow.communicate(timeout=15)
    except subprocess.TimeoutExpired:          # say where it is stuck: gnc prints its stacks on SIGUSR1
        slow.send_signal(signal.SIGUSR1)
        time.sleep(1.0)
        slow.kill()
        out, err = slow.communicate()
        raise AssertionError("gnc transfer-call --action still running 15 s after SIGINT:\n"
                             + "".join(lines) + err) from None
    assert slow.returncode == 130, err
    assert "canceling the goal: cancelled: the goal was canceled" in err
    node_processes.check_alive()
    assert "a goal was canceled: its solve was stopped" in proc.log_text()
