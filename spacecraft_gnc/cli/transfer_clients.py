"""The clients of the ``solve_transfer`` interfaces that ``gnc transfer-call`` uses, each from a client node of
its own (context, executor) that also watches the server: :class:`ServiceCall` (the SolveTransfer service,
what ``ros2 service call`` would do) and :class:`ActionCall` (the same request as a goal of the
``solve_transfer`` action, what ``ros2 action send_goal --feedback`` would do: feedback per Newton
iterate, cancel on Ctrl-C).

A server is gone when its service or action leaves the graph (a node that stops cleanly) or when its
node's heartbeat on /diagnostics (1 Hz) has been silent for ``heartbeat_timeout``, or for longer than the
longest gap already seen between its heartbeats plus ``HEARTBEAT_SLACK`` (a killed node: DDS discovery only
drops it after its lease, ~20 s; a live node on a loaded machine is late, not gone). Failures are :class:`CallError` (no answer) and
:class:`ServerGone`, each with the exit code the verb returns.

The action's progress bar (stderr, when it is a terminal) counts iterates and shows the stage, |F|, the
limiter factor (eq. 18) and tf of the last one; without a terminal each iterate is one log line. Ctrl-C
cancels the goal (the node stops the solve and frees its worker) and waits up to ``CANCEL_WAIT`` for the
node to confirm. The action's Ctrl-C only sets a flag, which the wait loop turns into KeyboardInterrupt between
two spins: raised asynchronously inside rclpy's executor or action client, it could leave them unable to
send the cancel, and the CLI hung (a second Ctrl-C still interrupts at once).
"""
from __future__ import annotations

import math
import signal
import sys
import time

from spacecraft_gnc.ros.names import NAMESPACE

HINT_AFTER = 2.0          # [s] of waiting before a server under another namespace is named
HINT_RETRY = 0.5          # [s] between later looks for one, until it is found
CANCEL_WAIT = 3.0         # [s] for the node to answer the cancel and send the canceled result
HEARTBEAT_TIMEOUT = 1.5   # [s] of silence on /diagnostics from a server that published there (1 Hz): gone
HEARTBEAT_SLACK = 0.5     # [s] beyond the longest gap already seen between a server's heartbeats
EXIT_SOLVED, EXIT_FAILED, EXIT_NO_ANSWER, EXIT_SERVER_GONE, EXIT_INTERRUPTED = 0, 1, 2, 3, 130


class CallError(RuntimeError):
    """No answer: the message is the one line the caller reports."""
    code = EXIT_NO_ANSWER


class ServerGone(CallError):
    code = EXIT_SERVER_GONE


