"""Watching a peer through DDS liveliness: who publishes a topic, and whether they are still alive.

The suite's publishers offer AUTOMATIC liveliness with a lease of ``qos.OFFERED_LEASE`` (0.5 s); a watching
subscription (``qos.WATCHED_STREAM`` / ``WATCHED_LATCHED``) requests ``qos.PEER_LEASE`` (1 s). When a
publisher's process dies (even by SIGKILL) its lease runs out and the subscription gets a
``liveliness_changed`` event (measured: 1.00 s after a SIGKILL): :class:`PeerWatch` turns it into the
node's health (``/diagnostics``, at once) naming the lost node and when it noticed
(``peer_<role>_lost_at``, wall-clock seconds since the epoch), and reports the peer back when it returns.

The event's ``*_change`` fields count since the status was last read, and a read can come before the
callback sees it (measured under load: the first event of a matched, live publisher said ``alive_count 1``
with ``alive_count_change 0``): the watch compares the absolute counts with those it saw last, and takes
either the counts' rise or the reported change.
"""
from __future__ import annotations

import time

from rclpy.event_handler import SubscriptionEventCallbacks

from .diagnostics import ERROR, OK, WARN


class PeerWatch:
    """``event_callbacks`` for the subscription of ``topic`` whose publishers are the peer ``role``."""

    def __init__(self, node, topic: str, role: str, severity: int = ERROR):
        self.node, self.topic, self.role, self.severity = node, topic, role, severity
        self.alive, self.not_alive, self.lost, self.publishers = 0, 0, 0, set()
        self.lost_at: float | None = None

    @property
    def event_callbacks(self) -> SubscriptionEventCallbacks:
        return SubscriptionEventCallbacks(liveliness=self._on_liveliness)

    def _publisher_nodes(self) -> set[str]:
        try:
            infos = self.node.get_publishers_info_by_topic(self.node.resolve_topic_name(self.topic))
        except Exception:   # noqa: BLE001  (the graph is unavailable while shutting down)
            return set()
        return {f"{i.node_namespace.rstrip('/')}/{i.node_name}" for i in infos
                if i.node_name != self.node.get_name()}

    def _on_liveliness(self, event) -> None:
        came = event.alive_count_change > 0 or event.alive_count > self.alive
        went = event.not_alive_count_change > 0 or event.not_alive_count > self.not_alive
        self.alive, self.not_alive = int(event.alive_count), int(event.not_alive_count)
        health = self.node.health
        if came:
            self.publishers |= self._publisher_nodes()
            if self.lost_at is not None:
                self.lost_at = None
                health.set(OK, f"{self.role} back on {self.topic}", **{f"peer_{self.role}": "alive"})
            else:
                health.update(**{f"peer_{self.role}": "alive"})
        if went:                                         # one publisher lost (others may be alive)
            self.lost += 1
            self.lost_at = time.monotonic()
            # the graph still lists a killed node for its DDS lease (~20 s): ask it again, in case the
            # alive event came before discovery had named the publisher
            self.publishers |= self._publisher_nodes()
            who = ", ".join(sorted(self.publishers)) or "its publisher"
            self.node.get_logger().error(f"lost {self.role} {who}: no liveliness on {self.topic} for "
                                         f"{event.not_alive_count} lease(s)")
            health.set(self.severity, f"lost {self.role} {who} on {self.topic}",
                       **{f"peer_{self.role}": "lost", f"peer_{self.role}_lost": self.lost,
                          f"peer_{self.role}_nodes": who, f"peer_{self.role}_lost_at": f"{time.time():.3f}"})


__all__ = ["ERROR", "OK", "PeerWatch", "WARN"]
