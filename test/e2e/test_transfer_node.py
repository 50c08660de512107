"""transfer_node end to end: the node runs as its own process (its console script, as a user would start
it) and is called from an in-process rclpy client; ``gnc transfer-call`` is run as a subprocess.

Solver test doubles (``support.transfer_client``) make the concurrency, cache and fault tests independent of
solve times; the Bryson-Ho and bad-input tests use the real orbit-transfer core. The same mechanics without
ROS or processes: test/unit/spacecraft_gnc/test_transfer_jobs.py.
"""
from __future__ import annotations

import json
import math
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings

from spacecraft_gnc.ros import names
from spacecraft_gnc.ros.environment import ros_environment
from spacecraft_gnc.ros.names import SOLVE_TRANSFER
from spacecraft_gnc.ros.processes import wait_for
from support.transfer_client import BRYSON_HO, ServiceClient, make_request, pool_workers

pytestmark = pytest.mark.ros

TEST_DIR = str(Path(__file__).resolve().parents[1])
SUPPORT = "support.transfer_client"
REPO = Path(__file__).resolve().parents[2]


def start_node(node_processes, *params: str, extra_ros_args=(), name="transfer_node"):
    """Start transfer_node with ``-p name:=value`` parameters; test/ is on its PYTHONPATH for the doubles."""
    ros_args = []
    for p in params:
        ros_args += ["-p", p]
    ros_args += list(extra_ros_args)
    env = {"PYTHONPATH": os.pathsep.join([TEST_DIR, os.environ.get("PYTHONPATH", "")])}
    return node_processes.start("transfer_node", name=name, ros_args=ros_args, env=env)


@pytest.fixture
def client(ros_context):
    c = ServiceClient(ros_context)
    yield c
    c.close()


def log_origins(proc) -> list[str]:
    """The [origin] tag of each request line in the node's log, in log order."""
    return re.findall(r"\]: request #\d+ .* \[(\w+)\] [\d.]+ ms", proc.log_text())


def assert_alive(node_processes):
    node_processes.check_alive()


# ---------------------------------------------------------------- the real core

def core_solution(**fields):
    """The core called directly, in-process, on the same validated request."""
    from spacecraft_gnc.service.transfer_request import solve_request, validate_request
    return solve_request(validate_request(fields))


def test_bryson_ho_through_service(node_processes, client):
    """Table 2: the service returns exactly what the core returns (the transport adds no error)."""
    proc = start_node(node_processes)
    client.wait_ready()
    resp = client.call(make_request(**BRYSON_HO, trajectory_samples=41))
    assert resp.success, resp.message
    assert resp.time_of_flight == pytest.approx(3.31926, abs=5e-5)
    costates = dict(zip(resp.costate_names, resp.initial_costates))
    # paper digits within 2 units of the last printed place (the core's own tests hold the exact digits);
    # the service must add nothing to what the core computes:
    assert costates["lambda_u"] == pytest.approx(0.4949228, abs=2e-7)
    assert costates["lambda_v"] == pytest.approx(1.0785465, abs=2e-7)
    direct = core_solution(**BRYSON_HO, trajectory_samples=41)
    assert resp.time_of_flight == direct["time_of_flight"]
    assert list(resp.initial_costates) == list(direct["initial_costates"])
    assert resp.iterations == direct["iterations"] and resp.region == direct["region"]
    assert resp.formulation == direct["formulation"]
    assert len(resp.trajectory_time) == 41 and resp.trajectory_time[0] == 0.0
    assert resp.trajectory_time[-1] == pytest.approx(resp.time_of_flight)
    names = list(resp.state_names)
    n = len(names)
    assert names[:7] == ["x", "y", "z", "xdot", "ydot", "zdot", "mass"] and len(resp.trajectory_states) == 41 * n
    last = resp.trajectory_states[40 * n:]
    assert math.hypot(last[0], last[1]) == pytest.approx(1.525, abs=1e-8)         # r(tf) = R
    assert last[6] == pytest.approx(1 - 0.07488 * resp.time_of_flight)           # m(tf)
    assert list(resp.trajectory_states) == list(direct["trajectory_states"])
    assert proc.alive()


