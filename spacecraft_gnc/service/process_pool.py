"""Solver worker processes that can be stopped one solve at a time: :class:`ProcessWorkers`. ROS-free.

``concurrent.futures.ProcessPoolExecutor`` cannot stop one running call: a hung solve holds its worker for
good, and terminating the pool kills every other solve with it. Here each worker process runs one call at a
time over a pipe of its own, so :meth:`ProcessWorkers.kill` SIGKILLs exactly the process running that call
(SIGKILL: a solver stuck in C code or ignoring SIGTERM still stops); a replacement is started when a call
waits for one (forked from the fork server: milliseconds once it runs). A worker that dies by itself fails its call
with :class:`WorkerDied` (a ``BrokenProcessPool``, as the standard pool says) and is replaced the same way.

Workers are forked by multiprocessing's fork server (:func:`.workers.start_forkserver`), ignore SIGINT
(the initializer) and die with the fork server (``PR_SET_PDEATHSIG``: SIGKILL from the kernel, whatever the
worker is doing), which itself exits when the node process does: even a node killed by SIGKILL leaves no
worker behind. For that a worker drops the fork server's liveness pipe it inherits (otherwise the server
waits for the worker, and the worker for the server); so a solver cannot start processes through the
fork server itself.

Threads: ``submit``, ``kill`` and ``shutdown`` are called by the owner and never start a process (a call
with no idle worker waits in the backlog); one collector thread starts the workers, waits on their pipes
and process sentinels and completes the futures. Done callbacks run in the collector thread
or in the caller of ``kill``/``shutdown`` (never under the pool's lock), as with the standard pools.
"""
from __future__ import annotations

import collections
import concurrent.futures as cf
import ctypes
import multiprocessing
import os
import signal
import threading
import time
from concurrent.futures.process import BrokenProcessPool
from multiprocessing.connection import wait as wait_ready
from typing import Callable

PR_SET_PDEATHSIG = 1      # <linux/prctl.h>
JOIN_TIMEOUT = 2.0        # [s] a stopped worker must be gone by then (SIGKILL takes milliseconds)


class WorkerDied(BrokenProcessPool):
    """The worker process running the call exited (crash, OOM kill, a signal from outside)."""


class WorkerKilled(Exception):
    """The call was stopped by :meth:`ProcessWorkers.kill` or the pool's shutdown (its worker SIGKILLed)."""


def _die_with_parent() -> None:
    """Linux: SIGKILL this process when its parent (the fork server) exits."""
    try:
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    except (OSError, AttributeError):
        pass


def _release_fork_server() -> None:
    """Close the fork server's liveness pipe a forked worker holds: the server ends with the node alone."""
    from multiprocessing import forkserver
    server = getattr(forkserver, "_forkserver", None)
    fd = getattr(server, "_forkserver_alive_fd", None)
    if fd is not None:
        try:
            os.close(fd)
        except OSError:
            pass
        server._forkserver_alive_fd = None


_conn = None       # in a worker process: its pipe to the pool (for emit_progress)


def emit_progress(value) -> None:
    """In a worker process, while it runs a call of :meth:`ProcessWorkers.submit_observed`: send ``value``
    (picklable) to that call's ``on_progress`` in the owner's process. A no-op anywhere else."""
    if _conn is not None:
        _conn.send((None, value))


def _worker_main(conn, initializer) -> None:
    """A worker: run ``fn(*args)`` for each ``(fn, args)`` received, send back ``(ok, value)``; progress
    on the way as ``(None, value)`` (:func:`emit_progress`)."""
    global _conn
    _conn = conn
    _die_with_parent()
    _release_fork_server()
    if initializer is not None:
        initializer()
    while True:
        try:
            message = conn.recv()
        except (EOFError, OSError):
            return                      # the owner is gone
        if message is None:
            return                      # asked to stop
        fn, args = message
        try:
            reply = (True, fn(*args))
        except BaseException as exc:  # noqa: BLE001 - every failure goes back to the caller
            reply = (False, exc)
        try:
            conn.send(reply)
        except (EOFError, OSError):
            return
        except Exception as exc:  # noqa: BLE001 - an unpicklable result or exception
            try:
                conn.send((False, RuntimeError(f"cannot send the result back: {type(exc).__name__}: {exc}")))
            except Exception:  # noqa: BLE001
                return


class _Worker:
    def __init__(self, ctx, initializer):
        self.conn, child = ctx.Pipe()
        self.process = ctx.Process(target=_worker_main, args=(child, initializer), name="transfer_solve",
                                   daemon=True)
        self.process.start()
        child.close()
        self.future: cf.Future | None = None
        self.killed = False

    @property
    def idle(self) -> bool:
        return self.future is None and not self.killed


