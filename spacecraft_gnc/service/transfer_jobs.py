"""The transfer service's jobs, ROS-free: validation, an LRU cache, one solve shared by identical requests
in flight, a FIFO queue in front of a worker pool with at most ``workers`` solves submitted, deadlines,
cancellation, a bound on pending solves, health figures, and the log line of each answer.

Requests are SolveTransfer fields (canonical units: mu = 1, r0 = 1 DU, m0 = 1, TU = sqrt(r0^3/mu); angles
in radians), validated by :func:`spacecraft_gnc.service.transfer_request.validate_request`; outcomes are response-field
dicts (:mod:`.responses`).

Deadlines (``solve_timeout`` as it is when the request arrives; a live change applies to new requests):

* a request still waiting for a worker ``solve_timeout`` after its arrival is answered "timed out";
* a solve running longer than ``solve_timeout`` fails every request awaiting it and is *stopped*;
* a request whose client went away is cancelled (:meth:`TransferJobs.cancel`); a solve nobody awaits
  any more is stopped.

Stopping a solve: queued, it is dropped; running on a pool with ``kill`` (the process pool,
:class:`.process_pool.ProcessWorkers`), its worker process is SIGKILLed and replaced, so the worker is free
at once; on the thread pool it is *abandoned*: a thread cannot be killed, so it runs on and holds its worker
until the solve returns (what it returns is dropped).

Threading: every method except the pool's done callback runs in one thread, the owner's (the node's
executor thread), so the state needs no locks. :meth:`TransferJobs.answer` is a coroutine that awaits a
future of its own made by ``new_future`` (``rclpy.task.Future`` in the node; an asyncio future in the
tests) without holding a thread. A pool thread only queues the finished job (or an iterate's progress, for
the ``on_progress`` of :meth:`TransferJobs.answer`) and calls ``wake()``, which
must make the owner call :meth:`TransferJobs.on_finished` (the node triggers a guard condition); the owner
also calls :meth:`TransferJobs.check_timeouts` often (the node's timer: its period is the deadlines' slack).
"""
from __future__ import annotations

import collections
import concurrent.futures as cf
import dataclasses
import itertools
import queue
import sys
import time
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from typing import Callable, Mapping

from spacecraft_gnc.service.transfer_request import Limits, RequestError, ServiceRequest, validate_request

from .lru import LRUCache
from .responses import describe_outcome, describe_request, failure, request_fields
from .workers import DEFAULT_SOLVER, died, load_solver, make_pool, outcome_from_future, run_solver_observed

HEALTH_KEYS = ("pending", "running", "queued", "cache_hits", "cache_misses", "timeouts", "workers_replaced",
               "answered", "refused")


@dataclass(frozen=True)
class JobSettings:
    """How solves run (the node's parameters of the same names)."""
    workers: int = 2                  # solves submitted to the pool at a time
    pool: str = "process"             # process | thread (see workers.make_pool)
    cache_size: int = 128             # outcomes kept (0 = no cache)
    max_pending: int = 1000           # solves queued or running before new ones are answered busy
    solve_timeout: float = 120.0      # s a request may wait for a worker, and s a solve may run
    solver: str = DEFAULT_SOLVER      # module:function

    @classmethod
    def from_params(cls, params: Mapping) -> "JobSettings":
        return cls(**{name: params[name] for name in cls.__dataclass_fields__})


@dataclass(eq=False)
class Waiter:
    """One request awaiting a solve; ``future`` gets (outcome, tag): tag None, "timeout" or "cancelled"."""
    future: object
    arrived: float
    timeout: float                       # solve_timeout when it arrived
    ticket: object = None                # the owner's handle for cancel()
    on_progress: Callable | None = None  # gets each Newton iterate of its solve (orbit_transfer.progress)


@dataclass(eq=False)
class Job:
    """One solve: queued, then submitted to the pool; every request with the same key is a waiter."""
    request: ServiceRequest
    timeout: float                       # s it may run (solve_timeout when it was made)
    waiters: list = field(default_factory=list)
    started: float | None = None
    abandoned: bool = False              # stopped but still running (a thread cannot be killed)
    pool_future: cf.Future | None = field(default=None, repr=False)


@dataclass
class Answer:
    outcome: dict                        # the response fields
    origin: str                          # solved | cache | shared | invalid | busy | refused | timeout | cancelled | error
    log_line: str


def _stderr_warning(text: str) -> None:
    print(f"transfer jobs: {text}", file=sys.stderr)