BAD_REQUESTS = [  # (fields on top of Bryson-Ho, field the message must name)
    (dict(final_radius=0.0), "final_radius"),
    (dict(final_radius=-1.5), "final_radius"),
    (dict(final_radius=1.0), "final_radius"),
    (dict(final_radius=math.nan), "final_radius"),
    (dict(thrust=0.0), "thrust"),
    (dict(thrust=-0.2), "thrust"),
    (dict(thrust=math.inf), "thrust"),
    (dict(mass_flow_rate=-math.inf), "mass_flow_rate"),
    (dict(mass_flow_rate=0.1), "mass_flow_rate"),
    (dict(final_radius=5.0, thrust=0.1, mass_flow_rate=-0.5), "mass_flow_rate"),   # burnout at 2 TU
    (dict(initial_guess=[50.0, 0.5, 1.0]), "initial_guess"),                         # tf after burnout
    (dict(inclination=-0.2), "inclination"),
    (dict(inclination=math.radians(200.0)), "inclination"),
    (dict(inclination=90.0), "inclination"),
    (dict(raan=math.nan), "raan"),
    (dict(final_tangential_velocity=-1.0), "final_tangential_velocity"),
    (dict(final_radial_velocity=math.inf), "final_radial_velocity"),
    (dict(formulation="fastest"), "formulation"),
    (dict(max_iterations=100000), "max_iterations"),
    (dict(trajectory_samples=1), "trajectory_samples"),
    (dict(trajectory_samples=5_000_000), "trajectory_samples"),
    (dict(initial_guess=[1.0]), "initial_guess"),
]


def test_bad_inputs_are_reported_and_the_node_keeps_serving(node_processes, client):
    proc = start_node(node_processes)
    client.wait_ready()
    responses, _ = client.call_many([make_request(**{**BRYSON_HO, **extra}) for extra, _ in BAD_REQUESTS])
    for (extra, field_name), resp in zip(BAD_REQUESTS, responses):
        assert not resp.success, (extra, resp.message)
        assert field_name in resp.message, (extra, resp.message)
    assert proc.alive()
    good = client.call(make_request(**BRYSON_HO))
    assert good.success and good.time_of_flight == pytest.approx(3.31926, abs=5e-5)
    # iteration limit: a limit of 1 cannot converge from the model guess -> failed, not a crash
    capped = client.call(make_request(**BRYSON_HO, max_iterations=1, trajectory_samples=5))
    assert not capped.success and "iteration" in capped.message.lower()
    assert len(capped.trajectory_time) == 0
    assert proc.alive() and "Traceback" not in proc.log_text()


def test_real_core_short_solves_pass_a_long_3d_solve(node_processes, client):
    """A long 3D solve (the inclined spiral R = 50, T = 0.01, i = 60 deg: ~120 iterates; the Table 3 cases
    now take milliseconds) and coplanar ones sent together: with 2 workers the coplanar answers come back
    while the 3D solve is still running."""
    start_node(node_processes, "workers:=2")
    client.wait_ready()
    slow = make_request(final_radius=50.0, thrust=0.01, mass_flow_rate=0.0, inclination=math.radians(60.0),
                        formulation="paper")
    fast = [make_request(final_radius=1.2 + 0.1 * k, thrust=0.1405, mass_flow_rate=-0.07488) for k in range(3)]
    responses, done_at = client.call_many([slow, *fast], timeout=120)
    assert all(r.success for r in responses), [r.message for r in responses]
    assert len(responses[0].initial_costates) == 6 and responses[0].formulation == "paper"
    assert max(done_at[1:]) < done_at[0], done_at


# ---------------------------------------------------------------- mechanics, with solver doubles

