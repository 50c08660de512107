"""The transfer service's jobs without ROS (spacecraft_gnc.service).

An asyncio loop stands in for the node's executor (its futures are awaited, ``wake`` schedules
``on_finished`` in the loop's thread), a hand-run executor for the pool (with ``kill``, like the process
pool, or without, like the thread pool) and a hand clock, so sharing, the queue, the cache, deadlines,
cancellation and worker deaths are driven step by step; one test runs the real core on a thread pool, and
the last ones the real process pool (ProcessWorkers) with hanging and dying solves.
Requests are SolveTransfer fields in canonical units (mu = 1, r0 = 1 DU, m0 = 1), radians.
"""
from __future__ import annotations

import asyncio
import concurrent.futures as cf
import functools
import os
import re
import signal
import time
from concurrent.futures.process import BrokenProcessPool

import pytest

from spacecraft_gnc.service.transfer_request import solve_request, validate_request
from spacecraft_gnc.service.process_pool import ProcessWorkers, WorkerDied, WorkerKilled
from spacecraft_gnc.service.responses import describe_request, fill_or_fail, fill_response
from spacecraft_gnc.service.transfer_jobs import HEALTH_KEYS, JobSettings, LRUCache, TransferJobs
from spacecraft_gnc.service.workers import outcome_from_future

INSTANT = "support.transfer_client:instant_solver"        # tf = final_radius, at once
CRASHING = "support.transfer_client:crashing_solver"      # thrust > 1: a bug; (0.5, 1]: a ValueError
BRYSON_HO = dict(final_radius=1.525, thrust=0.1405, mass_flow_rate=-0.07488)
LOG_LINE = re.compile(r"^request #\d+ .* \[(\w+)\] [\d.]+ ms$")     # what the e2e tests parse


class HandPool(cf.Executor):
    """A pool the test runs by hand: ``submit`` records the call, ``finish(i)`` runs it (or fails it).
    A call is running from its submission (an idle worker took it), unless ``cold``: then it runs from
    ``start(i)`` (a process pool starting a worker for it)."""

    def __init__(self, cold: bool = False):
        self.calls: list[tuple[cf.Future, object, tuple]] = []
        self.down, self.shutdown_args = False, None
        self.killed: list[int] = []
        self.cold = cold

    def submit(self, fn, *args, **kwargs):
        if self.down:
            raise RuntimeError("cannot schedule new futures after shutdown")
        future = cf.Future()
        if not self.cold:
            future.set_running_or_notify_cancel()
        self.calls.append((future, fn, args))
        return future

    def start(self, i: int) -> None:
        self.calls[i][0].set_running_or_notify_cancel()

    def finish(self, i: int, exc: BaseException | None = None) -> None:
        future, fn, args = self.calls[i]
        if not future.running():
            future.set_running_or_notify_cancel()
        if exc is None:
            try:
                future.set_result(fn(*args))
                return
            except Exception as raised:  # noqa: BLE001 - handed to the future, as a pool would
                exc = raised
        future.set_exception(exc)

    def shutdown(self, wait=True, *, cancel_futures=False):
        self.down, self.shutdown_args = True, (wait, cancel_futures)
        for future, _, _ in self.calls:
            if cancel_futures:
                future.cancel()

    def radii(self) -> list[float]:
        return [args[1].final_radius for _, _, args in self.calls]


class KillablePool(HandPool):
    """A hand pool with ProcessWorkers' ``kill``: the call's future fails with WorkerKilled at once."""
    replaces_workers = True

    def kill(self, future) -> bool:
        if future.done():
            return False
        self.killed.append(next(i for i, call in enumerate(self.calls) if call[0] is future))
        if not future.running():
            future.set_running_or_notify_cancel()
        future.set_exception(WorkerKilled("killed by the test"))
        return True


