"""Every message and service of spacecraft_gnc_msgs round-trips through real rclpy, field by field."""
from __future__ import annotations

import random

import pytest

from support.ros_helpers import assert_same_fields, random_message, spin_until

pytestmark = pytest.mark.ros

MESSAGES = ["AttitudeTarget", "GyrostatState", "PlannerStatus", "PointingSchedule",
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
    sent = random_message(cls, random.Random(hash(name) & 0xFFFF))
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
