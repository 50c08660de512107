"""The transfer service's jobs, ROS-free: validation, an LRU cache, one solve shared by identical requests
in flight, a FIFO queue in front of a worker pool with at most ``workers`` solves submitted, timeouts, a
bound on pending solves, and the log line of each answer.

Requests are SolveTransfer fields (canonical units: mu = 1, r0 = 1 DU, m0 = 1, TU = sqrt(r0^3/mu); angles
in radians), validated by :func:`orbit_transfer.request.validate_request`; outcomes are response-field
dicts (:mod:`.responses`).

Threading: every method except the pool's done callback runs in one thread, the owner's (the node's
executor thread), so the state needs no locks. :meth:`TransferJobs.answer` is a coroutine that awaits its
solve on a future made by ``new_future`` (``rclpy.task.Future`` in the node; an asyncio future in the
tests) without holding a thread. A pool thread only queues the finished job and calls ``wake()``, which
must make the owner call :meth:`TransferJobs.on_finished` (the node triggers a guard condition); the owner
also calls :meth:`TransferJobs.check_timeouts` now and then (the node's timer).
"""
from __future__ import annotations

import collections
import concurrent.futures as cf
import itertools
import multiprocessing
import queue
import sys
import time
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from typing import Callable, Mapping

from orbit_transfer.request import Limits, RequestError, ServiceRequest, validate_request

from .responses import describe_outcome, describe_request, failure, request_fields
from .workers import DEFAULT_SOLVER, died, load_solver, make_pool, outcome_from_future, run_solver


@dataclass(frozen=True)
class JobSettings:
    """How solves run (the node's parameters of the same names)."""
    workers: int = 2                  # solves submitted to the pool at a time
    pool: str = "process"             # process | thread (see workers.make_pool)
    cache_size: int = 128             # outcomes kept (0 = no cache)
    max_pending: int = 1000           # solves queued or running before new ones are answered busy
    solve_timeout: float = 120.0      # s a started solve may take
    solver: str = DEFAULT_SOLVER      # module:function

    @classmethod
    def from_params(cls, params: Mapping) -> "JobSettings":
        return cls(**{name: params[name] for name in cls.__dataclass_fields__})


class LRUCache:
    def __init__(self, capacity: int):
        self.capacity = int(capacity)
        self._data: collections.OrderedDict = collections.OrderedDict()

    def get(self, key):
        if key not in self._data:
            return None
        self._data.move_to_end(key)
        return self._data[key]

    def put(self, key, value) -> None:
        if self.capacity <= 0:
            return
        self._data[key] = value
        self._data.move_to_end(key)
        while len(self._data) > self.capacity:
            self._data.popitem(last=False)

    def __len__(self) -> int:
        return len(self._data)


@dataclass(eq=False)
class Job:
    """One solve: queued, then submitted to the pool; every request with the same key awaits ``future``."""
    request: ServiceRequest
    future: object                       # made by new_future, resolved in the owner's thread
    started: float | None = None
    waiters: int = 1
    pool_future: cf.Future | None = field(default=None, repr=False)


@dataclass
class Answer:
    outcome: dict                        # the response fields
    origin: str                          # solved | cache | shared | invalid | busy | error
    log_line: str


def _stderr_warning(text: str) -> None:
    print(f"transfer jobs: {text}", file=sys.stderr)


