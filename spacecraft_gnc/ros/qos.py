"""The suite's QoS profiles, all built here (ARCHITECTURE: latched schedule/reference, reliable streams).

The named profiles are what the nodes publish and subscribe with; :func:`recorder_qos` and
:func:`matching_qos` are the recorder's subscriptions (to a suite topic before any publisher exists, and to
a topic found in the graph), :func:`offered_fields` reads a publisher's offered profile as the plain rmw
values a bag stores (``spacecraft_gnc.bag.make_qos``).
"""
from __future__ import annotations

from rclpy.duration import Duration
from rclpy.qos import (QoSDurabilityPolicy, QoSHistoryPolicy, QoSLivelinessPolicy, QoSProfile,
                       QoSReliabilityPolicy)

from . import names

#: Liveliness lease the suite's publishers offer (AUTOMATIC: asserted by the DDS participant, not by the
#: Python executor), and the lease a peer watching them requests: a killed publisher is noticed by its
#: watchers within about PEER_LEASE (a liveliness_changed event), well inside the 2 s docs/reliability.md states.
OFFERED_LEASE = 0.5   # [s]
PEER_LEASE = 1.0      # [s]


def _profile(depth: int, durability: QoSDurabilityPolicy,
             reliability: QoSReliabilityPolicy = QoSReliabilityPolicy.RELIABLE, lease: float | None = None
             ) -> QoSProfile:
    extra = {} if lease is None else {"liveliness": QoSLivelinessPolicy.AUTOMATIC,
                                      "liveliness_lease_duration": Duration(seconds=lease)}
    return QoSProfile(history=QoSHistoryPolicy.KEEP_LAST, depth=depth, reliability=reliability,
                      durability=durability, **extra)


# Schedules and references: the last one stays available to late joiners (latched).
LATCHED = _profile(1, QoSDurabilityPolicy.TRANSIENT_LOCAL, lease=OFFERED_LEASE)
# A subscriber to a latched topic that must see every message of a burst (still gets the latched one).
LATCHED_INBOX = _profile(100, QoSDurabilityPolicy.TRANSIENT_LOCAL)
# State and torque streams: lock-step needs every message, and a recorder that lags behind the loop must
# still get them (a reliable writer drops samples older than its history depth).
STREAM = _profile(1000, QoSDurabilityPolicy.VOLATILE, lease=OFFERED_LEASE)
# /tf, as tf2_ros' broadcaster offers it (RELIABLE, VOLATILE, KEEP_LAST) so tf2 listeners, RViz and Foxglove
# match; depth 1000 rather than tf2_ros' 100, as STREAM, so a recorder that lags the lock-step loop still
# gets every transform. No liveliness lease: nobody watches the transforms' publishers.
TF = _profile(1000, QoSDurabilityPolicy.VOLATILE)
# /tf_static, as tf2_ros' static broadcaster offers it: RELIABLE, TRANSIENT_LOCAL, depth 1 (one message with
# every fixed transform, kept for late joiners).
TF_STATIC = _profile(1, QoSDurabilityPolicy.TRANSIENT_LOCAL)
# What a peer subscribes with when it watches the publisher's liveliness (tracker <-> plant, the
# reference's planner). It accepts only publishers offering a lease of at most PEER_LEASE: the suite's own.
WATCHED_STREAM = _profile(1000, QoSDurabilityPolicy.VOLATILE, lease=PEER_LEASE)
WATCHED_LATCHED = _profile(1, QoSDurabilityPolicy.TRANSIENT_LOCAL, lease=PEER_LEASE)
# ~/alive (names.ALIVE): no message is ever sent; only the writer's liveliness matters
ALIVE = _profile(1, QoSDurabilityPolicy.VOLATILE, lease=OFFERED_LEASE)
WATCHED_ALIVE = _profile(1, QoSDurabilityPolicy.VOLATILE, lease=PEER_LEASE)
# Status: best to have them all, fine to miss one (what a status subscriber asks for).
STATUS = _profile(100, QoSDurabilityPolicy.VOLATILE)     # a burst of 100 schedules keeps every status
# What the planner publishes its status with: every message of a solve stays available to a subscriber that
# matches late (a recorder's TRANSIENT_LOCAL subscription gets the SOLVING reports sent before discovery had
# matched it; lifecycle publishers exist from configure, their readers appear with discovery's delay);
# volatile STATUS subscribers are compatible.
LATCHED_STATUS = _profile(100, QoSDurabilityPolicy.TRANSIENT_LOCAL)
# The tracker's designs (each one it flies, once): every one stays available to a subscriber that matches
# late, so a recording started after the first design still holds all of a run's (a recorder subscribes
# TRANSIENT_LOCAL to the latched topics).
DESIGNS = _profile(100, QoSDurabilityPolicy.TRANSIENT_LOCAL, lease=OFFERED_LEASE)
# /diagnostics: as STATUS, but the last ten stay available to a subscriber that asks for them (a recorder,
# subscribing TRANSIENT_LOCAL, gets the first reports a node sends before discovery has matched them);
# volatile subscribers (diagnostic_aggregator, Foxglove) are compatible.
DIAGNOSTICS = _profile(10, QoSDurabilityPolicy.TRANSIENT_LOCAL)

