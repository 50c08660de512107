"""Every message and service of spacecraft_gnc_msgs round-trips through real rclpy, field by field; and,
fuzzed (hypothesis, derandomized), every message's CDR bytes come back equal, field by field, from rclpy's
deserializer and from a bag read by both readers (rosbags, mcap + mcap-ros2-support)."""
from __future__ import annotations

import random
import zlib

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from support.ros_helpers import assert_same_fields, random_message, spin_until

pytestmark = pytest.mark.ros

MESSAGES = ["AttitudeTarget", "GyrostatState", "PlannerStatus", "PlantStatus", "PointingSchedule",
            "ReferenceTrajectory", "RotorTorque", "TrackingError"]
SERVICES = ["EstimateSlew", "SolveTransfer"]


def _fields_present(msg) -> int:
    return len(msg.get_fields_and_field_types())


@pytest.mark.parametrize("name", MESSAGES)
def test_message_roundtrip(ros_context, name):
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    import spacecraft_gnc_msgs.msg as msgs
    from spacecraft_gnc.ros.qos import LATCHED

    cls = getattr(msgs, name)
    sent = random_message(cls, random.Random(zlib.crc32(name.encode())))   # str hash is salted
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
        assert_same_fields(sent, received[0], same_type=True)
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
    request = random_message(cls.Request, rng)
    response = random_message(cls.Response, rng)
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
        assert_same_fields(request, seen_requests[0], "request", same_type=True)
        assert_same_fields(response, future.result(), "response", same_type=True)
    finally:
        executor.shutdown()
        node.destroy_node()


# --- fuzz: serialize -> deserialize, every field equal --------------------------------------------------

_INT_RANGES = {"int8": 8, "int16": 16, "int32": 32, "int64": 64}
# Text without NUL (rosidl strings are C strings) and without lone surrogates (not UTF-8).
_TEXT = st.text(st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00"), max_size=24)


def _class_of(namespaced_type):
    import importlib
    return getattr(importlib.import_module(".".join(namespaced_type.namespaces)), namespaced_type.name)


def _value_strategy(slot, depth: int):
    """Any value of one IDL slot: the whole range of its type (floats: finite and infinite; no NaN, which
    is never equal to itself and is checked in test_bag's round trip)."""
    from rosidl_parser.definition import AbstractNestedType, AbstractString, Array, BoundedSequence, NamespacedType
    if isinstance(slot, NamespacedType):
        return message_strategy(_class_of(slot), depth + 1)
    if isinstance(slot, AbstractNestedType):
        inner = _value_strategy(slot.value_type, depth)
        if isinstance(slot, Array):
            return st.lists(inner, min_size=slot.size, max_size=slot.size)
        high = slot.maximum_size if isinstance(slot, BoundedSequence) else (3 if depth < 2 else 1)
        return st.lists(inner, max_size=high)
    if isinstance(slot, AbstractString):
        return _TEXT
    name = slot.typename
    if name in ("double", "float64"):
        return st.floats(allow_nan=False, width=64)
    if name in ("float", "float32"):
        return st.floats(allow_nan=False, width=32)
    if name == "boolean":
        return st.booleans()
    if name in ("octet", "byte"):
        return st.binary(min_size=1, max_size=1)
    if name in ("uint8", "char"):
        return st.integers(0, 255)
    if name.startswith("uint"):
        return st.integers(0, 2 ** int(name[4:]) - 1)
    bits = _INT_RANGES[name]
    return st.integers(-2 ** (bits - 1), 2 ** (bits - 1) - 1)


def message_strategy(cls, depth: int = 0):
    """Instances of the rclpy message class ``cls`` with every field drawn by hypothesis."""
    fields = {name: _value_strategy(slot, depth)
              for name, slot in zip(cls.get_fields_and_field_types(), cls.SLOT_TYPES)}
    return st.fixed_dictionaries(fields).map(lambda values: cls(**values))


@pytest.fixture(scope="module")
def typestore():
    from spacecraft_gnc import bag as B
    return B.make_typestore()


class _RawLoop:
    """One in-process publisher and raw subscriber of ``cls``: the CDR bytes exactly as DDS delivers them
    (what the recorder writes). rclpy's ``serialize_message`` is not that: for a message with primitive
    sequences (ReferenceTrajectory) it returns 16 bytes more than it serialized (uninitialized), which
    rosbags' deserializer refuses ("CDR message size mismatch"); DDS carries the exact length."""

    def __init__(self, context, cls, name: str):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from spacecraft_gnc.ros.qos import STREAM
        self.node = rclpy.create_node(f"fuzz_{name.lower()}", context=context)
        self.received: list[bytes] = []
        self.pub = self.node.create_publisher(cls, f"/test/fuzz_{name.lower()}", STREAM)
        self.node.create_subscription(cls, f"/test/fuzz_{name.lower()}", self.received.append, STREAM, raw=True)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        spin_until(self.executor, lambda: self.pub.get_subscription_count() > 0, timeout=15,
                   what="the fuzz subscription")

    def carry(self, msg) -> bytes:
        self.received.clear()
        self.pub.publish(msg)
        spin_until(self.executor, lambda: self.received, timeout=10, what="the fuzzed message")
        return bytes(self.received[0])

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()


@pytest.mark.parametrize("name", MESSAGES)
def test_fuzzed_messages_round_trip_field_by_field(name, ros_context, typestore, tmp_path_factory):
    """Hypothesis-drawn messages (seeded: derandomize) -> rclpy serialize -> rclpy deserialize, and -> DDS ->
    the raw CDR bytes -> rclpy, rosbags, and a bag read by both readers: every field equal to what was
    sent (ros_helpers.assert_same_fields), not merely "no exception"."""
    import spacecraft_gnc_msgs.msg as msgs
    from rclpy.serialization import deserialize_message, serialize_message
    from spacecraft_gnc import bag as B
    cls = getattr(msgs, name)
    msgtype = f"spacecraft_gnc_msgs/msg/{name}"
    loop = _RawLoop(ros_context, cls, name)

    @settings(max_examples=20, deadline=None, derandomize=True, database=None,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
    @given(sent=message_strategy(cls))
    def round_trip(sent):
        assert_same_fields(sent, deserialize_message(serialize_message(sent), cls), "rclpy", same_type=True)
        data = loop.carry(sent)
        assert_same_fields(sent, deserialize_message(data, cls), "dds, rclpy", same_type=True)
        assert_same_fields(sent, typestore.deserialize_cdr(data, msgtype), "dds, rosbags")
        bag = tmp_path_factory.mktemp(name.lower()) / "bag"
        with B.BagWriter(bag, typestore) as writer:
            writer.add_topic("/fuzz", msgtype)
            writer.write("/fuzz", 1, data)
        (_, first), = B.read_run(bag)["/fuzz"]
        (_, second), = B.read_run_mcap(bag)["/fuzz"]
        assert_same_fields(sent, first, "bag, rosbags")
        assert_same_fields(sent, second, "bag, mcap")

    try:
        round_trip()
    finally:
        loop.close()
