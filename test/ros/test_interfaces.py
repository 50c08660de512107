"""Every message and service of spacecraft_gnc_msgs round-trips through real rclpy, field by field."""
from __future__ import annotations

import random

import numpy as np
import pytest

from support.ros_helpers import spin_until

pytestmark = pytest.mark.ros

MESSAGES = ["AttitudeTarget", "GyrostatState", "PlannerStatus", "PointingSchedule",
            "ReferenceTrajectory", "RotorTorque", "TrackingError"]
SERVICES = ["EstimateSlew", "SolveTransfer"]

_INT_RANGES = {"uint8": (0, 255), "uint16": (0, 65535), "uint32": (0, 2**32 - 1), "uint64": (0, 2**63),
               "int8": (-128, 127), "int16": (-2**15, 2**15 - 1), "int32": (-2**31, 2**31 - 1),
               "int64": (-2**62, 2**62), "octet": (0, 255), "byte": (0, 255), "char": (0, 255)}


def _value(rng: random.Random, typ: str):
    if typ in ("double", "float64"):
        return rng.uniform(-1e3, 1e3)
    if typ in ("float", "float32"):
        return float(np.float32(rng.uniform(-1e3, 1e3)))
    if typ == "boolean":
        return rng.random() < 0.5
    if typ == "string":
        return "".join(rng.choice("abcxyz-/ 0123456789") for _ in range(rng.randint(0, 12)))
    if typ in _INT_RANGES:
        lo, hi = _INT_RANGES[typ]
        return rng.randint(lo, hi)
    raise KeyError(typ)


def fill(msg, rng: random.Random, depth: int = 0):
    """Set every field of ``msg`` to a random value (recursively, arrays of 0-3 nested messages)."""
    from rosidl_parser.definition import (AbstractNestedType, Array, BasicType,
                                          NamespacedType, AbstractString)
    for name, slot_type in zip(msg.get_fields_and_field_types(), msg.SLOT_TYPES):
        if isinstance(slot_type, AbstractNestedType):
            n = slot_type.size if isinstance(slot_type, Array) else rng.randint(1, 3 if depth < 2 else 1)
            inner = slot_type.value_type
            if isinstance(inner, NamespacedType):
                cls = _msg_class(inner)
                values = [fill(cls(), rng, depth + 1) for _ in range(n)]
            else:
                values = [_value(rng, inner.typename if isinstance(inner, BasicType) else "string")
                          for _ in range(n)]
            setattr(msg, name, values)
        elif isinstance(slot_type, NamespacedType):
            setattr(msg, name, fill(_msg_class(slot_type)(), rng, depth + 1))
        elif isinstance(slot_type, AbstractString):
            setattr(msg, name, _value(rng, "string"))
        else:
            setattr(msg, name, _value(rng, slot_type.typename))
    return msg


def _msg_class(ns_type):
    import importlib
    module = importlib.import_module(".".join(ns_type.namespaces))
    return getattr(module, ns_type.name)


def assert_fields_equal(a, b, path="msg"):
    assert type(a) is type(b), path
    for name in a.get_fields_and_field_types():
        va, vb = getattr(a, name), getattr(b, name)
        where = f"{path}.{name}"
        if hasattr(va, "get_fields_and_field_types"):
            assert_fields_equal(va, vb, where)
        elif isinstance(va, (list, tuple)) and va and hasattr(va[0], "get_fields_and_field_types"):
            assert len(va) == len(vb), where
            for i, (ea, eb) in enumerate(zip(va, vb)):
                assert_fields_equal(ea, eb, f"{where}[{i}]")
        else:
            assert np.array_equal(np.asarray(va), np.asarray(vb)), f"{where}: {va!r} != {vb!r}"


def _fields_present(msg) -> int:
    return len(msg.get_fields_and_field_types())


@pytest.mark.parametrize("name", MESSAGES)
def test_message_roundtrip(ros_context, name):
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    import spacecraft_gnc_msgs.msg as msgs
    from spacecraft_gnc.ros.qos import LATCHED

    cls = getattr(msgs, name)
    sent = fill(cls(), random.Random(hash(name) & 0xFFFF))
    assert _fields_present(sent) > 0
    received = []
    node = rclpy.create_node(f"roundtrip_{name.lower()}", context=ros_context)
    pub = node.create_publisher(cls, f"/test/{name}", LATCHED)
    node.create_subscription(cls, f"/test/{name}", received.append, LATCHED)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    try:
        pub.publish(sent)
        spin_until(executor, lambda: received, timeout=15, what=f"{name} to arrive")
        assert_fields_equal(sent, received[0])
        # and the arrival is a different object (it crossed the middleware, not a reference)
        assert received[0] is not sent
    finally:
        executor.shutdown()
        node.destroy_node()


@pytest.mark.parametrize("name", SERVICES)
def test_service_roundtrip(ros_context, name):
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    import spacecraft_gnc_msgs.srv as srvs

    cls = getattr(srvs, name)
    rng = random.Random(len(name))
    request = fill(cls.Request(), rng)
    response = fill(cls.Response(), rng)
    seen_requests = []

    def handle(req, resp):
        seen_requests.append(req)
        for field_name in resp.get_fields_and_field_types():
            setattr(resp, field_name, getattr(response, field_name))
        return resp

    node = rclpy.create_node(f"roundtrip_{name.lower()}", context=ros_context)
    node.create_service(cls, f"/test/{name}", handle)
    client = node.create_client(cls, f"/test/{name}")
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    try:
        spin_until(executor, lambda: client.service_is_ready(), timeout=15, what="the service")
        future = client.call_async(request)
        spin_until(executor, future.done, timeout=15, what=f"{name} response")
        assert_fields_equal(request, seen_requests[0], "request")
        assert_fields_equal(response, future.result(), "response")
    finally:
        executor.shutdown()
        node.destroy_node()
