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

A peer stopped cleanly (SIGTERM, Ctrl-C) deletes its writers instead of letting their lease run out: the
alive count falls and the not-alive count does not rise. That is reported too, as ``stopped`` (the node's
own severity for the peer, and the same ``peer_<role>_lost_at``), at once rather than after a lease. The
report names the publishers the graph no longer lists when it can (a clean stop leaves the graph at
once); after a SIGKILL the graph keeps the dead node for its DDS lease (~20 s), and the report names the
publishers it has seen, the watcher itself and nodes the graph had not named yet left out.
"""
from __future__ import annotations

import time

from rclpy.event_handler import SubscriptionEventCallbacks

from .diagnostics import ERROR, OK, WARN

UNNAMED = "_NODE_NAME_UNKNOWN_"    # a publisher the graph has not named yet (rmw's placeholder)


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
                if i.node_name != self.node.get_name() and UNNAMED not in i.node_name}

    def _on_liveliness(self, event) -> None:
        alive, not_alive = int(event.alive_count), int(event.not_alive_count)
        came = event.alive_count_change > 0 or alive > self.alive
        went = event.not_alive_count_change > 0 or not_alive > self.not_alive
        left = not went and (event.alive_count_change < 0 or alive < self.alive)   # a clean stop
        self.alive, self.not_alive = alive, not_alive
        health = self.node.health
        if came:
            self.publishers |= self._publisher_nodes()
            if self.lost_at is not None:
                self.lost_at = None
                health.set(OK, f"{self.role} back on {self.topic}", **{f"peer_{self.role}": "alive"})
            else:
                health.update(**{f"peer_{self.role}": "alive"})
        if went or left:                                  # one publisher lost (others may be alive)
            self.lost += 1
            self.lost_at = time.monotonic()
            now = self._publisher_nodes()
            gone = self.publishers - now                  # what the graph no longer lists (a clean stop)
            # the graph still lists a killed node for its DDS lease (~20 s): ask it again, in case the
            # alive event came before discovery had named the publisher
            self.publishers = now if gone else self.publishers | now
            who = ", ".join(sorted(gone or self.publishers)) or "its publisher"
            if went:
                what = f"no liveliness on {self.topic} for {not_alive} lease(s)"
                state, headline = "lost", f"lost {self.role} {who} on {self.topic}"
            else:
                what = f"its writer on {self.topic} was deleted (a clean shutdown)"
                state, headline = "stopped", f"lost {self.role} {who}: stopped, left {self.topic}"
            self.node.get_logger().error(f"lost {self.role} {who}: {what}")
            health.set(self.severity, headline,
                       **{f"peer_{self.role}": state, f"peer_{self.role}_lost": self.lost,
                          f"peer_{self.role}_nodes": who, f"peer_{self.role}_lost_at": f"{time.time():.3f}"})


def offer_alive(node):
    """``~/alive`` for ``node``'s watchers: a publisher that never publishes (AUTOMATIC liveliness with
    the suite's lease asserts it while the process lives; ``names.ALIVE``)."""
    from std_msgs.msg import Empty
    from . import names, qos
    return node.create_publisher(Empty, names.ALIVE, qos.ALIVE)


def watch_alive(node, watched, severity: int = WARN) -> list[PeerWatch]:
    """A PeerWatch (role: the node's name) on the ``~/alive`` of each node in ``watched``: its loss is
    named on ``node``'s /diagnostics as the loop's peers' are (``peer_<node name>``)."""
    from std_msgs.msg import Empty
    from . import names, qos
    subscribe = getattr(node, "subscription", None) or node.create_subscription   # a managed node's: gone at cleanup
    watches = []
    for name in watched:
        if name == node.get_name():
            continue
        watch = PeerWatch(node, names.alive_topic(name), name, severity)
        subscribe(Empty, names.alive_topic(name), lambda _msg: None, qos.WATCHED_ALIVE,
                  event_callbacks=watch.event_callbacks)
        watches.append(watch)
    return watches


__all__ = ["ERROR", "OK", "PeerWatch", "WARN", "offer_alive", "watch_alive"]
