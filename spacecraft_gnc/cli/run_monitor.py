"""The ROS node of a ``gnc demo`` run (lock-step or real-time): one context of its own, one node in the
suite's namespace, one executor, and the lifecycle clients of the managed nodes.

:class:`RunMonitor` is a context manager; a run's monitor (``demo_runner.Monitor``,
``demo_realtime.RealtimeMonitor``) names its node (``NODE_NAME``) and makes its subscriptions and
publishers in :meth:`RunMonitor.setup`. Leaving the ``with`` block shuts the executor down, destroys the
node and the context, whatever happened inside.
"""
from __future__ import annotations

from ..ros import names


class RunMonitor:
    NODE_NAME = "run_monitor"

    def __enter__(self):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(self.NODE_NAME, namespace=names.NAMESPACE, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        try:
            self.setup()
        except BaseException:
            self._close()
            raise
        self.executor.add_node(self.node)
        return self

    def setup(self) -> None:
        """The monitor's subscriptions and publishers (the node exists; it is not spun yet)."""

    def __exit__(self, *exc):
        self._close()
        return False

    def _close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()

    def _lifecycle(self, node_name: str):
        from ..ros.lifecycle_client import LifecycleClient
        return LifecycleClient(self.node, self.executor, names.absolute(node_name))

    def deactivate(self, managed) -> None:
        """Deactivate ``managed`` in reverse order (the last one brought up first)."""
        for name in reversed(tuple(managed)):
            self._lifecycle(name).change("deactivate")