class Harness:
    """TransferJobs on an asyncio loop with hand pools and a hand clock."""

    def __init__(self, solver=INSTANT, executor=None, killable=False, cold=False, **settings):
        self.loop = asyncio.new_event_loop()
        self.pool_class = functools.partial(KillablePool if killable else HandPool, cold=cold)
        self.pools: list[HandPool] = []
        self.now = 0.0
        self.warnings: list[str] = []
        self.jobs = TransferJobs(JobSettings(solver=solver, **settings), new_future=self.loop.create_future,
                                 wake=lambda: self.loop.call_soon_threadsafe(self.jobs.on_finished),
                                 executor=executor or (lambda: self._new_pool()), clock=lambda: self.now,
                                 warn=self.warnings.append)

    def _new_pool(self) -> HandPool:
        self.pools.append(self.pool_class())
        return self.pools[-1]

    @property
    def pool(self) -> HandPool:
        return self.pools[-1]

    def send(self, ticket=None, **fields) -> asyncio.Task:
        task = self.loop.create_task(self.jobs.answer({**fields}, ticket))
        self.settle()
        return task

    def settle(self) -> None:
        for _ in range(6):
            self.loop.run_until_complete(asyncio.sleep(0))

    def finish(self, i: int, exc: BaseException | None = None) -> None:
        self.pool.finish(i, exc)
        self.settle()

    def at(self, now: float) -> None:
        """Move the clock and run the node's timer (check_timeouts)."""
        self.now = now
        self.jobs.check_timeouts()
        self.settle()

    def close(self):
        self.loop.close()


@pytest.fixture
def harness():
    made = []

    def make(**kw):
        made.append(Harness(**kw))
        return made[-1]
    yield make
    for h in made:
        h.close()


def test_identical_requests_share_one_solve_then_the_cache_answers(harness):
    h = harness(cache_size=4)
    req = dict(final_radius=5.0, thrust=0.2, mass_flow_rate=-0.01, trajectory_samples=3)
    first = [h.send(**req) for _ in range(3)]
    assert h.pool.radii() == [5.0] and not any(t.done() for t in first)     # one solve for three
    h.finish(0)
    answers = [t.result() for t in first]
    assert sorted(a.origin for a in answers) == ["shared", "shared", "solved"]
    assert all(a.outcome["success"] and a.outcome == answers[0].outcome for a in answers)
    assert all(LOG_LINE.match(a.log_line) for a in answers)
    # the same problem spelt differently (formulation "optimal", max_iterations 0 = default) is a hit
    again = h.send(**req, formulation="optimal", max_iterations=0)
    assert again.result().origin == "cache" and again.result().outcome == answers[0].outcome
    assert len(h.pool.calls) == 1
    # LRU eviction: 4 more distinct requests push the first one out
    for k in range(4):
        h.send(final_radius=1.1 + 0.1 * k, thrust=0.2, mass_flow_rate=0.0)
        h.finish(len(h.pool.calls) - 1)
    evicted = h.send(**req)
    assert not evicted.done() and h.pool.radii()[-1] == 5.0
    h.finish(len(h.pool.calls) - 1)
    assert evicted.result().origin == "solved"
    assert h.jobs.stats["shared"] == 2 and h.jobs.stats["cache_hits"] == 1 and h.jobs.stats["solved"] == 6


def test_at_most_workers_solves_submitted_in_arrival_order(harness):
    h = harness(workers=2)
    tasks = [h.send(final_radius=r, thrust=0.1) for r in (2.0, 3.0, 4.0, 5.0)]
    assert h.pool.radii() == [2.0, 3.0]                  # two submitted, two queued
    h.finish(1)
    assert tasks[1].done() and not tasks[0].done()       # a short solve does not wait for a long one
    assert h.pool.radii() == [2.0, 3.0, 4.0]             # the freed worker takes the next in line
    h.finish(0)
    h.finish(2)
    h.finish(3)
    assert [t.result().outcome["time_of_flight"] for t in tasks] == [2.0, 3.0, 4.0, 5.0]


def test_busy_beyond_max_pending(harness):
    h = harness(max_pending=2, workers=1)
    tasks = [h.send(final_radius=3.0 + k, thrust=0.1) for k in range(5)]
    busy = [t.result() for t in tasks if t.done()]
    assert len(busy) == 3 and all(a.origin == "busy" and a.outcome["message"].startswith("busy:") for a in busy)
    h.finish(0)
    h.finish(1)
    assert sum(t.result().outcome["success"] for t in tasks) == 2
    retry = h.send(final_radius=7.0, thrust=0.1)         # once the queue drains, it is solved
    h.finish(2)
    assert retry.result().origin == "solved" and retry.result().outcome["success"]