class ServiceCall:
    """One SolveTransfer call from a client node of its own (context, executor), which also watches the
    server: it is gone when the service leaves the graph (a node that stops cleanly) or when the server
    node's heartbeat on /diagnostics (1 Hz) has been silent for ``heartbeat_timeout`` (a killed node: DDS
    discovery only drops it after its lease, ~20 s). Use as a context manager."""

    def __init__(self, service: str, namespace: str = NAMESPACE, heartbeat_timeout: float = HEARTBEAT_TIMEOUT,
                 signal_handlers: bool = True):
        import rclpy
        from rclpy.signals import SignalHandlerOptions
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.executors import SingleThreadedExecutor
        from spacecraft_gnc_msgs.srv import SolveTransfer
        from spacecraft_gnc.ros import names
        from spacecraft_gnc.ros.qos import STATUS
        self.heartbeat_timeout = heartbeat_timeout
        self.context = rclpy.Context()
        # without rclpy's handlers Ctrl-C is a KeyboardInterrupt with the context still up (to cancel a goal)
        rclpy.init(context=self.context, signal_handler_options=(
            SignalHandlerOptions.ALL if signal_handlers else SignalHandlerOptions.NO))
        self.node = rclpy.create_node("gnc_transfer_call", namespace=namespace or "/", context=self.context)
        self.log = self.node.get_logger()
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.client = self.node.create_client(SolveTransfer, service)
        self.name = self.node.resolve_service_name(service)
        self.interrupted = False
        self._sigint = None if signal_handlers else signal.signal(signal.SIGINT, self._on_sigint)
        self.heard: dict[str, float] = {}            # node name -> last /diagnostics status from it
        self.longest_gap: dict[str, float] = {}      # node name -> longest silence between two of them
        self.node.create_subscription(DiagnosticArray, names.DIAGNOSTICS, self._on_diagnostics, STATUS)

    def __enter__(self) -> "ServiceCall":
        return self

    def __exit__(self, *exc) -> None:
        if self._sigint is not None:
            signal.signal(signal.SIGINT, self._sigint)
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()

    def _on_sigint(self, _signum, _frame) -> None:
        """Ctrl-C without rclpy's handlers: a flag for :meth:`spin_until`; the second one interrupts now."""
        if self.interrupted:
            raise KeyboardInterrupt
        self.interrupted = True

    def _on_diagnostics(self, msg) -> None:
        now = time.monotonic()
        for status in msg.status:
            last = self.heard.get(status.name)
            if last is not None:
                self.longest_gap[status.name] = max(self.longest_gap.get(status.name, 0.0), now - last)
            self.heard[status.name] = now

    def _silent(self, servers, now: float) -> bool:
        """Whether the serving node heard from last has been silent beyond its :meth:`silence_limit`."""
        heard = [(self.heard[s], s) for s in servers if s in self.heard]
        if not heard:
            return False
        last, server = max(heard)
        return now - last > self.silence_limit(server)

    def drain(self, limit: int = 100) -> None:
        """Handle what already waits (messages, responses), without waiting for more."""
        for _ in range(limit):
            self.executor.spin_once(timeout_sec=0.0)

    def silence_limit(self, server: str) -> float:
        """How long ``server`` may be silent on /diagnostics before it counts as gone: ``heartbeat_timeout``,
        or longer when its heartbeat has already come that late (a loaded machine delays a live node's
        1-Hz timer; a killed node stops for good): the longest gap seen plus HEARTBEAT_SLACK."""
        return max(self.heartbeat_timeout, self.longest_gap.get(server, 0.0) + HEARTBEAT_SLACK)

    def servers(self) -> list[str]:
        """The fully qualified names of the nodes serving the service (from the graph)."""
        out = []
        for name, namespace in self.node.get_node_names_and_namespaces():
            try:
                services = self.node.get_service_names_and_types_by_node(name, namespace)
            except Exception:  # noqa: BLE001 - the node left meanwhile
                continue
            if any(s == self.name for s, _ in services):
                out.append(f"{namespace.rstrip('/')}/{name}")
        return out

    def spin_until(self, predicate, deadline: float, what: str, check=lambda: None) -> None:
        while not predicate():
            if self.interrupted:
                raise KeyboardInterrupt
            if time.monotonic() > deadline:
                raise CallError(what)
            check()
            self.executor.spin_once(timeout_sec=0.05)

    def served_elsewhere(self) -> list[str]:
        """The namespaces where a server of the same name runs instead (from the graph), e.g. ``/sat1``
        when this call resolved to ``/gnc/solve_transfer``: what a missing ``--namespace`` looks like."""
        base = self.name.rsplit("/", 1)[-1]
        found = set()
        for name, _types in self.node.get_service_names_and_types():
            for suffix in (f"/{base}", f"/{base}/_action/send_goal"):
                if name.endswith(suffix) and name[:-len(suffix)] + f"/{base}" != self.name:
                    found.add(name[:-len(suffix)] or "/")
        return sorted(found)

    def wait_for_server(self, kind: str, ready, deadline: float, timeout: float) -> None:
        """Spin until ``ready()`` (the ``kind``, "service" or "action", is in the graph) or CallError; a
        server of the same name in another namespace is named (a warning once after HINT_AFTER s, and in
        the error)."""
        self.log.info(f"waiting for {kind} {self.name}")
        hint_at = time.monotonic() + HINT_AFTER

        def hint():
            # asked again every HINT_RETRY s until the graph shows one: discovery of the other namespace's
            # server may take longer than HINT_AFTER on a loaded machine
            nonlocal hint_at
            if time.monotonic() >= hint_at:
                hint_at = time.monotonic() + HINT_RETRY
                if elsewhere := self.served_elsewhere():
                    hint_at = math.inf
                    self.log.warning(f"{kind} {self.name} is not running, but {self.name.rsplit('/', 1)[-1]} is "
                                     f"served under {', '.join(elsewhere)}: use --namespace {elsewhere[0]}")

        try:
            self.spin_until(ready, deadline, f"{kind} {self.name} not available after {timeout:g} s", hint)
        except CallError as exc:
            elsewhere = self.served_elsewhere()
            raise CallError(f"{exc}: " + (f"{self.name.rsplit('/', 1)[-1]} is served under {', '.join(elsewhere)} "
                                          f"(use --namespace {elsewhere[0]})" if elsewhere else
                                          "is transfer_node running and active, in this ROS_DOMAIN_ID?")) from None

    def call(self, request, timeout: float):
        """The response, or CallError / ServerGone (one line saying why)."""
        deadline = time.monotonic() + timeout
        self.wait_for_server("service", self.client.service_is_ready, deadline, timeout)
        check = self.server_check(self.client.service_is_ready)
        future = self.client.call_async(request)
        self.log.info(f"request sent to {self.name}" + (f" (served by {', '.join(check.servers)})"
                                                        if check.servers else ""))
        self.spin_until(future.done, deadline, f"no answer from {self.name} within {timeout:g} s", check)
        return future.result()

    def server_check(self, ready):
        """A check for :meth:`spin_until` that raises ServerGone when ``ready()`` turns false (the server
        left the graph) or the serving nodes' heartbeat stops; its ``servers`` are the serving nodes (asked
        of the graph again every 0.5 s while none is known)."""
        found_at = time.monotonic()

        def check():
            nonlocal found_at
            now = time.monotonic()
            if not ready():
                raise ServerGone(f"{self.name} went away while solving (its node left the graph); no answer")
            if not check.servers and now - found_at > 0.5:
                check.servers, found_at = self.servers(), now
            if self.heartbeat_timeout > 0 and self._silent(check.servers, now):
                self.drain()                      # a starved client: heartbeats may wait in its queue
                if self._silent(check.servers, time.monotonic()):
                    last = max(self.heard[s] for s in check.servers if s in self.heard)
                    raise ServerGone(f"{self.name} went away while solving: {', '.join(check.servers)} silent "
                                     f"on /diagnostics for {time.monotonic() - last:.1f} s (killed?); no answer")
        check.servers = self.servers()
        return check


