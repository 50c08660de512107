"""``transfer_node``: the orbit-transfer core behind the ``SolveTransfer`` service (a thin ROS adapter).

Serves ``/gnc/solve_transfer`` (remappable: ``--ros-args -r /gnc/solve_transfer:=/other``). Canonical units
at this edge (mu = 1, r0 = 1 DU, m0 = 1, TU = sqrt(r0^3/mu)), angles in radians; see
``msg_defs/srv/SolveTransfer.srv`` and ``docs/transfer_service.md``.

Design (all node state lives in the executor thread, so it needs no locks):

* the service callback is a coroutine in a reentrant callback group on a single-threaded executor: it
  validates the request (:func:`orbit_transfer.request.validate_request`), answers from the LRU cache, joins
  an identical solve already in flight, or queues a new solve and *awaits* it without holding a thread;
* solves run in a ``concurrent.futures`` pool (processes by default: the solves are CPU bound and the GIL
  would serialise threads) with at most ``workers`` solves submitted at a time, so the time a solve takes is
  measured from when it really starts (``solve_timeout``);
* a pool thread only hands finished futures over (a thread-safe queue) and triggers a guard condition; the
  guard's callback, in the executor thread, resolves the awaited futures and starts the next queued solves.

The node never raises out of a callback: any failure becomes ``success = false`` with a message.
"""
from __future__ import annotations

import array
import collections
import concurrent.futures as cf
from concurrent.futures.process import BrokenProcessPool
import importlib
import itertools
import math
import multiprocessing
import queue
import signal
import sys
import time
from dataclasses import dataclass, field

from spacecraft_gnc.ros.qos import service_qos
from orbit_transfer.request import Limits, RequestError, ServiceRequest, validate_request

NODE_NAME = "transfer_node"
SERVICE_NAME = "/gnc/solve_transfer"
DEFAULT_SOLVER = "orbit_transfer.request:solve_request"
PRELOAD_MODULES = ["numpy", "scipy.integrate", "orbit_transfer", "orbit_transfer.request"]

RESPONSE_FIELDS = ("success", "message", "time_of_flight", "costate_names", "initial_costates", "iterations",
                   "region", "formulation", "state_names", "trajectory_time", "trajectory_states")


# ---------------------------------------------------------------- parameters

@dataclass(frozen=True)
class ParamSpec:
    name: str
    default: object
    description: str
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] = ()


PARAMETERS = (
    ParamSpec("workers", 2, "solves run in parallel (pool size)", 1, 64),
    ParamSpec("pool", "process", "worker pool kind: process (CPU-bound solves, no GIL) or thread",
              choices=("process", "thread")),
    ParamSpec("cache_size", 128, "solutions kept in the LRU cache (0 = no cache)", 0, 100000),
    ParamSpec("max_pending", 1000, "requests solving or queued before new ones are refused as busy", 1, 100000),
    ParamSpec("qos_depth", 1000, "service request/response history depth (a burst beyond the DDS default "
                                 "of 10 must not be dropped)", 10, 100000),
    ParamSpec("solve_timeout", 120.0, "seconds a started solve may take before its requests fail", 0.1, 86400.0),
    ParamSpec("default_max_iterations", 0, "Newton iteration limit used when a request says 0 "
                                           "(0 = the core's default)", 0, 10000),
    ParamSpec("max_iterations_limit", 500, "largest max_iterations a request may ask for", 1, 10000),
    ParamSpec("max_trajectory_samples", 2000, "largest trajectory_samples a request may ask for", 2, 1000000),
    ParamSpec("max_radius", 1000.0, "largest final_radius accepted [DU]", 1.0, 1.0e6),
    ParamSpec("shooting_method", "auto", "auto: multiple shooting for coplanar raising, single otherwise; "
                                         "single: the paper's single shooting with the limiter (18)",
              choices=("auto", "single", "multiple")),
    ParamSpec("solver", DEFAULT_SOLVER, "module:function solving one validated request (tests plug doubles)"),
)


def _descriptor(spec: ParamSpec):
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
    desc = ParameterDescriptor(description=spec.description, read_only=True)
    if spec.choices:
        desc.additional_constraints = "one of: " + ", ".join(spec.choices)
    if isinstance(spec.default, bool) or spec.low is None:
        return desc
    if isinstance(spec.default, int):
        desc.integer_range = [IntegerRange(from_value=int(spec.low), to_value=int(spec.high), step=1)]
    else:
        desc.floating_point_range = [FloatingPointRange(from_value=float(spec.low), to_value=float(spec.high))]
    return desc