def test_a_solve_past_its_timeout_is_killed_and_the_queue_moves_on(harness):
    """Process pool (kill): the stuck solve's requests fail, its worker is killed and replaced, and the
    queued request starts at once on the freed worker; a timeout is not cached."""
    h = harness(solve_timeout=0.6, workers=1, killable=True)
    stuck, quick = h.send(final_radius=25.0, thrust=0.1), h.send(final_radius=1.5, thrust=0.1)
    h.at(0.5)
    assert not stuck.done() and h.pool.radii() == [25.0]
    h.at(1.0)
    message = stuck.result().outcome["message"]
    assert stuck.result().origin == "timeout" and not stuck.result().outcome["success"]
    assert "timed out after 0.6 s" in message and "solve_timeout" in message and "killed and replaced" in message
    assert h.pool.killed == [0] and h.pool.radii() == [25.0, 1.5]        # the queue moved on at once
    h.finish(1)
    assert quick.result().outcome["success"]
    again = h.send(final_radius=25.0, thrust=0.1)
    assert not again.done() and len(h.pool.calls) == 3                   # not cached: solved anew
    assert h.jobs.stats["timeouts"] == 1 and h.jobs.stats["workers_replaced"] == 1
    assert h.jobs.health_values()["workers_replaced"] == 1


def test_a_solve_times_out_counted_from_when_its_worker_runs_it(harness):
    """A process pool starting a worker for a call (a cold fork server: seconds on a loaded machine): the
    solve's time counts from when the worker takes it, not from the submission."""
    h = harness(solve_timeout=0.6, workers=1, killable=True, cold=True)
    slow = h.send(final_radius=25.0, thrust=0.1)
    h.at(2.0)                                        # the worker is still starting: no timeout yet
    assert not slow.done()
    h.pool.start(0)
    h.at(2.0)                                        # the node's timer sees it running
    h.at(2.5)
    assert not slow.done()
    h.at(2.7)
    assert slow.result().origin == "timeout" and "timed out after 0.6 s" in slow.result().outcome["message"]


def test_a_stamped_start_counts_from_the_stamp_not_from_the_owners_next_look(harness):
    """A pool that stamps when the call reached its worker (ProcessWorkers' started_at): the solve's time
    counts from that stamp, so a request queued after it never times out waiting ahead of the solve's own
    timeout (CI: the owner's 0.1-s timer saw the start after the next request had arrived)."""
    h = harness(solve_timeout=1.0, workers=1, killable=True, cold=True)
    stuck = h.send(final_radius=25.0, thrust=0.1)
    h.pool.start(0)
    h.pool.calls[0][0].started_at = time.monotonic() - 0.3     # it reached its worker 0.3 s ago
    queued = h.send(final_radius=1.5, thrust=0.1)             # arrives after that start
    h.at(0.1)                                                 # the owner's first look
    assert not stuck.done() and not queued.done()
    h.at(0.85)                                                # 1.15 s after the stamp
    assert stuck.result().origin == "timeout" and h.pool.radii() == [25.0, 1.5]
    assert not queued.done()                                  # it got the freed worker instead
    h.finish(1)
    assert queued.result().outcome["success"]


def test_process_workers_stamp_when_a_call_reaches_its_worker():
    pool = ProcessWorkers(1)
    try:
        before = time.monotonic()
        future = pool.submit(pow, 2, 5)
        assert future.result(20) == 32
        assert before <= future.started_at <= time.monotonic()
    finally:
        pool.shutdown(wait=True)


def test_on_a_thread_pool_a_timed_out_solve_holds_its_worker(harness):
    """Thread pool (no kill): the request fails, the thread runs on and keeps its worker (health says
    so), the queued request times out waiting, and the late result is dropped, not cached."""
    h = harness(solve_timeout=0.6, workers=1)
    stuck, queued = h.send(final_radius=25.0, thrust=0.1), h.send(final_radius=1.5, thrust=0.1)
    h.at(0.7)
    assert "a thread cannot be killed" in stuck.result().outcome["message"]
    assert h.jobs.condition() == ("warn", "all 1 workers busy (1 abandoned after a timeout)")
    assert queued.result().origin == "timeout"
    assert "waiting for a free worker" in queued.result().outcome["message"]
    assert h.pool.radii() == [25.0]
    h.finish(0)                                        # the thread returns at last: its worker is free
    assert h.jobs.running == set() and len(h.jobs.cache) == 0 and h.jobs.condition() == ("ok", "")


