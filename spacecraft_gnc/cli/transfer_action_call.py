"""``gnc transfer-call --action``: the same request sent as a goal of the ``solve_transfer`` action (what
``ros2 action send_goal --feedback`` would do), with a progress bar over the Newton iterates and cancel on
Ctrl-C.

The bar (stderr, when it is a terminal) counts iterates and shows the stage, |F|, the limiter factor
(eq. 18) and tf of the last one; without a terminal each iterate is one log line. Ctrl-C cancels the goal
(the node stops the solve and frees its worker) and waits up to ``CANCEL_WAIT`` for the node to confirm.
Exit codes as the service call's: 0 solved, 1 failed, 2 no server / no answer within --timeout, 3 server
gone, 130 interrupted (canceled).
"""
from __future__ import annotations

import sys
import time

from .transfer_call import CallError, ServiceCall

CANCEL_WAIT = 3.0      # [s] for the node to answer the cancel and send the canceled result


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
        # FEEDBACK_SETTLE after its last feedback (spacecraft_gnc.nodes.transfer_action), so all came first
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
