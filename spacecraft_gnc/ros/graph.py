"""What the ROS graph says about a topic, and the message class of a type name (no rclpy import here).

``infos`` are rclpy ``TopicEndpointInfo`` (``node.get_publishers_info_by_topic``): the endpoint's type
name, offered QoS profile and RIHS01 type hash.
"""
from __future__ import annotations

import importlib

from .params import ParamError


def message_class(msgtype: str):
    """``pkg/msg/Name`` -> the generated Python class (a subscription needs its type support, even raw)."""
    parts = msgtype.split("/")
    if len(parts) != 3:
        raise ImportError(f"type {msgtype!r} is not pkg/msg/Name")
    return getattr(importlib.import_module(f"{parts[0]}.{parts[1]}"), parts[2])


def publishers(node, topic: str, msgtype: str) -> list:
    """The publishers of ``topic`` that publish ``msgtype``."""
    return [i for i in node.get_publishers_info_by_topic(topic) if i.topic_type == msgtype]


def type_hash(infos) -> str | None:
    """The first RIHS01 (version 1) type hash the endpoints report, as text; None when none does."""
    for info in infos:
        h = info.topic_type_hash
        if getattr(h, "version", -1) == 1:
            return str(h)
    return None


def resolve_topics(node, topics) -> dict[str, str]:
    """``{resolved name: name as given}`` for a ``topics`` parameter (the recorder's, the bridge's): relative
    names in the node's namespace, remappings applied; ParamError naming the parameter."""
    if not topics:
        raise ParamError("parameter topics: empty; give at least one topic to record")
    resolved: dict[str, str] = {}
    for topic in topics:
        if not isinstance(topic, str) or not topic.strip():
            raise ParamError(f"parameter topics: {topic!r} is not a topic name")
        try:
            name = node.resolve_topic_name(topic.strip())
        except Exception as exc:  # noqa: BLE001  (rclpy raises several kinds for invalid names)
            raise ParamError(f"parameter topics: {topic!r} is not a valid topic name ({exc})") from None
        if name in resolved:
            raise ParamError(f"parameter topics: {topic!r} is listed twice")
        resolved[name] = topic.strip()
    return resolved