class ActionCall(ServiceCall):
    """One SolveTransfer goal, watched like a service call (graph and /diagnostics heartbeat)."""

    def __init__(self, action: str, namespace: str, heartbeat_timeout: float, show_bar: bool | None = None):
        super().__init__(action, namespace, heartbeat_timeout, signal_handlers=False)
        from rclpy.action import ActionClient
        from spacecraft_gnc_msgs.action import SolveTransfer
        self.action_type = SolveTransfer
        self.action = ActionClient(self.node, SolveTransfer, action)
        self.show_bar = sys.stderr.isatty() if show_bar is None else show_bar
        self.feedback: list = []
        self.goal_handle = None
        self._bar = None

    def __exit__(self, *exc) -> None:
        if self._bar is not None:
            self._bar.close()
        self.action.destroy()
        super().__exit__(*exc)

    def _on_feedback(self, message) -> None:
        fb = message.feedback
        self.feedback.append(fb)
        text = (f"{fb.stage}: |F| = {fb.residual_norm:.3e}, limiter {fb.limiter_factor:.3g}, "
                f"tf = {fb.time_of_flight:.6g} TU" + (" (rejected trial)" if fb.rejected else ""))
        if self.show_bar:
            if self._bar is None:
                from tqdm import tqdm
                self._bar = tqdm(desc="iterates", unit="it", file=sys.stderr, dynamic_ncols=True)
            self._bar.update(max(0, fb.iteration - self._bar.n))
            self._bar.set_postfix_str(text, refresh=True)
        else:
            self.log.info(f"iterate {fb.iteration} {text}")

    def call(self, request, timeout: float):
        """The result, or CallError / ServerGone."""
        deadline = time.monotonic() + timeout
        self.wait_for_server("action", self.action.server_is_ready, deadline, timeout)
        goal = self.action_type.Goal()
        for name in goal.get_fields_and_field_types():
            setattr(goal, name, getattr(request, name))
        check = self.server_check(self.action.server_is_ready)
        sent = self.action.send_goal_async(goal, feedback_callback=self._on_feedback)
        self.spin_until(sent.done, deadline, f"goal not acknowledged by {self.name} within {timeout:g} s", check)
        self.goal_handle = sent.result()
        if not self.goal_handle.accepted:
            raise CallError(f"goal rejected by {self.name}")
        self.log.info(f"goal accepted by {self.name}" + (f" ({', '.join(check.servers)})" if check.servers else ""))
        result = self.goal_handle.get_result_async()
        self.spin_until(result.done, deadline, f"no result from {self.name} within {timeout:g} s", check)
        # rclpy drops a goal's feedback handled after its result; the node ends a goal only
        # FEEDBACK_SETTLE after its last feedback (spacecraft_gnc.ros.transfer_action), so all came first
        return result.result().result

    def cancel(self) -> str:
        """Cancel the goal (after Ctrl-C); what became of it, in a few words."""
        if self.goal_handle is None or not self.goal_handle.accepted:
            return "no goal was running"
        asked = self.goal_handle.cancel_goal_async()
        deadline = time.monotonic() + CANCEL_WAIT
        while not asked.done() and time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.05)
        if not asked.done():
            return f"the node did not answer the cancel within {CANCEL_WAIT:g} s"
        if not asked.result().goals_canceling:
            return "the node refused the cancel (the goal had already ended)"
        result = self.goal_handle.get_result_async()
        while not result.done() and time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.05)
        return result.result().result.message if result.done() else "canceling (no result yet)"