def declare_parameters(node) -> dict:
    """Declare every parameter (descriptions, ranges) and return their values by name."""
    values = {}
    for spec in PARAMETERS:
        value = node.declare_parameter(spec.name, spec.default, _descriptor(spec)).value
        if spec.choices and value not in spec.choices:
            raise ValueError(f"parameter {spec.name}: must be one of {', '.join(spec.choices)}, got {value!r}")
        values[spec.name] = value
    return values


# ---------------------------------------------------------------- solver plumbing (ROS-free)

def load_solver(path: str):
    module, _, name = path.partition(":")
    if not name:
        raise ValueError(f"parameter solver: expected 'module:function', got {path!r}")
    return getattr(importlib.import_module(module), name)


def _run_solver(path: str, request: ServiceRequest) -> dict:
    """Runs in a worker: solve one request; exceptions come back through the future."""
    return load_solver(path)(request)


def _ignore_sigint() -> None:
    """Pool initializer: Ctrl-C (SIGINT to the process group) is the node's to handle, not the workers'."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def start_forkserver() -> None:
    """Start multiprocessing's fork server before rclpy.init: workers then fork from a process that never
    had DDS threads, with the core's imports already done."""
    from multiprocessing import forkserver
    forkserver.set_forkserver_preload(PRELOAD_MODULES)
    # Ctrl-C goes to the whole process group, and the server must not die with a traceback while it is
    # still importing its preload modules: it is spawned with SIGINT ignored (inherited across exec; it
    # passes that on to the workers it forks). SIGINT is blocked meanwhile, so a Ctrl-C arriving in that
    # window stays pending (Linux keeps blocked signals even when ignored) and reaches us afterwards.
    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        forkserver.ensure_running()
    finally:
        signal.signal(signal.SIGINT, previous)
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})


def make_pool(kind: str, workers: int) -> cf.Executor:
    if kind == "thread":
        return cf.ThreadPoolExecutor(max_workers=workers, thread_name_prefix="transfer_solve")
    return cf.ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("forkserver"),
                                  initializer=_ignore_sigint)


def failure(message: str) -> dict:
    return {"success": False, "message": message}


def outcome_from_future(fut: cf.Future) -> tuple[dict, bool]:
    """(outcome, cacheable) from a finished solve future. Solver ValueErrors name the field: keep them."""
    try:
        result = fut.result()
    except cf.CancelledError:
        return failure("solve cancelled (node shutting down)"), False
    except BrokenProcessPool as exc:
        return failure(f"solver worker process died ({exc}); the pool was restarted, retry the request"), False
    except ValueError as exc:  # the core's input errors: deterministic, so cacheable
        return failure(str(exc)), True
    except Exception as exc:  # noqa: BLE001 - a solver bug must not take the node down
        return failure(f"solver error: {type(exc).__name__}: {exc}"), False
    if not isinstance(result, dict) or "success" not in result:
        return failure(f"solver returned {type(result).__name__}, not a response dict"), False
    return result, True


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
    future: object                       # rclpy.task.Future, resolved in the executor thread
    started: float | None = None
    waiters: int = 1
    pool_future: cf.Future | None = field(default=None, repr=False)


# ---------------------------------------------------------------- formatting

def describe_request(fields: dict) -> str:
    def num(name):
        value = fields.get(name, 0.0)
        try:
            return f"{float(value):.6g}"
        except (TypeError, ValueError):
            return repr(value)
    text = (f"R={num('final_radius')} T={num('thrust')} mdot={num('mass_flow_rate')} "
            f"i={num('inclination')} raan={num('raan')} vt={num('final_tangential_velocity')} "
            f"vr={num('final_radial_velocity')} form={str(fields.get('formulation', ''))[:16]!r}")
    guess = fields.get("initial_guess") or ()
    if len(guess):
        text += f" guess={len(guess)}"
    return text + f" maxit={fields.get('max_iterations', 0)} samples={fields.get('trajectory_samples', 0)}"


def describe_outcome(outcome: dict) -> str:
    if not outcome.get("success"):
        return f"FAILED: {outcome.get('message', '')}"
    return (f"ok tf={outcome.get('time_of_flight', math.nan):.6f} it={outcome.get('iterations', 0)} "
            f"region={outcome.get('region', '')} form={outcome.get('formulation', '')}")


def request_fields(request) -> dict:
    return {name: getattr(request, name) for name in request.get_fields_and_field_types()}