def test_concurrent_requests_fast_not_blocked_by_slow(node_processes, client):
    """workers = 2: a 3-s solve occupies one worker; the short ones go through the other meanwhile."""
    proc = start_node(node_processes, f"solver:={SUPPORT}:sleepy_solver", "workers:=2")
    client.wait_ready()
    slow = make_request(final_radius=30.0, thrust=0.1, mass_flow_rate=0.0)           # sleeps 3 s
    fast = [make_request(final_radius=1.2 + 0.1 * k, thrust=0.1, mass_flow_rate=0.0) for k in range(5)]
    responses, done_at = client.call_many([slow, *fast], timeout=60)
    assert all(r.success for r in responses)
    assert [r.time_of_flight for r in responses] == pytest.approx([60.0] + [2.4 + 0.2 * k for k in range(5)])
    assert max(done_at[1:]) < done_at[0], done_at        # every short one finished before the long one
    assert proc.alive()


def test_cache_hits_and_shared_inflight_solves(node_processes, client):
    proc = start_node(node_processes, f"solver:={SUPPORT}:sleepy_solver", "cache_size:=4")
    client.wait_ready()
    req = dict(final_radius=5.0, thrust=0.2, mass_flow_rate=-0.01, trajectory_samples=3)
    first, done_first = client.call_many([make_request(**req)] * 3)       # identical, concurrent: one solve
    assert all(r.success for r in first) and len({r.time_of_flight for r in first}) == 1
    wait_for(lambda: len(log_origins(proc)) >= 3, 10, what="log lines")
    assert sorted(log_origins(proc)) == ["shared", "shared", "solved"]
    again, done_again = client.call_many([make_request(**req)])
    assert list(again[0].trajectory_time) == list(first[0].trajectory_time)
    assert done_again[0] < min(done_first)                # 0.5-s solve not repeated
    # same problem spelt differently (empty formulation = optimal, 0 iterations = default) hits the cache
    client.call(make_request(**req, formulation="optimal", max_iterations=0))
    wait_for(lambda: len(log_origins(proc)) >= 5, 10, what="log lines")
    assert log_origins(proc)[3:] == ["cache", "cache"]
    # LRU eviction: 4 more distinct requests push the first one out
    client.call_many([make_request(final_radius=1.1 + 0.1 * k, thrust=0.2, mass_flow_rate=0.0) for k in range(4)])
    client.call(make_request(**req))
    wait_for(lambda: len(log_origins(proc)) >= 10, 10, what="log lines")
    assert log_origins(proc)[-1] == "solved"


def test_solver_errors_and_worker_death_do_not_take_the_node_down(node_processes, client):
    proc = start_node(node_processes, f"solver:={SUPPORT}:crashing_solver")
    client.wait_ready()
    bug, rejected, fine = client.call_many([make_request(final_radius=2.0, thrust=2.0),
                                            make_request(final_radius=2.0, thrust=0.7),
                                            make_request(final_radius=2.0, thrust=0.1)])[0]
    assert not bug.success and "solver error: RuntimeError" in bug.message
    assert not rejected.success and rejected.message.startswith("thrust:")
    assert fine.success
    # a worker process killed mid-solve (SIGKILL): that request fails, the pool restarts, service goes on
    proc2 = start_node(node_processes, f"solver:={SUPPORT}:sleepy_solver", "workers:=1",
                       extra_ros_args=["-r", f"{SOLVE_TRANSFER}:=/test/solve_transfer_kill"], name="kill")
    c2 = ServiceClient(client.node.context, "/test/solve_transfer_kill", name="kill_client")
    try:
        c2.wait_ready()
        future = c2.client.call_async(make_request(final_radius=40.0, thrust=0.1))   # sleeps 4 s
        c2.spin_until(lambda: pool_workers(proc2.pid), 20, "a pool worker")
        workers = pool_workers(proc2.pid)
        time.sleep(0.5)
        for pid in workers:
            os.kill(pid, signal.SIGKILL)
        c2.spin_until(future.done, 30, "the killed request's answer")
        died = future.result()
        assert not died.success and "died" in died.message
        after = c2.call(make_request(final_radius=2.0, thrust=0.1))
        assert after.success
        assert proc2.alive() and proc.alive()
    finally:
        c2.close()


