"""What the ROS graph says about a topic, and the message class of a type name (no rclpy import here).

``infos`` are rclpy ``TopicEndpointInfo`` (``node.get_publishers_info_by_topic``): the endpoint's type
name, offered QoS profile and RIHS01 type hash.
"""
from __future__ import annotations

import importlib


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
