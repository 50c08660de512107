"""transfer_node reliability, end to end: hung solves are killed and their workers replaced, a killed node
is reported by ``gnc transfer-call`` within 2 s, and a client that goes away takes its solve with it.

The solver double ``support.transfer_client:hanging_solver`` hangs for good (ignoring SIGTERM) on requests
with final_radius >= 99 DU and answers the others at once. Processes are found from /proc (psutil when
installed): the pool workers are the children of the node's fork server.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from spacecraft_gnc.ros.environment import ros_environment
from spacecraft_gnc.ros.processes import wait_for
from support.transfer_client import (HANG_RADIUS, ServiceClient, descendants, make_request, pool_workers,
                                     process_alive)
from test_transfer_node import start_node

pytestmark = pytest.mark.ros

HANGING = "solver:=support.transfer_client:hanging_solver"


def hung(k: int = 0):
    return make_request(final_radius=HANG_RADIUS + k, thrust=0.1)


def all_gone(pids, timeout: float) -> bool:
    try:
        wait_for(lambda: not any(process_alive(p) for p in pids), timeout, what="processes to end")
        return True
    except TimeoutError:
        return False


def kill_leftovers(pids) -> None:
    """Our own processes only (recorded descendants of a node we started), by PID."""
    for pid in pids:
        if process_alive(pid):
            os.kill(pid, signal.SIGKILL)


def test_every_worker_hung_then_a_valid_request_is_answered_within_solve_timeout(node_processes, ros_context):
    """workers = 2 both hung: a valid request sent then is answered within solve_timeout + 1 s (the hung
    solves are failed, their workers SIGKILLed and replaced); no worker is left behind, during or after."""
    timeout = 2.0
    proc = start_node(node_processes, HANGING, "workers:=2", f"solve_timeout:={timeout}")
    client = ServiceClient(ros_context)
    try:
        client.wait_ready()
        stuck = [client.client.call_async(hung(k)) for k in range(2)]
        client.spin_until(lambda: len(pool_workers(proc.pid)) == 2, 30, "two busy workers")
        hung_pids = pool_workers(proc.pid)
        t0 = time.monotonic()
        answer = client.call(make_request(final_radius=2.0, thrust=0.1), timeout=30)
        elapsed = time.monotonic() - t0
        client.spin_until(lambda: all(f.done() for f in stuck), 10, "the hung requests' answers")
    finally:
        client.close()
    print(f"\nall {len(hung_pids)} workers hung: a valid request answered after {elapsed:.2f} s "
          f"(solve_timeout {timeout} s)")
    assert answer.success and answer.time_of_flight == 2.0
    assert elapsed < timeout + 1.0
    for f in stuck:
        message = f.result().message
        assert not f.result().success and "timed out after 2 s" in message and "killed and replaced" in message
    assert all_gone(hung_pids, 2.0), "a killed worker is still there"
    assert len(pool_workers(proc.pid)) <= 2
    tree = descendants(proc.pid)
    assert proc.stop() == 0
    assert all_gone(tree, 5.0), f"left behind after the node stopped: {[p for p in tree if process_alive(p)]}"
    assert "workers replaced" in proc.log_text() and "2 timeouts" in proc.log_text()


def test_transfer_call_reports_a_killed_server_within_2_s(node_processes, domain_id):
    """transfer_node SIGKILLed while `gnc transfer-call` waits for its answer: the call ends within 2 s
    with exit code 3 and one line saying the server went away; the node's workers die with it."""
    proc = start_node(node_processes, HANGING, "workers:=1")
    cmd = [str(Path(sys.executable).parent / "gnc"), "transfer-call", "--radius", str(HANG_RADIUS),
           "--thrust", "0.1", "--mdot", "0", "--timeout", "60"]
    call = subprocess.Popen(cmd, env=ros_environment(domain_id), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    tree = []
    try:
        wait_for(lambda: pool_workers(proc.pid), 30, what="the request to reach a worker")
        time.sleep(2.0)                                   # the client has heard the node's 1-Hz heartbeat
        assert call.poll() is None
        tree = descendants(proc.pid)
        t_kill = time.monotonic()
        os.kill(proc.pid, signal.SIGKILL)
        out, err = call.communicate(timeout=20)
        elapsed = time.monotonic() - t_kill
    finally:
        if call.poll() is None:
            call.kill()
            call.wait()
    print(f"\ntransfer-call reported the killed server after {elapsed:.2f} s: {err.strip().splitlines()[-1]}")
    assert call.returncode == 3, err
    assert elapsed < 2.0
    reports = [line for line in err.splitlines() if "went away" in line]
    assert len(reports) == 1 and "[ERROR]" in reports[0] and "/gnc/solve_transfer" in reports[0], err
    assert "Traceback" not in err and out == ""
    try:
        assert all_gone(tree, 5.0), f"orphans of the killed node: {[p for p in tree if process_alive(p)]}"
    finally:
        kill_leftovers(tree)


def test_a_client_that_goes_away_takes_its_solve_with_it(node_processes, ros_context):
    """A client leaves mid-solve: its hung solve's worker is killed and replaced (the next request is
    served); a solve shared by two clients runs on until the second one leaves too."""
    proc = start_node(node_processes, HANGING, "workers:=1", "solve_timeout:=60.0")
    alone = ServiceClient(ros_context, name="leaving_client")
    alone.wait_ready()
    alone.client.call_async(hung(0))
    alone.spin_until(lambda: pool_workers(proc.pid), 30, "a busy worker")
    (first,) = pool_workers(proc.pid)
    t0 = time.monotonic()
    alone.spin_until(lambda: time.monotonic() - t0 > 0.5, 5, "half a second")
    t0 = time.monotonic()
    alone.close()
    assert all_gone([first], 5.0), "the worker of a request nobody awaits was not freed"
    freed = time.monotonic() - t0
    staying = ServiceClient(ros_context, name="staying_client")
    sharing = [ServiceClient(ros_context, name=f"sharing_client_{k}") for k in range(2)]
    open_clients = [staying, *sharing]

    def leave(c):
        open_clients.remove(c)
        c.close()
    try:
        staying.wait_ready()
        assert staying.call(make_request(final_radius=3.0, thrust=0.1), timeout=10).success
        for c in sharing:
            c.wait_ready()
            c.client.call_async(hung(1))
        staying.spin_until(lambda: any(w != first for w in pool_workers(proc.pid)), 30, "the shared solve")
        (shared,) = pool_workers(proc.pid)
        leave(sharing[0])
        time.sleep(1.5)
        assert process_alive(shared), "a solve another client still awaits was stopped"
        leave(sharing[1])
        assert all_gone([shared], 5.0)
        assert staying.call(make_request(final_radius=4.0, thrust=0.1), timeout=10).success
    finally:
        for c in list(open_clients):
            leave(c)
    print(f"\na client left: its worker was killed {freed:.2f} s later")
    assert proc.stop() == 0
    log = proc.log_text()
    assert log.count("a client went away") == 3 and "3 cancelled" in log and "2 workers replaced" in log
