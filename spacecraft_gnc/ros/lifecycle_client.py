"""Drive managed nodes through their lifecycle services (what ``ros2 lifecycle set`` does).

:class:`LifecycleClient` wraps one node's ``<node>/change_state`` and ``<node>/get_state``
(``lifecycle_msgs``); ``gnc demo`` and the tests use it to configure and activate the suite's nodes in
order instead of counting subscribers.
"""
from __future__ import annotations

import time

from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState, GetState

TRANSITIONS = {"configure": Transition.TRANSITION_CONFIGURE, "activate": Transition.TRANSITION_ACTIVATE,
               "deactivate": Transition.TRANSITION_DEACTIVATE, "cleanup": Transition.TRANSITION_CLEANUP,
               "shutdown": Transition.TRANSITION_ACTIVE_SHUTDOWN}


class LifecycleError(RuntimeError):
    pass


class LifecycleClient:
    """``client.change("configure")`` on the managed node ``target`` (its fully qualified name)."""

    def __init__(self, node, executor, target: str):
        self.node, self.executor, self.target = node, executor, target
        self._change = node.create_client(ChangeState, f"{target}/change_state")
        self._get = node.create_client(GetState, f"{target}/get_state")

    def _call(self, client, request, timeout: float, what: str):
        deadline = time.monotonic() + timeout
        while not client.service_is_ready():
            if time.monotonic() > deadline:
                raise LifecycleError(f"{self.target}: no lifecycle service after {timeout:.0f} s ({what})")
            self.executor.spin_once(timeout_sec=0.05)
        future = client.call_async(request)
        while not future.done():
            if time.monotonic() > deadline:
                raise LifecycleError(f"{self.target}: {what} not answered within {timeout:.0f} s")
            self.executor.spin_once(timeout_sec=0.05)
        return future.result()

    def state(self, timeout: float = 30.0) -> str:
        return self._call(self._get, GetState.Request(), timeout, "get_state").current_state.label

    def change(self, transition: str, timeout: float = 60.0) -> None:
        """Run one transition; LifecycleError naming the node when it is refused or fails."""
        request = ChangeState.Request()
        request.transition.id = TRANSITIONS[transition]
        if not self._call(self._change, request, timeout, transition).success:
            raise LifecycleError(f"{self.target}: {transition} failed (now {self.state(timeout)}; see its log)")