def fill_response(response, outcome: dict):
    """Copy an outcome dict into the ROS response (missing keys keep the message defaults)."""
    for name in RESPONSE_FIELDS:
        if name not in outcome:
            continue
        value = outcome[name]
        if name in ("costate_names", "state_names"):
            value = [str(v) for v in value]
        elif name in ("initial_costates", "trajectory_time", "trajectory_states"):
            if not (isinstance(value, array.array) and value.typecode == "d"):
                value = array.array("d", (float(v) for v in value))
        elif name == "iterations":
            value = max(0, min(int(value), 2**32 - 1))
        elif name == "time_of_flight":
            value = float(value)
        elif name in ("message", "region", "formulation"):
            value = str(value)
        elif name == "success":
            value = bool(value)
        setattr(response, name, value)
    return response


# ---------------------------------------------------------------- the node

def create_node(**node_kwargs):
    """Build the node (rclpy imported here, so the module stays importable by ROS-free pool workers)."""
    from rclpy import logging as rclpy_logging
    from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
    from rclpy.node import Node
    from rclpy.task import Future
    from spacecraft_gnc_msgs.srv import SolveTransfer

    class TransferNode(Node):
        def __init__(self):
            super().__init__(NODE_NAME, **node_kwargs)
            self.params = declare_parameters(self)
            p = self.params
            self.limits = Limits(default_max_iterations=p["default_max_iterations"],
                                 max_iterations=p["max_iterations_limit"],
                                 max_trajectory_samples=p["max_trajectory_samples"],
                                 max_radius=p["max_radius"], method=p["shooting_method"])
            load_solver(p["solver"])  # fail at start-up, not on the first request
            self.cache = LRUCache(p["cache_size"])
            self.pool = make_pool(p["pool"], p["workers"])
            self.jobs: dict[ServiceRequest, Job] = {}
            self.waiting: collections.deque[Job] = collections.deque()
            self.running: set[Job] = set()
            self.finished: queue.SimpleQueue = queue.SimpleQueue()
            self.ids = itertools.count(1)
            self.stats = collections.Counter()
            self._closing = False
            internal = MutuallyExclusiveCallbackGroup()
            self.wakeup = self.create_guard_condition(self._on_finished, callback_group=internal)
            self.watchdog = self.create_timer(0.5, self._check_timeouts, callback_group=internal)
            self.service = self.create_service(SolveTransfer, SERVICE_NAME, self._on_request,
                                               qos_profile=service_qos(p["qos_depth"]),
                                               callback_group=ReentrantCallbackGroup())
            self.get_logger().info(
                f"serving {self.service.srv_name} (SolveTransfer, canonical units, radians): "
                f"{p['workers']} {p['pool']} workers, cache {p['cache_size']}, "
                f"solve timeout {p['solve_timeout']} s")

        # -- the service callback (a coroutine: it awaits its solve without holding a thread)
        async def _on_request(self, request, response):
            rid, t0 = next(self.ids), time.monotonic()
            fields, origin = {}, "invalid"
            try:
                fields = request_fields(request)
                self.stats["requests"] += 1
                try:
                    validated = validate_request(fields, self.limits)
                except RequestError as exc:
                    outcome = failure(str(exc))
                    self.stats["invalid"] += 1
                else:
                    outcome, origin = await self._solution(validated)
            except Exception as exc:  # noqa: BLE001 - never let a request take the node down
                outcome, origin = failure(f"internal error: {type(exc).__name__}: {exc}"), "error"
                self.stats["errors"] += 1
            try:
                fill_response(response, outcome)
            except Exception as exc:  # noqa: BLE001
                response = type(response)()
                fill_response(response, failure(f"internal error filling the response: {exc}"))
            self.stats["answered"] += 1
            self.get_logger().info(
                f"request #{rid} {describe_request(fields)} -> {describe_outcome(outcome)} "
                f"[{origin}] {1e3 * (time.monotonic() - t0):.1f} ms")
            return response

        async def _solution(self, req: ServiceRequest) -> tuple[dict, str]:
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
            if len(self.jobs) >= self.params["max_pending"]:
                self.stats["busy"] += 1
                return failure(f"busy: {len(self.jobs)} solves pending (max_pending); retry later"), "busy"
            job = Job(req, Future())
            self.jobs[req] = job
            self.waiting.append(job)
            try:
                self._pump()
            except Exception as exc:  # noqa: BLE001 - whoever shares this job must still be answered
                self._resolve(job, failure(f"internal error starting the solve: {exc}"), False)
                self.stats["errors"] += 1
            outcome, cacheable = await job.future
            self.stats["solved"] += 1
            if cacheable:
                self.cache.put(req, outcome)
            return outcome, "solved"

        # -- pool management (executor thread)
        def _pump(self) -> None:
            while self.waiting and len(self.running) < self.params["workers"] and not self._closing:
                job = self.waiting.popleft()
                if job.future.done():
                    continue
                try:
                    job.pool_future = self._submit(job.request)
                except Exception as exc:  # noqa: BLE001
                    self._resolve(job, failure(f"could not start the solve: {exc}"), False)
                    continue
                job.started = time.monotonic()
                self.running.add(job)
                job.pool_future.add_done_callback(lambda f, job=job: self._hand_over(job))

        def _submit(self, request: ServiceRequest) -> cf.Future:
            try:
                return self.pool.submit(_run_solver, self.params["solver"], request)
            except (BrokenProcessPool, RuntimeError) as exc:
                self._restart_pool(f"submit failed: {exc}")
                return self.pool.submit(_run_solver, self.params["solver"], request)

        def _hand_over(self, job: Job) -> None:
            """Pool thread: pass the finished job to the executor thread and wake it."""
            self.finished.put(job)
            try:
                self.wakeup.trigger()
            except Exception:  # noqa: BLE001 - the node is being destroyed
                pass

        def _on_finished(self) -> None:
            broken = False
            while True:
                try:
                    job = self.finished.get_nowait()
                except queue.Empty:
                    break
                self.running.discard(job)
                outcome, cacheable = outcome_from_future(job.pool_future)
                broken |= isinstance(job.pool_future.exception() if not job.pool_future.cancelled() else None,
                                     BrokenProcessPool)
                self._resolve(job, outcome, cacheable)
            if broken:
                self._restart_pool("a worker process died")
            self._pump()

        def _resolve(self, job: Job, outcome: dict, cacheable: bool) -> None:
            if not job.future.done():
                job.future.set_result((outcome, cacheable))
            if self.jobs.get(job.request) is job:
                del self.jobs[job.request]

        def _check_timeouts(self) -> None:
            limit, now = self.params["solve_timeout"], time.monotonic()
            for job in list(self.running):
                if job.started is not None and now - job.started > limit and not job.future.done():
                    self.stats["timeouts"] += 1
                    self._resolve(job, failure(f"solve timed out after {limit:g} s (parameter solve_timeout)"),
                                  False)

        def _restart_pool(self, why: str) -> None:
            self.get_logger().warning(f"restarting the solver pool: {why}")
            try:
                self.pool.shutdown(wait=False, cancel_futures=True)
            except Exception:  # noqa: BLE001
                pass
            self.pool = make_pool(self.params["pool"], self.params["workers"])

        def close(self) -> None:
            """Stop solving: cancel queued work, terminate worker processes, fail what is still awaited."""
            self._closing = True
            for job in list(self.jobs.values()):
                self._resolve(job, failure("node shutting down"), False)
            self.pool.shutdown(wait=False, cancel_futures=True)
            for child in multiprocessing.active_children():
                child.terminate()
                child.join(2.0)
            s = self.stats
            # not the node's logger: after Ctrl-C the context is down and /rosout cannot be published to
            rclpy_logging.get_logger(f"{NODE_NAME}.summary").info(
                f"shutting down: {s['requests']} requests, {s['answered']} answered, {s['invalid']} invalid, "
                f"{s['solved']} solved, {s['cache_hits']} cache hits, {s['shared']} shared, "
                f"{s['timeouts']} timeouts, {s['busy']} busy, {s['errors']} internal errors")

    return TransferNode()


def main(argv: list[str] | None = None) -> int:
    """Run the node until Ctrl-C (SIGINT) or SIGTERM-free shutdown; exit code 0 on a clean stop.

    A SIGINT at any moment of start-up (while the fork server starts, rclpy initialises or the node is
    being built) also ends quietly with 0: no traceback for an early Ctrl-C."""
    try:
        return _run(argv)
    except KeyboardInterrupt:
        return 0


def _run(argv) -> int:
    from spacecraft_gnc.ros.environment import check_ros_environment
    check_ros_environment()
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

    start_forkserver()
    rclpy.init(args=sys.argv if argv is None else argv)
    node = None
    try:
        node = create_node()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        try:
            executor.spin()
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        finally:
            node.close()
            executor.shutdown(timeout_sec=1.0)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception as exc:  # noqa: BLE001
        if rclpy.ok():
            raise
        # Ctrl-C while the node was being built: the context was shut down under it
        print(f"{NODE_NAME}: interrupted during start-up ({type(exc).__name__})", file=sys.stderr)
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