class TransferJobs:
    """Answers SolveTransfer requests (see module doc). ``executor``: makes the pool (default
    :func:`workers.make_pool` of the settings); ``clock``: seconds, monotonic; ``warn``: a log function."""

    def __init__(self, settings: JobSettings = JobSettings(), limits: Limits = Limits(), *,
                 new_future: Callable, wake: Callable[[], None], executor: Callable[[], cf.Executor] | None = None,
                 clock: Callable[[], float] = time.monotonic, warn: Callable[[str], None] = _stderr_warning):
        self.settings, self.limits = settings, limits
        self._new_future, self._wake, self._clock, self._warn = new_future, wake, clock, warn
        self._executor = executor or (lambda: make_pool(settings.pool, settings.workers))
        load_solver(settings.solver)  # fail at start-up, not on the first request
        self.cache = LRUCache(settings.cache_size)
        self.pool = self._executor()
        self.jobs: dict[ServiceRequest, Job] = {}
        self.waiting: collections.deque[Job] = collections.deque()
        self.running: set[Job] = set()
        self.finished: queue.SimpleQueue = queue.SimpleQueue()
        self.ids = itertools.count(1)
        self.stats = collections.Counter()
        self._closing = False

    # -- one request (a coroutine: it awaits its solve without holding a thread)
    async def answer(self, request) -> Answer:
        """Validate, then answer from the cache, a shared solve or a new one; never raises."""
        rid, t0 = next(self.ids), self._clock()
        fields, origin = {}, "invalid"
        try:
            fields = dict(request) if isinstance(request, Mapping) else request_fields(request)
            self.stats["requests"] += 1
            try:
                validated = validate_request(fields, self.limits)
            except RequestError as exc:
                outcome = failure(str(exc))
                self.stats["invalid"] += 1
            else:
                outcome, origin = await self.solution(validated)
        except Exception as exc:  # noqa: BLE001 - never let a request take the service down
            outcome, origin = failure(f"internal error: {type(exc).__name__}: {exc}"), "error"
            self.stats["errors"] += 1
        self.stats["answered"] += 1
        line = (f"request #{rid} {describe_request(fields)} -> {describe_outcome(outcome)} "
                f"[{origin}] {1e3 * (self._clock() - t0):.1f} ms")
        return Answer(outcome, origin, line)

    async def solution(self, req: ServiceRequest) -> tuple[dict, str]:
        """(outcome, origin) of a validated request."""
        cached = self.cache.get(req)
        if cached is not None:
            self.stats["cache_hits"] += 1
            return cached, "cache"
        job = self.jobs.get(req)
        if job is not None:
            job.waiters += 1
            self.stats["shared"] += 1
            outcome, _ = await job.future
            return outcome, "shared"
        if len(self.jobs) >= self.settings.max_pending:
            self.stats["busy"] += 1
            return failure(f"busy: {len(self.jobs)} solves pending (max_pending); retry later"), "busy"
        job = Job(req, self._new_future())
        self.jobs[req] = job
        self.waiting.append(job)
        try:
            self.pump()
        except Exception as exc:  # noqa: BLE001 - whoever shares this job must still be answered
            self._resolve(job, failure(f"internal error starting the solve: {exc}"), False)
            self.stats["errors"] += 1
        outcome, cacheable = await job.future
        self.stats["solved"] += 1
        if cacheable:
            self.cache.put(req, outcome)
        return outcome, "solved"

    # -- the pool (owner's thread, except _hand_over)
    def pump(self) -> None:
        """Submit queued jobs while fewer than ``workers`` are running."""
        while self.waiting and len(self.running) < self.settings.workers and not self._closing:
            job = self.waiting.popleft()
            if job.future.done():
                continue
            try:
                job.pool_future = self._submit(job.request)
            except Exception as exc:  # noqa: BLE001
                self._resolve(job, failure(f"could not start the solve: {exc}"), False)
                continue
            job.started = self._clock()
            self.running.add(job)
            job.pool_future.add_done_callback(lambda f, job=job: self._hand_over(job))

    def _submit(self, request: ServiceRequest) -> cf.Future:
        try:
            return self.pool.submit(run_solver, self.settings.solver, request)
        except (BrokenProcessPool, RuntimeError) as exc:
            self.restart_pool(f"submit failed: {exc}")
            return self.pool.submit(run_solver, self.settings.solver, request)

    def _hand_over(self, job: Job) -> None:
        """Pool thread: pass the finished job to the owner's thread and wake it."""
        self.finished.put(job)
        try:
            self._wake()
        except Exception:  # noqa: BLE001 - the owner is being destroyed
            pass

    def on_finished(self) -> None:
        """Owner's thread, after ``wake``: resolve the finished jobs, start the next queued ones."""
        broken = False
        while True:
            try:
                job = self.finished.get_nowait()
            except queue.Empty:
                break
            self.running.discard(job)
            outcome, cacheable = outcome_from_future(job.pool_future)
            broken |= died(job.pool_future)
            self._resolve(job, outcome, cacheable)
        if broken:
            self.restart_pool("a worker process died")
        self.pump()

    def _resolve(self, job: Job, outcome: dict, cacheable: bool) -> None:
        if not job.future.done():
            job.future.set_result((outcome, cacheable))
        if self.jobs.get(job.request) is job:
            del self.jobs[job.request]

    def check_timeouts(self) -> None:
        """Fail the requests of solves running longer than ``solve_timeout`` (their worker stays busy until
        the solve ends; the outcome is not cached)."""
        limit, now = self.settings.solve_timeout, self._clock()
        for job in list(self.running):
            if job.started is not None and now - job.started > limit and not job.future.done():
                self.stats["timeouts"] += 1
                self._resolve(job, failure(f"solve timed out after {limit:g} s (parameter solve_timeout)"), False)

    def restart_pool(self, why: str) -> None:
        self._warn(f"restarting the solver pool: {why}")
        try:
            self.pool.shutdown(wait=False, cancel_futures=True)
        except Exception:  # noqa: BLE001
            pass
        self.pool = self._executor()

    def close(self) -> None:
        """Stop solving: cancel queued work, terminate worker processes, fail what is still awaited."""
        self._closing = True
        for job in list(self.jobs.values()):
            self._resolve(job, failure("node shutting down"), False)
        self.pool.shutdown(wait=False, cancel_futures=True)
        if isinstance(self.pool, cf.ProcessPoolExecutor):
            for child in multiprocessing.active_children():
                child.terminate()
                child.join(2.0)

    def summary(self) -> str:
        s = self.stats
        return (f"{s['requests']} requests, {s['answered']} answered, {s['invalid']} invalid, "
                f"{s['solved']} solved, {s['cache_hits']} cache hits, {s['shared']} shared, "
                f"{s['timeouts']} timeouts, {s['busy']} busy, {s['errors']} internal errors")