#: The suite's topics published TRANSIENT_LOCAL (relative names): LATCHED (depth 1), LATCHED_STATUS,
#: DIAGNOSTICS and DESIGNS (a history); the others are published RELIABLE + VOLATILE.
LATCHED_TOPICS = frozenset({names.SCHEDULE, names.REFERENCE, names.PLANT_STATUS, names.DIAGNOSTICS,
                            names.PLANNER_STATUS, names.WHEEL_STATUS, names.TF_STATIC, names.TRACKER_DESIGN})


def service_qos(depth: int) -> QoSProfile:
    """Reliable, volatile, with a request queue of ``depth`` (a service's server and its clients)."""
    return _profile(depth, QoSDurabilityPolicy.VOLATILE)


# -- the recorder's subscriptions ---------------------------------------------------------------------------
#: Suite topics with several publishers per satellite, and how many: a subscriber's history (KEEP_LAST) fills
#: that many times faster, so the recorder keeps that many times its queue_depth of them (/tf: plant and
#: tracker each send one transform per step; with the depth of one the recorder lost 26 of 12,001 during a
#: ~1.5-s stall in which no single-publisher stream lost any).
PUBLISHERS_PER_TOPIC = {names.TF: 2}


def recorder_qos(topic: str, depth: int) -> QoSProfile:
    """A subscription to one of the suite's topics made before its publisher exists: RELIABLE, and
    TRANSIENT_LOCAL for a latched topic (a message latched before the subscription is still delivered);
    ``depth`` per publisher (:data:`PUBLISHERS_PER_TOPIC`)."""
    latched = names.relative(topic) in LATCHED_TOPICS
    depth *= PUBLISHERS_PER_TOPIC.get(names.relative(topic), 1)
    return _profile(depth, QoSDurabilityPolicy.TRANSIENT_LOCAL if latched else QoSDurabilityPolicy.VOLATILE)


def matching_qos(infos, depth: int) -> QoSProfile:
    """A subscription compatible with every offered profile (``infos``: the publishers' TopicEndpointInfo):
    TRANSIENT_LOCAL when every publisher is latched, RELIABLE when every one is reliable."""
    offered = [i.qos_profile for i in infos]
    latched = bool(offered) and all(q.durability == QoSDurabilityPolicy.TRANSIENT_LOCAL for q in offered)
    reliable = bool(offered) and all(q.reliability == QoSReliabilityPolicy.RELIABLE for q in offered)
    return _profile(depth, QoSDurabilityPolicy.TRANSIENT_LOCAL if latched else QoSDurabilityPolicy.VOLATILE,
                    QoSReliabilityPolicy.RELIABLE if reliable else QoSReliabilityPolicy.BEST_EFFORT)


# -- offered profiles as data -------------------------------------------------------------------------------
def _duration_ns(duration) -> int | None:
    """rclpy Duration -> ns; None when infinite (rmw's 'infinite' is the maximal value)."""
    from rclpy.duration import Infinite
    if duration == Infinite:
        return None
    ns = int(duration.nanoseconds)
    return None if ns >= (2**63 - 1) else ns


def offered_fields(profile: QoSProfile) -> dict:
    """A publisher's offered profile as the rmw enum values and durations in ns (None = infinite): the
    keyword arguments of ``spacecraft_gnc.bag.make_qos``."""
    return {"history": int(profile.history), "depth": int(profile.depth),
            "reliability": int(profile.reliability), "durability": int(profile.durability),
            "liveliness": int(profile.liveliness), "deadline_ns": _duration_ns(profile.deadline),
            "lifespan_ns": _duration_ns(profile.lifespan),
            "lease_ns": _duration_ns(profile.liveliness_lease_duration),
            "avoid_ros_namespace_conventions": bool(profile.avoid_ros_namespace_conventions)}