def test_parameters_file_remap_and_clean_sigint(node_processes, ros_context):
    """--params-file config/transfer_node.yaml, a remapped service name, descriptors with ranges (and which
    are live), SIGUSR1 prints the node's stacks and it goes on, and Ctrl-C (SIGINT) ends the node with code
    0 and no traceback."""
    from rcl_interfaces.srv import DescribeParameters
    proc = start_node(node_processes, extra_ros_args=[
        "--params-file", str(REPO / "config" / "transfer_node.yaml"),
        "-r", f"{SOLVE_TRANSFER}:=/test/solve_transfer_remapped", "-p", "cache_size:=7"])
    c = ServiceClient(ros_context, "/test/solve_transfer_remapped")
    try:
        c.wait_ready()
        describe = c.node.create_client(DescribeParameters,
                                        f"{names.absolute(names.TRANSFER_NODE)}/describe_parameters")
        c.spin_until(describe.service_is_ready, 20, "describe_parameters")
        future = describe.call_async(DescribeParameters.Request(names=["workers", "solve_timeout", "pool"]))
        c.spin_until(future.done, 20, "parameter descriptors")
        workers, timeout, pool = future.result().descriptors
        assert workers.description and workers.integer_range[0].from_value == 1 and workers.read_only
        assert timeout.floating_point_range[0].to_value == 86400.0 and not timeout.read_only   # live
        assert "process" in pool.additional_constraints
        resp = c.call(make_request(final_radius=1.0, thrust=0.1))
        assert not resp.success and resp.message.startswith("final_radius:")
    finally:
        c.close()
    assert "cache 7" in proc.log_text()
    proc.signal(signal.SIGUSR1)
    wait_for(lambda: "most recent call first" in proc.log_text(), 10, what="the node's stacks")
    assert proc.alive() and "in _run_node" in proc.log_text()
    assert proc.stop() == 0
    log = proc.log_text()
    assert "Traceback" not in log and "shutting down: 1 requests, 1 answered" in log


def test_parameter_table_matches_the_jobs():
    """In-process, no graph: the node's parameters are unique, described, and give the jobs and the request
    limits their settings with the same defaults (config/transfer_node.yaml lists the same values)."""
    from spacecraft_gnc.service.transfer_request import Limits
    from spacecraft_gnc.nodes.transfer_node import PARAMS, limits_from
    from spacecraft_gnc.service.transfer_jobs import JobSettings
    declared = [p.name for p in PARAMS]
    assert {"workers", "cache_size", "solve_timeout"} <= set(declared) and len(declared) == len(set(declared))
    assert all(p.description for p in PARAMS)
    assert [p.name for p in PARAMS if not p.read_only] == ["solve_timeout"]
    defaults = {p.name: p.default for p in PARAMS}
    assert JobSettings.from_params(defaults) == JobSettings()
    assert limits_from(defaults) == Limits()


# ---------------------------------------------------------------- fuzz through the live service

