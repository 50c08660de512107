"""foxglove_node under load counts what it drops (docs/foxglove.md, "What the bridge drops").

* Its subscription history: a bridge with a tiny ``queue_depth`` behind bursts on a one-writer topic
  (``state``) and a two-writer topic (``/tf``, as plant and tracker share it). Per topic, the
  ``dropped:<topic>`` it reports on /diagnostics equals what the test published minus what a WebSocket
  client subscribed throughout received, and ``forwarded:<topic>`` what the client received.
* The SDK's per-client backlog: a client that stops reading behind a tiny ``client_backlog``; the SDK drops
  its oldest messages without a count, and the bridge reports that it did (``client_backlog_overflows``).
"""
from __future__ import annotations

import time

import pytest

from support.foxglove_client import FoxgloveClient
from test_foxglove_bridge import start_bridge

pytestmark = pytest.mark.ros

BRIDGE = "foxglove_node"


def _publishers(live):
    """(state publisher, [two /tf publishers on two nodes]) with the suite's QoS, and a message of each."""
    import rclpy
    from geometry_msgs.msg import TransformStamped
    from spacecraft_gnc_msgs.msg import GyrostatState
    from tf2_msgs.msg import TFMessage
    from spacecraft_gnc.ros import names
    from spacecraft_gnc.ros.qos import STREAM, TF
    state = live.node.create_publisher(GyrostatState, names.STATE, STREAM)
    second = rclpy.create_node("tf_second_writer", namespace=names.NAMESPACE, context=live.node.context)
    live.executor.add_node(second)
    tf = [live.node.create_publisher(TFMessage, names.TF, TF), second.create_publisher(TFMessage, names.TF, TF)]
    frames = [TFMessage(transforms=[TransformStamped(child_frame_id=f)]) for f in ("body", "body_reference")]
    return state, tf, GyrostatState(), frames, second


def _publish(state, tf, state_msg, frames, rounds: int, pause: float = 0.0) -> None:
    for k in range(rounds):
        state_msg.step = k
        state.publish(state_msg)
        tf[0].publish(frames[0])
        tf[1].publish(frames[1])
        if pause:
            time.sleep(pause)


def test_dropped_equals_published_minus_received_per_topic(live_node, node_processes):
    bridge, port = start_bridge(node_processes, "-p", "queue_depth:=3", "-p", "client_backlog:=1000000",
                                "-p", "topics:=['state', '/tf']")
    live = live_node("foxglove_drop_test", [bridge])
    state, tf, state_msg, frames, second = _publishers(live)
    ws = FoxgloveClient("127.0.0.1", port)
    try:
        channels = {t: ws.wait_for_channel(t)["id"] for t in ("/gnc/state", "/tf")}
        ws.run()
        for cid in channels.values():
            ws.subscribe(cid)
        live.spin_until(lambda: live.values(BRIDGE).get("clients") == "1"
                        and int(live.values(BRIDGE).get("publishers:/tf", 0)) == 2
                        and int(live.values(BRIDGE).get("publishers:/gnc/state", 0)) == 1, 30,
                        "the bridge to match the client and the three writers")
        head, burst, tail = 5, 20000, 20
        _publish(state, tf, state_msg, frames, head, pause=0.05)  # slowly: each writer's first is taken
        _publish(state, tf, state_msg, frames, burst)             # far faster than the bridge takes them
        _publish(state, tf, state_msg, frames, tail, pause=0.05)  # then slowly: the last ones all arrive
        n = head + burst + tail
        published = {"/gnc/state": n, "/tf": 2 * n}

        def settled():
            v = live.values(BRIDGE)
            return all(int(v.get(f"received:{t}", 0)) + int(v.get(f"dropped:{t}", 0)) == n
                       for t, n in published.items())
        live.spin_until(settled, 60, lambda: f"the bridge's counts to add up: {live.values(BRIDGE)}")
        time.sleep(1.0)                                           # the client's last frames
        v = live.values(BRIDGE)
        for topic, n in published.items():
            got = len(ws.received(channels[topic]))
            dropped = int(v[f"dropped:{topic}"])
            print(f"{topic}: published {n}, received by the client {got}, dropped (reported) {dropped}")
            assert dropped > 0, f"{topic}: the load dropped nothing; the test shows nothing"
            assert dropped == n - got, (topic, n, got, v)
            assert int(v[f"forwarded:{topic}"]) == got
        assert ws.error is None
    finally:
        ws.close()
        second.destroy_node()
    node_processes.stop_all()
    text = bridge.log_text()
    assert "before forwarding them" in text and f"dropped {v['dropped']}" in text, text[-3000:]


def test_a_client_backlog_overflow_is_reported(live_node, node_processes):
    bridge, port = start_bridge(node_processes, "-p", "client_backlog:=16", "-p", "topics:=['state', '/tf']")
    live = live_node("foxglove_backlog_test", [bridge])
    state, tf, state_msg, frames, second = _publishers(live)
    ws = FoxgloveClient("127.0.0.1", port)
    try:
        cid = ws.wait_for_channel("/tf")["id"]
        ws.subscribe(cid)                                         # and then never reads
        live.spin_until(lambda: live.values(BRIDGE).get("clients") == "1"
                        and int(live.values(BRIDGE).get("publishers:/tf", 0)) == 2, 30,
                        "the bridge to count the client and match the writers")
        from geometry_msgs.msg import TransformStamped
        big = [type(frames[0])(transforms=[TransformStamped(child_frame_id=f"frame{i}") for i in range(300)])] * 2
        _publish(state, tf, state_msg, big, 600, pause=0.001)    # ~40 kB each: the socket fills, then the
                                                                 # SDK's outbox of 16
        live.spin_until(lambda: int(live.values(BRIDGE).get("client_backlog_overflows", 0)) >= 1, 30,
                        lambda: f"the bridge to report the overflow: {live.values(BRIDGE)}")
    finally:
        ws.close()
        second.destroy_node()
    node_processes.stop_all()
    assert "backlog of 16 messages overflowed" in bridge.log_text(), bridge.log_text()[-3000:]