class ProcessWorkers(cf.Executor):
    """At most ``max_workers`` worker processes, started on demand, one call each at a time; calls beyond
    that wait in a FIFO backlog. :meth:`kill` stops one call; see the module doc."""

    replaces_workers = True     # a dead or killed worker is replaced here: the owner never rebuilds the pool

    def __init__(self, max_workers: int, mp_context=None, initializer: Callable | None = None):
        self._ctx = mp_context or multiprocessing.get_context("forkserver")
        self._max, self._initializer = int(max_workers), initializer
        self._lock = threading.Lock()
        self._workers: list[_Worker] = []
        self._backlog: collections.deque = collections.deque()
        self._wake_r, self._wake_w = os.pipe()
        self._shutdown = False
        self.replaced = 0                 # workers killed or found dead
        self._collector = threading.Thread(target=self._collect, name="transfer_pool", daemon=True)
        self._collector.start()

    # -- the owner's side --------------------------------------------------------------------------------
    def submit(self, fn, /, *args, **kwargs) -> cf.Future:
        if kwargs:
            raise TypeError("ProcessWorkers.submit takes positional arguments only")
        return self._submit(fn, args, None)

    def _submit(self, fn, args, on_progress) -> cf.Future:
        future: cf.Future = cf.Future()
        future.on_progress = on_progress
        with self._lock:
            if self._shutdown:
                raise RuntimeError("cannot schedule new futures after shutdown")
            worker = self._idle_worker()
            if worker is None:                    # the collector starts a worker for it: a process start
                self._backlog.append((future, fn, args))   # never blocks the caller (a node's executor)
                done = []
            else:
                done = self._start(worker, future, fn, args)
        self._poke()
        _complete(done)
        return future

    def submit_observed(self, on_progress: Callable, fn, /, *args) -> cf.Future:
        """:meth:`submit`, and what the call sends with :func:`emit_progress` goes to ``on_progress(value)``
        (in the collector thread, in order, before the future completes)."""
        return self._submit(fn, args, on_progress)

    def kill(self, future: cf.Future) -> bool:
        """Stop the call of ``future``: SIGKILL its worker (replaced when a call waits for one), or drop it from
        the backlog. True when it was stopped; False when it had already finished (or is unknown)."""
        with self._lock:
            worker = next((w for w in self._workers if w.future is future and not w.killed), None)
            if worker is None:
                for item in self._backlog:
                    if item[0] is future:
                        self._backlog.remove(item)
                        future.cancel()
                        return True
                return False
            self._stop(worker)
            self.replaced += 1
            done = [(future, False, WorkerKilled(f"worker process {worker.process.pid} killed"))]
            done += self._drain_backlog()
        self._poke()
        _complete(done)
        return True

    def pids(self) -> list[int]:
        """The worker processes alive now (killed ones until they are reaped)."""
        with self._lock:
            return [w.process.pid for w in self._workers]

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        """Stop accepting calls; stop idle workers, SIGKILL busy ones (their calls fail with WorkerKilled)
        and cancel the backlog. ``wait``: until the processes and the collector are gone (bounded)."""
        with self._lock:
            if not self._shutdown:
                self._shutdown = True
                backlog, self._backlog = list(self._backlog), collections.deque()
                done = []
                for worker in self._workers:
                    if worker.future is not None:
                        done.append((worker.future, False, WorkerKilled("solver pool shut down")))
                        self._stop(worker)
                    elif not worker.killed:
                        try:
                            worker.conn.send(None)
                        except (OSError, ValueError):
                            self._stop(worker)
            else:
                backlog, done = [], []
        for future, _, _ in backlog:
            future.cancel()
        self._poke()
        _complete(done)
        if wait:
            self.join(JOIN_TIMEOUT)

    def join(self, timeout: float) -> None:
        """Wait (up to ``timeout``) for every worker to be reaped after a shutdown; SIGKILL stragglers."""
        self._collector.join(timeout)
        if self._collector.is_alive():
            with self._lock:
                for worker in self._workers:
                    self._stop(worker)
            self._poke()
            self._collector.join(timeout)

    # -- under the lock ------------------------------------------------------------------------------------
    def _idle_worker(self) -> _Worker | None:
        return next((w for w in self._workers if w.idle), None)

    def _workers_wanted(self) -> int:
        """How many workers to start for the backlog (none while one is idle)."""
        if self._shutdown or not self._backlog or self._idle_worker() is not None:
            return 0
        return min(len(self._backlog), self._max - sum(not w.killed for w in self._workers))

    def _start(self, worker: _Worker, future: cf.Future, fn, args) -> list:
        """Hand one call to an idle worker; the completions to deliver (a send that failed)."""
        if not future.set_running_or_notify_cancel():
            return []
        future.started_at = time.monotonic()             # when it reached a worker (the owner's deadlines)
        try:
            worker.conn.send((fn, args))
        except (OSError, ValueError) as exc:             # it died just now: its sentinel will say so
            self._stop(worker)
            return [(future, False, WorkerDied(f"worker process {worker.process.pid} is gone ({exc})"))]
        except Exception as exc:  # noqa: BLE001 - unpicklable arguments: that call's error
            return [(future, False, exc)]
        worker.future = future
        return []

    def _drain_backlog(self) -> list:
        """Hand the backlog to idle workers (starting workers is the collector's: :meth:`_spawn`)."""
        done = []
        while self._backlog and not self._shutdown:
            worker = self._idle_worker()
            if worker is None:
                break
            future, fn, args = self._backlog.popleft()
            done += self._start(worker, future, fn, args)
        return done

    def _fail_backlog(self, exc: BaseException) -> list:
        """No worker can start: fail what waits."""
        done = [(item[0], False, exc) for item in self._backlog if item[0].set_running_or_notify_cancel()]
        self._backlog.clear()
        return done

    def _stop(self, worker: _Worker) -> None:
        if not worker.killed:
            worker.killed = True
            worker.future = None
            try:
                worker.process.kill()
            except (OSError, ValueError, AttributeError):
                pass

    def _poke(self) -> None:
        try:
            os.write(self._wake_w, b"x")
        except OSError:
            pass

    # -- the collector thread ----------------------------------------------------------------------------
    def _collect(self) -> None:
        while True:
            with self._lock:
                if self._shutdown and not self._workers:
                    break
                busy = {w.conn: w for w in self._workers if w.future is not None}
                sentinels = {w.process.sentinel: w for w in self._workers}
            ready = set(wait_ready([self._wake_r, *busy, *sentinels]))
            done = []
            with self._lock:
                if self._wake_r in ready:
                    os.read(self._wake_r, 4096)
                for conn, worker in busy.items():
                    if conn in ready and worker.future is not None:
                        done += self._receive(worker)
                for sentinel, worker in sentinels.items():
                    if sentinel in ready:
                        done += self._reap(worker)
                done += self._drain_backlog()
                wanted = self._workers_wanted()
            _complete(done)
            if wanted:
                self._spawn(wanted)
        for fd in (self._wake_r, self._wake_w):
            os.close(fd)

    def _spawn(self, n: int) -> None:
        """Start ``n`` workers outside the lock (a fork through the fork server waits for it: seconds while
        it is still starting up on a loaded machine), then hand them the backlog."""
        started, error = [], None
        for _ in range(n):
            try:
                started.append(_Worker(self._ctx, self._initializer))
            except Exception as exc:  # noqa: BLE001 - no worker can start: what waits fails
                error = exc
                break
        with self._lock:
            self._workers += started
            done = self._drain_backlog()
            if error is not None and not started:
                done += self._fail_backlog(error)
        _complete(done)

    def _receive(self, worker: _Worker) -> list:
        try:
            ok, value = worker.conn.recv()
        except (EOFError, OSError):
            return []                                   # it died: its sentinel is (about to be) ready
        except Exception as exc:  # noqa: BLE001 - a result that cannot be unpickled
            ok, value = False, exc
        if ok is None:                                  # progress: the call goes on
            return [(worker.future, None, value)]
        future, worker.future = worker.future, None
        if self._shutdown:
            try:
                worker.conn.send(None)
            except (OSError, ValueError):
                pass
        return [(future, ok, value)]

    def _reap(self, worker: _Worker) -> list:
        worker.process.join(JOIN_TIMEOUT)
        code = worker.process.exitcode
        self._workers.remove(worker)
        worker.conn.close()
        try:
            worker.process.close()
        except ValueError:
            pass
        if worker.future is None or worker.killed:
            return []
        self.replaced += 1
        return [(worker.future, False, WorkerDied(f"worker process exited with code {code}"))]


def _complete(done) -> None:
    for future, ok, value in done:
        if future.done():
            continue
        if ok is None:
            callback = getattr(future, "on_progress", None)
            if callback is not None:
                try:
                    callback(value)
                except Exception:  # noqa: BLE001 - a watcher's failure is not the call's
                    future.on_progress = None
        elif ok:
            future.set_result(value)
        else:
            future.set_exception(value)