def test_fuzz_live_service(node_processes, client):
    """Random requests (valid ones with 0-2 fields replaced by anything) through the service: each
    answered, rejections name the field, and the node's verdict equals the in-process validator's."""
    from spacecraft_gnc.service.transfer_request import RequestError, validate_request
    proc = start_node(node_processes, f"solver:={SUPPORT}:instant_solver")
    client.wait_ready()
    from support.transfer_requests import REQUESTS     # mostly valid, 0-2 fields replaced by anything
    counts = {"sent": 0, "accepted": 0}

    @settings(max_examples=40, deadline=None, database=None,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
    @given(REQUESTS)
    def check(fields):
        try:
            expected = validate_request(fields)
        except RequestError as exc:
            expected = exc
        resp = client.call(make_request(**fields), timeout=30)
        counts["sent"] += 1
        if isinstance(expected, RequestError):
            assert not resp.success and resp.message.startswith(expected.field + ": ")
            assert resp.message == str(expected), (fields, resp.message)
        else:
            counts["accepted"] += 1
            assert resp.success, resp.message
    check()
    assert proc.alive() and "Traceback" not in proc.log_text()
    assert counts["sent"] >= 40 and 0 < counts["accepted"] < counts["sent"]


# ---------------------------------------------------------------- the CLI client

def test_gnc_transfer_call_json(node_processes, domain_id):
    start_node(node_processes)
    cmd = [str(Path(sys.executable).parent / "gnc"), "transfer-call", "--radius", "1.525", "--thrust", "0.1405",
           "--mdot", "-0.07488", "--samples", "5", "--timeout", "60", "--json"]
    out = subprocess.run(cmd, env=ros_environment(domain_id), capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr + out.stdout
    result = json.loads(out.stdout.strip().splitlines()[-1])
    assert result["success"] and result["converged"]
    assert result["tf"] == pytest.approx(3.31926, abs=5e-5)
    assert result["costates"]["lambda_u"] == pytest.approx(0.4949228, abs=2e-7)
    assert result["costates"]["lambda_v"] == pytest.approx(1.0785465, abs=2e-7)
    assert len(result["trajectory"]["time"]) == 5 and result["formulation"]
    # degrees are converted: 200 deg is out of [0, pi] rad -> the node's message, exit code 1
    bad = subprocess.run(cmd[:-1] + ["--inclination", "200", "--json"], env=ros_environment(domain_id),
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 1
    verdict = json.loads(bad.stdout.strip().splitlines()[-1])
    assert not verdict["success"] and verdict["message"].startswith("inclination:")
    assert "3.49" in verdict["message"]          # 200 deg = 3.4907 rad


def test_gnc_transfer_call_names_the_namespace_it_is_served_in(node_processes, domain_id):
    """A node under /sat1 and a call without --namespace: the call warns once that the service runs under
    /sat1, ends with exit code 2 and the same hint; with --namespace /sat1 it is answered."""
    start_node(node_processes, extra_ros_args=["-r", "__ns:=/sat1"])
    gnc = str(Path(sys.executable).parent / "gnc")
    call = [gnc, "transfer-call", "--radius", "1.525", "--thrust", "0.1405", "--mdot", "-0.07488"]
    env = ros_environment(domain_id)
    wait_for(lambda: subprocess.run(call + ["--namespace", "/sat1", "--timeout", "60"], env=env,
                                    capture_output=True, timeout=120).returncode == 0, 120, what="/sat1 answers")
    missed = subprocess.run(call + ["--timeout", "4"], env=env, capture_output=True, text=True, timeout=60)
    assert missed.returncode == 2, missed.stderr
    hints = [line for line in missed.stderr.splitlines() if "served under /sat1" in line]
    assert len(hints) == 2 and "[WARN]" in hints[0] and "[ERROR]" in hints[1], missed.stderr
    assert "/gnc/solve_transfer not available after 4 s" in hints[1] and "--namespace /sat1" in hints[1]
    assert "Traceback" not in missed.stderr


def test_solve_timeout_fails_the_request_and_service_goes_on(node_processes, client):
    proc = start_node(node_processes, f"solver:={SUPPORT}:sleepy_solver", "solve_timeout:=0.6", "workers:=2")
    client.wait_ready()
    stuck, quick = client.call_many([make_request(final_radius=25.0, thrust=0.1),      # sleeps 2.5 s
                                     make_request(final_radius=1.5, thrust=0.1)])[0]
    assert not stuck.success and "timed out" in stuck.message and "solve_timeout" in stuck.message
    assert quick.success
    # not cached: a timed-out solve is not a result
    again = client.call(make_request(final_radius=25.0, thrust=0.1))
    assert not again.success and "timed out" in again.message
    assert proc.alive()


def test_busy_beyond_max_pending(node_processes, client):
    """max_pending bounds the queue: the excess is answered at once with 'busy', nothing waits unboundedly."""
    proc = start_node(node_processes, f"solver:={SUPPORT}:sleepy_solver", "max_pending:=2", "workers:=1")
    client.wait_ready()
    requests = [make_request(final_radius=3.0 + k, thrust=0.1) for k in range(5)]          # 0.3-0.7 s each
    responses, _ = client.call_many(requests, timeout=60)
    busy = [r for r in responses if not r.success]
    assert len(busy) == 3 and all(r.message.startswith("busy:") for r in busy)
    assert sum(r.success for r in responses) == 2
    assert client.call(requests[4]).success          # once the queue drains, it is solved
    assert proc.alive()