def test_queued_requests_time_out_counted_from_their_arrival(harness):
    """workers = 1, solve_timeout = 1: A hangs, B and C queue. A is killed at 1.0, B starts; C, which
    arrived at 0.4, has waited 1.1 s at 1.5 and is answered; B (started at 1.1) is still allowed to run."""
    h = harness(solve_timeout=1.0, workers=1, killable=True)
    a = h.send(final_radius=2.0, thrust=0.1)
    h.now = 0.2
    b = h.send(final_radius=3.0, thrust=0.1)
    h.now = 0.4
    c = h.send(final_radius=4.0, thrust=0.1)
    h.at(1.1)
    assert a.result().origin == "timeout" and h.pool.radii() == [2.0, 3.0] and not c.done()
    h.at(1.5)
    assert c.result().origin == "timeout" and "waiting for a free worker" in c.result().outcome["message"]
    assert not b.done() and h.jobs.health_values()["queued"] == 0
    h.finish(1)
    assert b.result().outcome["success"] and h.pool.radii() == [2.0, 3.0]     # C was never submitted
    assert h.jobs.stats["timeouts"] == 2


def test_a_live_solve_timeout_applies_to_new_requests(harness):
    h = harness(solve_timeout=0.6, workers=2, killable=True)
    old = h.send(final_radius=2.0, thrust=0.1)
    h.jobs.set_solve_timeout(5.0)
    new = h.send(final_radius=3.0, thrust=0.1)
    h.at(1.0)
    assert old.result().origin == "timeout" and not new.done()
    h.at(5.5)
    assert "timed out after 5 s" in new.result().outcome["message"]


def test_cancelled_requests_stop_their_solve_only_when_nobody_else_awaits_it(harness):
    h = harness(workers=1, killable=True)
    alone, shared_1, shared_2 = object(), object(), object()
    first = h.send(ticket=alone, final_radius=2.0, thrust=0.1)
    queued = [h.send(ticket=t, final_radius=3.0, thrust=0.1) for t in (shared_1, shared_2)]
    assert h.jobs.cancel(alone, "the client went away")
    h.settle()
    assert first.result().origin == "cancelled" and first.result().outcome["message"].startswith("cancelled:")
    assert h.pool.killed == [0] and h.pool.radii() == [2.0, 3.0]     # killed; the next solve started
    assert h.jobs.cancel(shared_1, "the client went away")
    h.settle()
    assert queued[0].result().origin == "cancelled" and h.pool.killed == [0]      # the other still waits
    h.finish(1)
    assert queued[1].result().outcome["success"] and queued[1].result().origin == "shared"
    assert not h.jobs.cancel(shared_2, "too late") and h.jobs.stats["cancelled"] == 2
    # a queued solve nobody awaits any more is dropped without ever being submitted
    h.send(final_radius=5.0, thrust=0.1)
    dropped = object()
    h.send(ticket=dropped, final_radius=6.0, thrust=0.1)
    h.jobs.cancel(dropped, "gone")
    h.finish(2)
    assert h.pool.radii() == [2.0, 3.0, 5.0] and h.jobs.health_values()["queued"] == 0


def test_health_figures_and_levels(harness):
    h = harness(workers=1, cache_size=4)
    assert h.jobs.condition() == ("ok", "")
    running = h.send(final_radius=2.0, thrust=0.1)
    h.send(final_radius=2.0, thrust=0.1)                         # shares the running solve
    h.send(final_radius=3.0, thrust=0.1)                         # queued
    values = h.jobs.health_values()
    assert list(values)[:len(HEALTH_KEYS)] == list(HEALTH_KEYS)
    assert (values["pending"], values["running"], values["queued"], values["cache_misses"]) == (3, 1, 1, 3)
    assert h.jobs.condition() == ("warn", "all 1 workers busy")
    h.finish(0)
    h.finish(1)
    assert running.result().outcome["success"]
    h.send(final_radius=2.0, thrust=0.1)
    h.jobs.refuse({}, "inactive")
    values = h.jobs.health_values()
    assert (values["cache_hits"], values["answered"], values["refused"], values["pending"]) == (1, 5, 1, 0)
    # the pool cannot be rebuilt: every start fails -> error, and requests are answered with why
    h.pool.down = True
    h._new_pool = lambda: (_ for _ in ()).throw(OSError("no fork server"))
    failed = h.send(final_radius=9.0, thrust=0.1)
    assert "could not start the solve" in failed.result().outcome["message"]
    assert h.jobs.condition()[0] == "error" and "no fork server" in h.jobs.condition()[1]