class TransferJobs:
    """Answers SolveTransfer requests (see module doc). ``executor``: makes the pool (default
    :func:`workers.make_pool` of the settings); ``clock``: seconds, monotonic; ``warn``: a log function;
    ``stats``: counters to carry on (a node configured again keeps its totals)."""

    def __init__(self, settings: JobSettings = JobSettings(), limits: Limits = Limits(), *,
                 new_future: Callable, wake: Callable[[], None], executor: Callable[[], cf.Executor] | None = None,
                 clock: Callable[[], float] = time.monotonic, warn: Callable[[str], None] = _stderr_warning,
                 stats: collections.Counter | None = None):
        self.settings, self.limits = settings, limits
        self._new_future, self._wake, self._clock, self._warn = new_future, wake, clock, warn
        self._executor = executor or (lambda: make_pool(settings.pool, settings.workers))
        load_solver(settings.solver)  # fail at start-up, not on the first request
        self.cache = LRUCache(settings.cache_size)
        self.pool = self._executor()
        self.jobs: dict[ServiceRequest, Job] = {}        # solves awaited (queued or running), by request
        self.waiting: collections.deque[Job] = collections.deque()
        self.running: set[Job] = set()                   # submitted (abandoned ones too, until they end)
        self.tickets: dict[object, tuple[Job, Waiter]] = {}
        self.finished: queue.SimpleQueue = queue.SimpleQueue()
        self.progress: queue.SimpleQueue = queue.SimpleQueue()     # (job, Progress) from the pool
        self.ids = itertools.count(1)
        self.stats = stats if stats is not None else collections.Counter()
        self.broken: str | None = None                   # why no solve can start (cleared by the next start)
        self.closed = False

    def set_solve_timeout(self, seconds: float) -> None:
        """A live change: requests arriving from now on use it (the ones in flight keep theirs)."""
        self.settings = dataclasses.replace(self.settings, solve_timeout=float(seconds))

    # -- one request (a coroutine: it awaits its solve without holding a thread)
    async def answer(self, request, ticket=None, on_progress: Callable | None = None) -> Answer:
        """Validate, then answer from the cache, a shared solve or a new one; never raises. ``ticket``:
        any hashable the owner later passes to :meth:`cancel`; ``on_progress``: called in the owner's
        thread with each Newton iterate of the solve from then on (none for a cache hit)."""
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
                outcome, origin = await self.solution(validated, ticket, on_progress)
        except Exception as exc:  # noqa: BLE001 - never let a request take the service down
            outcome, origin = failure(f"internal error: {type(exc).__name__}: {exc}"), "error"
            self.stats["errors"] += 1
        return self._answered(rid, t0, fields, outcome, origin)

    def refuse(self, request, why: str) -> Answer:
        """Answer at once with ``success = false`` (the node is not serving): counted as refused."""
        rid, t0 = next(self.ids), self._clock()
        try:
            fields = dict(request) if isinstance(request, Mapping) else request_fields(request)
        except Exception:  # noqa: BLE001
            fields = {}
        self.stats["requests"] += 1
        self.stats["refused"] += 1
        return self._answered(rid, t0, fields, failure(why), "refused")

    def _answered(self, rid, t0, fields, outcome, origin) -> Answer:
        self.stats["answered"] += 1
        line = (f"request #{rid} {describe_request(fields)} -> {describe_outcome(outcome)} "
                f"[{origin}] {1e3 * (self._clock() - t0):.1f} ms")
        return Answer(outcome, origin, line)

    async def solution(self, req: ServiceRequest, ticket=None, on_progress=None) -> tuple[dict, str]:
        """(outcome, origin) of a validated request."""
        cached = self.cache.get(req)
        if cached is not None:
            self.stats["cache_hits"] += 1
            return cached, "cache"
        self.stats["cache_misses"] += 1
        job, origin = self.jobs.get(req), "shared"
        if job is None:
            if len(self.jobs) >= self.settings.max_pending or self.closed:
                self.stats["busy"] += 1
                self.stats["refused"] += 1
                return failure(f"busy: {len(self.jobs)} solves pending (max_pending); retry later"), "busy"
            job, origin = Job(req, self.settings.solve_timeout), "solved"
            self.jobs[req] = job
            self.waiting.append(job)
        else:
            self.stats["shared"] += 1
        waiter = Waiter(self._new_future(), self._clock(), self.settings.solve_timeout, ticket, on_progress)
        job.waiters.append(waiter)
        if ticket is not None:
            self.tickets[ticket] = (job, waiter)
        try:
            if origin == "solved":
                try:
                    self.pump()
                except Exception as exc:  # noqa: BLE001 - whoever shares this job must still be answered
                    self._resolve(job, failure(f"internal error starting the solve: {exc}"), False)
                    self.stats["errors"] += 1
            outcome, tag = await waiter.future
        finally:
            self.tickets.pop(ticket, None)
        if tag is None and origin == "solved":
            self.stats["solved"] += 1
        return outcome, tag or origin

    def cancel(self, ticket, why: str) -> bool:
        """The request of ``ticket`` is no longer awaited (its client went away): answer it now; stop its
        solve when no other request awaits it. True when there was something to cancel."""
        entry = self.tickets.pop(ticket, None)
        if entry is None or entry[1].future.done():
            return False
        self.stats["cancelled"] += 1
        self._drop(entry[0], entry[1], failure(f"cancelled: {why}"), "cancelled")
        self.pump()
        return True

    # -- the pool (owner's thread, except _hand_over)
    def pump(self) -> None:
        """Submit queued jobs while fewer than ``workers`` are running."""
        while self.waiting and len(self.running) < self.settings.workers and not self.closed:
            job = self.waiting.popleft()
            if not job.waiters:
                continue
            try:
                job.pool_future = self._submit(job)
            except Exception as exc:  # noqa: BLE001
                self.broken = f"{type(exc).__name__}: {exc}"
                self._resolve(job, failure(f"could not start the solve: {exc}"), False)
                continue
            self.broken = None
            job.started = _start_time(job.pool_future, self._clock())   # None: its worker is starting
            self.running.add(job)
            job.pool_future.add_done_callback(lambda f, job=job: self._hand_over(job))

    def _submit(self, job: Job) -> cf.Future:
        try:
            return self._submit_observed(job)
        except (BrokenProcessPool, RuntimeError, OSError) as exc:
            self.restart_pool(f"submit failed: {exc}")
            return self._submit_observed(job)

    def _submit_observed(self, job: Job) -> cf.Future:
        """The solve of ``job``; each iterate goes (pool thread) to the owner's through ``self.progress``,
        ahead of the result (a process pool through its pipe, a thread pool directly)."""
        def report(value, job=job):
            self.progress.put((job, value))
            self._hand_over(None)
        observed = getattr(self.pool, "submit_observed", None)
        if observed is not None:
            return observed(report, run_solver_observed, self.settings.solver, job.request)
        return self.pool.submit(run_solver_observed, self.settings.solver, job.request, report)

    def _deliver_progress(self) -> None:
        while True:
            try:
                job, value = self.progress.get_nowait()
            except queue.Empty:
                return
            for waiter in list(job.waiters):
                if waiter.on_progress is not None and not waiter.future.done():
                    try:
                        waiter.on_progress(value)
                    except Exception as exc:  # noqa: BLE001 - a watcher's failure is not the solve's
                        waiter.on_progress = None
                        self._warn(f"progress callback failed ({type(exc).__name__}: {exc}); no more progress for it")

    def _hand_over(self, job: Job | None) -> None:
        """Pool thread: pass the finished job (if any) to the owner's thread and wake it."""
        if job is not None:
            self.finished.put(job)
        try:
            self._wake()
        except Exception:  # noqa: BLE001 - the owner is being destroyed
            pass

    def on_finished(self) -> None:
        """Owner's thread, after ``wake``: deliver progress, resolve the finished jobs, start the next
        queued ones."""
        self._deliver_progress()
        rebuild = False
        while True:
            try:
                job = self.finished.get_nowait()
            except queue.Empty:
                break
            self.running.discard(job)
            if died(job.pool_future):
                self.stats["workers_replaced"] += 1
                rebuild |= not getattr(self.pool, "replaces_workers", False)
            if job.waiters:              # a stopped job (timed out, cancelled) has nobody to answer
                self._resolve(job, *outcome_from_future(job.pool_future))
        if rebuild and not self.closed:
            self.restart_pool("a worker process died")
        self.pump()

    def _resolve(self, job: Job, outcome: dict, cacheable: bool, tag: str | None = None) -> None:
        """Answer every request awaiting ``job``; cache the outcome when it is a result."""
        for waiter in job.waiters:
            if not waiter.future.done():
                waiter.future.set_result((outcome, tag))
        job.waiters.clear()
        if cacheable:
            self.cache.put(job.request, outcome)
        if self.jobs.get(job.request) is job:
            del self.jobs[job.request]

    def _drop(self, job: Job, waiter: Waiter, outcome: dict, tag: str) -> None:
        """Answer one waiter; stop its job if it was the last."""
        if not waiter.future.done():
            waiter.future.set_result((outcome, tag))
        if waiter in job.waiters:
            job.waiters.remove(waiter)
        if not job.waiters:
            self._stop(job)

    def _stop(self, job: Job) -> bool:
        """Nobody awaits ``job`` any more: drop it from the queue, or kill its worker (True), or abandon its
        thread (it holds its worker until it returns)."""
        if self.jobs.get(job.request) is job:
            del self.jobs[job.request]
        if job not in self.running:
            try:
                self.waiting.remove(job)
            except ValueError:
                pass
            return False
        kill = getattr(self.pool, "kill", None)
        if kill is not None and kill(job.pool_future):
            self.running.discard(job)
            self.stats["workers_replaced"] += 1
            return True
        if not job.pool_future.done():
            job.abandoned = True
            self.stats["abandoned"] += 1
        return False

    def check_timeouts(self) -> None:
        """Fail and stop the solves running longer than their timeout, then fail the requests that waited
        for a worker longer than theirs (in that order: a worker freed now goes to the queue's head)."""
        now = self._clock()
        for job in list(self.running):
            if job.started is None:
                job.started = _start_time(job.pool_future, now)   # the solve's time counts from its start
            if job.waiters and not job.abandoned and job.started is not None and now - job.started > job.timeout:
                self.stats["timeouts"] += len(job.waiters)
                killed = self._stop(job)
                how = ("its worker process was killed and replaced" if killed else
                       "a thread cannot be killed: it runs on, holding its worker, until the solve returns")
                self._resolve(job, failure(f"solve timed out after {job.timeout:g} s (parameter solve_timeout); "
                                           f"{how}"), False, "timeout")
        self.pump()
        for job in list(self.waiting):
            for waiter in [w for w in job.waiters if now - w.arrived > w.timeout]:
                self.stats["timeouts"] += 1
                self._drop(job, waiter, failure(
                    f"timed out after {waiter.timeout:g} s waiting for a free worker (parameter solve_timeout; "
                    f"{len(self.running)} of {self.settings.workers} workers busy)"), "timeout")

    def restart_pool(self, why: str) -> None:
        self._warn(f"restarting the solver pool: {why}")
        try:
            self.pool.shutdown(wait=False, cancel_futures=True)
        except Exception:  # noqa: BLE001
            pass
        self.pool = self._executor()
        self.stats["pool_restarts"] += 1

    def close(self, why: str = "node shutting down") -> None:
        """Stop solving: fail what is still awaited, cancel queued work, stop the worker processes."""
        if self.closed:
            return
        self.closed = True
        for job in [*self.jobs.values(), *self.running]:
            self._resolve(job, failure(why), False)
        self.waiting.clear()
        self.pool.shutdown(wait=False, cancel_futures=True)
        join = getattr(self.pool, "join", None)
        if join is not None:
            join(2.0)

    # -- health
    def condition(self) -> tuple[str, str]:
        """("ok" | "warn" | "error", why): error when no solve can start, warn when every worker is busy."""
        if self.broken:
            return "error", f"solver pool broken: {self.broken}"
        busy, n = len(self.running), self.settings.workers
        if busy >= n:
            hung = sum(job.abandoned for job in self.running)
            return "warn", f"all {n} workers busy" + (f" ({hung} abandoned after a timeout)" if hung else "")
        return "ok", ""

    def health_values(self) -> dict:
        """The figures /diagnostics carries (HEALTH_KEYS first)."""
        s = self.stats
        now = {"pending": sum(len(job.waiters) for job in self.jobs.values()), "running": len(self.running),
               "queued": len(self.waiting)}
        values = {key: now[key] if key in now else s[key] for key in HEALTH_KEYS}
        values.update(workers=self.settings.workers, pool=self.settings.pool, solve_timeout=self.settings.solve_timeout,
                      invalid=s["invalid"], cancelled=s["cancelled"], abandoned=s["abandoned"])
        return values

    def summary(self) -> str:
        s = self.stats
        return (f"{s['requests']} requests, {s['answered']} answered, {s['invalid']} invalid, "
                f"{s['solved']} solved, {s['cache_hits']} cache hits, {s['shared']} shared, "
                f"{s['timeouts']} timeouts, {s['cancelled']} cancelled, {s['busy']} busy, {s['refused']} refused, "
                f"{s['workers_replaced']} workers replaced, {s['errors']} internal errors")


def _start_time(future, now: float) -> float | None:
    """When ``future``'s call reached a worker, on the owner's clock (whose reading is ``now``); None while a
    process pool is still starting a worker for it. A pool that stamps ``started_at`` (``time.monotonic``,
    :class:`.process_pool.ProcessWorkers`) gives the moment itself, not the owner's next look at it: a
    request that arrives while both workers are busy then never out-waits the solves ahead of it."""
    if not (future.running() or future.done()):
        return None
    stamp = getattr(future, "started_at", None)
    return now if stamp is None else now - max(0.0, time.monotonic() - stamp)
