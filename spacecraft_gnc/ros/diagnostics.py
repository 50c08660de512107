"""Health on ``/diagnostics`` (``diagnostic_msgs/DiagnosticArray``) for every node of the suite.

:class:`Health` keeps one ``DiagnosticStatus`` per node (name ``<node's fully qualified name>``,
hardware_id ``spacecraft_gnc``): a level, a message and named key-values. It publishes once a second on
the steady clock (so a stalled ``/clock`` never silences it) and at once whenever the level or the message
changes. Stamps come from ``stamp()``: the node's clock by default (simulated time under use_sim_time);
the plant passes its own simulated time.
"""
from __future__ import annotations

import threading
from typing import Callable

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType

from . import names
from .qos import DIAGNOSTICS

OK, WARN, ERROR, STALE = (DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR,
                          DiagnosticStatus.STALE)
LEVEL_NAMES = {OK: "OK", WARN: "WARN", ERROR: "ERROR", STALE: "STALE"}
PERIOD = 1.0   # [s]


def _text(value) -> str:
    if isinstance(value, float):
        return f"{value:.9g}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_text(v) for v in value) + "]"
    return str(value)


class Health:
    """One node's diagnostic status: ``set(level, message)``, ``update(**values)``; see the module doc."""

    def __init__(self, node, stamp: Callable | None = None, period: float = PERIOD):
        self._node = node
        self._stamp = stamp or (lambda: node.get_clock().now().to_msg())
        self._lock = threading.Lock()
        self.level, self.message = OK, "starting"
        self.values: dict[str, str] = {}
        self.published = 0
        self._pub = node.create_publisher(DiagnosticArray, names.DIAGNOSTICS, DIAGNOSTICS)
        self._timer = node.create_timer(period, self.publish, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def set(self, level: int, message: str, **values) -> None:
        """Set the level and message (publishes at once when either changed) and any key-values."""
        with self._lock:
            changed = (level, message) != (self.level, self.message)
            self.level, self.message = level, message
            self.values.update({k: _text(v) for k, v in values.items()})
        if changed:
            self.publish()

    def update(self, **values) -> None:
        """Set key-values (published with the next periodic message)."""
        with self._lock:
            self.values.update({k: _text(v) for k, v in values.items()})

    def status(self) -> DiagnosticStatus:
        with self._lock:
            return DiagnosticStatus(level=self.level, name=self._node.get_fully_qualified_name(),
                                    message=self.message, hardware_id="spacecraft_gnc",
                                    values=[KeyValue(key=k, value=v) for k, v in self.values.items()])

    def publish(self) -> None:
        try:
            msg = DiagnosticArray(status=[self.status()])
            msg.header.stamp = self._stamp()
            self._pub.publish(msg)
            self.published += 1
        except Exception:   # noqa: BLE001  (the context is shutting down: nothing to report to)
            pass


def status_values(status) -> dict[str, str]:
    """``{key: value}`` of a DiagnosticStatus (for clients and tests)."""
    return {kv.key: kv.value for kv in status.values}