def test_solver_errors_are_answers_and_only_input_errors_are_cached(harness):
    h = harness(solver=CRASHING)
    bug, rejected, fine = (h.send(final_radius=2.0, thrust=t) for t in (2.0, 0.7, 0.1))
    for i in range(3):
        h.finish(i)
    assert not bug.result().outcome["success"] and "solver error: RuntimeError" in bug.result().outcome["message"]
    assert rejected.result().outcome["message"].startswith("thrust:")
    assert fine.result().outcome["success"]
    assert h.send(final_radius=2.0, thrust=0.7).result().origin == "cache"     # deterministic: cached
    again = h.send(final_radius=2.0, thrust=2.0)
    assert not again.done() and len(h.pool.calls) == 4                         # a bug is retried


def test_a_dead_worker_fails_its_request_and_the_pool_is_rebuilt(harness):
    h = harness()
    died = h.send(final_radius=4.0, thrust=0.1)
    h.finish(0, BrokenProcessPool("gone"))
    assert not died.result().outcome["success"] and "died" in died.result().outcome["message"]
    assert len(h.pools) == 2 and h.pools[0].down and "worker process died" in h.warnings[0]
    after = h.send(final_radius=2.0, thrust=0.1)
    h.finish(0)
    assert after.result().outcome["success"]


def test_a_pool_that_refuses_work_is_replaced(harness):
    h = harness()
    h.pool.down = True
    task = h.send(final_radius=2.0, thrust=0.1)
    assert len(h.pools) == 2 and h.pool.radii() == [2.0] and "submit failed" in h.warnings[0]
    h.finish(0)
    assert task.result().outcome["success"]


def test_invalid_and_broken_requests_are_answered_without_a_solve(harness):
    h = harness()
    bad = h.send(final_radius=1.0, thrust=0.1).result()
    assert bad.origin == "invalid" and bad.outcome["message"].startswith("final_radius:")
    odd = h.loop.run_until_complete(h.jobs.answer(object()))      # no fields at all
    assert odd.origin == "error" and odd.outcome["message"].startswith("internal error: AttributeError")
    assert h.pool.calls == [] and h.jobs.stats["invalid"] == 1 and h.jobs.stats["errors"] == 1
    assert h.jobs.stats["answered"] == 2 and LOG_LINE.match(bad.log_line)


def test_close_fails_what_is_awaited_and_cancels_the_queue(harness):
    h = harness(workers=1)
    running, queued = h.send(final_radius=2.0, thrust=0.1), h.send(final_radius=3.0, thrust=0.1)
    h.jobs.close()
    h.settle()
    for task in (running, queued):
        assert task.result().outcome == {"success": False, "message": "node shutting down"}
    assert h.pool.shutdown_args == (False, True) and len(h.pool.calls) == 1      # queued work cancelled
    assert h.jobs.summary().startswith("2 requests, 2 answered, 0 invalid, 2 solved")


def test_real_core_on_a_thread_pool_matches_the_core(harness):
    """Bryson-Ho (Table 2) through the jobs on two threads equals the core called directly, to the bit."""
    h = harness(solver="spacecraft_gnc.service.transfer_request:solve_request",
                executor=lambda: cf.ThreadPoolExecutor(max_workers=2))
    try:
        answer = h.loop.run_until_complete(asyncio.wait_for(h.jobs.answer({**BRYSON_HO, "trajectory_samples": 41}),
                                                            120))
    finally:
        h.jobs.close()
    direct = solve_request(validate_request({**BRYSON_HO, "trajectory_samples": 41}))
    assert answer.origin == "solved" and answer.outcome == direct
    assert answer.outcome["time_of_flight"] == pytest.approx(3.31926, abs=5e-5)


# ---------------------------------------------------------------- the pieces

def test_lru_cache():
    cache = LRUCache(2)
    cache.put("a", 1)
    cache.put("b", 2)
    assert cache.get("a") == 1          # a is now most recent
    cache.put("c", 3)                   # evicts b
    assert cache.get("b") is None and cache.get("a") == 1 and cache.get("c") == 3 and len(cache) == 2
    off = LRUCache(0)
    off.put("a", 1)
    assert off.get("a") is None and len(off) == 0


