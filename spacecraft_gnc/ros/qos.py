"""The suite's QoS profiles, defined once (ARCHITECTURE: latched schedule/reference, reliable streams)."""
from __future__ import annotations

from rclpy.qos import QoSDurabilityPolicy, QoSHistoryPolicy, QoSProfile, QoSReliabilityPolicy


def _profile(depth: int, durability: QoSDurabilityPolicy) -> QoSProfile:
    return QoSProfile(history=QoSHistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=QoSReliabilityPolicy.RELIABLE, durability=durability)


# Schedules and references: the last one stays available to late joiners (latched).
LATCHED = _profile(1, QoSDurabilityPolicy.TRANSIENT_LOCAL)
# A subscriber to a latched topic that must see every message of a burst (still gets the latched one).
LATCHED_INBOX = _profile(100, QoSDurabilityPolicy.TRANSIENT_LOCAL)
# State and torque streams: lock-step needs every message, and a recorder that lags behind the loop must
# still get them (a reliable writer drops samples older than its history depth).
STREAM = _profile(1000, QoSDurabilityPolicy.VOLATILE)
# Status and diagnostics: best to have them all, fine to miss one.
STATUS = _profile(10, QoSDurabilityPolicy.VOLATILE)


def service_qos(depth: int) -> QoSProfile:
    """Reliable, volatile, with a request queue of ``depth`` (a service's server and its clients)."""
    return _profile(depth, QoSDurabilityPolicy.VOLATILE)