def test_outcome_from_future():
    def done(result=None, exc=None):
        f = cf.Future()
        f.set_exception(exc) if exc else f.set_result(result)
        return f
    ok, cacheable = outcome_from_future(done({"success": True, "message": "m"}))
    assert ok["success"] and cacheable
    bad, cacheable = outcome_from_future(done(exc=ValueError("thrust: nope")))
    assert bad == {"success": False, "message": "thrust: nope"} and cacheable
    bug, cacheable = outcome_from_future(done(exc=ZeroDivisionError("x")))
    assert not bug["success"] and "ZeroDivisionError" in bug["message"] and not cacheable
    died, cacheable = outcome_from_future(done(exc=BrokenProcessPool("gone")))
    assert "died" in died["message"] and not cacheable
    odd, _ = outcome_from_future(done(42))
    assert not odd["success"]


def test_fill_response_and_descriptions():
    import numpy as np
    from spacecraft_gnc_msgs.srv import SolveTransfer
    resp = fill_response(SolveTransfer.Response(), {
        "success": np.bool_(True), "message": "ok", "time_of_flight": np.float64(3.3),
        "costate_names": ("lambda_u", "lambda_v"), "initial_costates": np.array([0.49, 1.07]),
        "iterations": np.int64(7), "region": "elliptic", "formulation": "optimal",
        "state_names": ["r", "u", "v"], "trajectory_time": np.linspace(0, 1, 2),
        "trajectory_states": np.zeros((2, 3)).ravel(), "ignored": 1})
    assert resp.success and resp.iterations == 7 and list(resp.costate_names) == ["lambda_u", "lambda_v"]
    assert list(resp.initial_costates) == [0.49, 1.07] and len(resp.trajectory_states) == 6
    assert "R=1.525" in describe_request({**BRYSON_HO, "formulation": "x" * 100})
    broken = fill_or_fail(SolveTransfer.Response(), {"success": True, "iterations": "many"})
    assert not broken.success and broken.message.startswith("internal error filling the response")
    # the node's parameter table: test/e2e/test_transfer_node.py::test_parameter_table_matches_the_jobs


# ---------------------------------------------------------------- the real process pool

def _gone(pid: int, timeout: float = 5.0) -> bool:
    from support.transfer_client import process_alive
    deadline = time.monotonic() + timeout
    while process_alive(pid):
        if time.monotonic() > deadline:
            return False
        time.sleep(0.02)
    return True


def test_process_workers_kill_one_solve_and_replace_its_worker():
    """A call hung in a SIGTERM-ignoring sleep is stopped by kill(): its process is gone, the other worker's
    call goes on, the next call gets a fresh worker; shutdown leaves no process."""
    from support.transfer_client import hang
    pool = ProcessWorkers(2)
    try:
        stuck, other = pool.submit(hang, 60.0), pool.submit(hang, 0.5)
        deadline = time.monotonic() + 20
        while len(pool.pids()) < 2 and time.monotonic() < deadline:
            time.sleep(0.02)
        first_pids = pool.pids()
        time.sleep(0.2)
        assert pool.kill(stuck) and not pool.kill(stuck)
        with pytest.raises(WorkerKilled):
            stuck.result(1)
        assert other.result(10) is None                       # the other solve was not disturbed
        from support.transfer_client import process_alive
        deadline = time.monotonic() + 5
        while all(process_alive(pid) for pid in first_pids) and time.monotonic() < deadline:
            time.sleep(0.02)
        assert [process_alive(pid) for pid in first_pids].count(False) == 1     # exactly the stuck one
        assert pool.submit(pow, 2, 10).result(10) == 1024     # a replacement worker
        assert len(pool.pids()) <= 2 and pool.replaced == 1
    finally:
        pids = pool.pids()
        pool.shutdown(wait=True)
    assert all(_gone(pid) for pid in pids) and pool.pids() == []


def test_process_workers_a_dying_worker_fails_its_call_and_is_replaced():
    from support.transfer_client import exit_now
    pool = ProcessWorkers(1)
    try:
        with pytest.raises(WorkerDied, match="exited with code 3"):
            pool.submit(exit_now, 3).result(20)
        assert outcome_from_future(pool.submit(exit_now, 4))[0]["message"].startswith("solver worker process died")
        assert pool.submit(pow, 3, 3).result(20) == 27
        queued = [pool.submit(pow, 2, k) for k in range(5)]   # beyond max_workers: a FIFO backlog
        assert [f.result(20) for f in queued] == [1, 2, 4, 8, 16]
    finally:
        pool.shutdown(wait=True)
    with pytest.raises(RuntimeError):
        pool.submit(pow, 1, 1)
