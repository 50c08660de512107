"""foxglove_node serves the Foxglove WebSocket protocol v1 under both of its names: viewers that offer only
``foxglove.websocket.v1`` (older Lichtblick releases, ``@foxglove/ws-protocol`` 0.8's ``FoxgloveClient``
out of the box) get the run as the SDK's own ``foxglove.sdk.v1`` clients do (``service.subprotocol_proxy``
in front of the foxglove-sdk server, which knows only the new name).

Two clients: the project's stdlib client (``support.foxglove_client``) told to offer one name, and the
ws-protocol 0.8 client itself under Node (``support/ws_protocol_client.cjs``; the npm packages are
installed once under ``build/npm-ws-protocol``).
"""
from __future__ import annotations

import base64
import json
import os
import shutil
import subprocess
import time
from pathlib import Path

import pytest

from support.contract import ContractClient
from support.foxglove_client import FoxgloveClient, ProtocolError
from support.ros_helpers import assert_same_fields
from test_foxglove_bridge import start_bridge

pytestmark = pytest.mark.ros

ROOT = Path(__file__).resolve().parents[2]
NPM_PREFIX = ROOT / "build" / "npm-ws-protocol"
NPM_PACKAGES = ("@foxglove/ws-protocol@0.8.0", "ws@8.18.3")
CLIENT_SCRIPT = ROOT / "test" / "support" / "ws_protocol_client.cjs"
PROBE = "/gnc/probe_pose"


@pytest.fixture
def client(ros_context):
    c = ContractClient(ros_context, name="foxglove_subprotocol_client")
    yield c
    c.close()


@pytest.fixture(scope="module")
def ws_protocol_modules() -> Path:
    """node_modules with @foxglove/ws-protocol 0.8.0 and ws (npm install, once per checkout)."""
    if shutil.which("node") is None or shutil.which("npm") is None:
        pytest.skip("node and npm are not installed")
    modules = NPM_PREFIX / "node_modules"
    if not (modules / "@foxglove" / "ws-protocol" / "package.json").exists() or not (modules / "ws").exists():
        NPM_PREFIX.mkdir(parents=True, exist_ok=True)
        done = subprocess.run(["npm", "install", "--prefix", str(NPM_PREFIX), "--no-audit", "--no-fund",
                               "--no-save", "--loglevel", "error", *NPM_PACKAGES],
                              capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, f"npm install {' '.join(NPM_PACKAGES)} failed:\n{done.stderr[-2000:]}"
    version = json.loads((modules / "@foxglove" / "ws-protocol" / "package.json").read_text())["version"]
    assert version == "0.8.0", version
    return modules


def probe(client):
    from geometry_msgs.msg import PoseStamped
    pub = client.node.create_publisher(PoseStamped, "probe_pose", 10)
    pose = PoseStamped()
    pose.header.frame_id, pose.pose.orientation.w, pose.pose.position.x = "eci", 1.0, 0.5
    return pub, pose


def bridge_with_probe(node_processes, client):
    bridge, port = start_bridge(node_processes, "-p", "topics:=['/diagnostics', 'probe_pose']",
                                "-p", "discovery_period:=0.2")
    pub, pose = probe(client)
    pub.publish(pose)
    return bridge, port, pub, pose


def test_a_client_offering_only_foxglove_websocket_v1_gets_the_run(client, node_processes):
    from geometry_msgs.msg import PoseStamped
    from rclpy.serialization import deserialize_message
    bridge, port, pub, pose = bridge_with_probe(node_processes, client)
    with FoxgloveClient("127.0.0.1", port, subprotocols=("foxglove.websocket.v1",)) as ws:
        assert ws.subprotocol == "foxglove.websocket.v1"          # the name it offered, not the SDK's
        ws.run()
        channel = ws.wait_for_channel(PROBE, timeout=30)
        assert (channel["encoding"], channel["schemaName"]) == ("cdr", "geometry_msgs/msg/PoseStamped")
        ws.subscribe(channel["id"])
        deadline = time.monotonic() + 30
        while not ws.received(channel["id"]) and time.monotonic() < deadline:
            pub.publish(pose)
            client.spin_for(0.1)
        assert ws.error is None, ws.error
        got = deserialize_message(ws.received(channel["id"])[0].payload, PoseStamped)
    assert_same_fields(pose, got, "pose", same_type=True)
    with FoxgloveClient("127.0.0.1", port, subprotocols=("foxglove.sdk.v1",)) as ws:
        assert ws.subprotocol == "foxglove.sdk.v1"                # the SDK's name goes through as it is
    with pytest.raises(ProtocolError, match="400"):
        FoxgloveClient("127.0.0.1", port, subprotocols=("some.other.v1",))   # still refused, not hung
    assert bridge.stop() == 0, bridge.log_text()[-3000:]


def test_ws_protocol_0_8_foxglove_client_out_of_the_box(client, node_processes, ws_protocol_modules):
    from geometry_msgs.msg import PoseStamped
    from rclpy.serialization import deserialize_message
    bridge, port, pub, pose = bridge_with_probe(node_processes, client)
    env = {**os.environ, "NODE_PATH": str(ws_protocol_modules)}
    viewer = subprocess.Popen(["node", str(CLIENT_SCRIPT), f"ws://127.0.0.1:{port}", PROBE, "3", "60"],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        deadline = time.monotonic() + 90
        while viewer.poll() is None and time.monotonic() < deadline:
            pub.publish(pose)
            client.spin_for(0.1)
        out, err = viewer.communicate(timeout=10)
    finally:
        if viewer.poll() is None:
            viewer.kill()
            viewer.wait()
    events = [json.loads(line) for line in out.splitlines() if line.startswith("{")]
    assert viewer.returncode == 0, f"{out}\n{err}\n{bridge.log_text()[-2000:]}"
    assert not [e for e in events if e["event"] == "error"], events
    assert events[0] == {"event": "open", "protocol": "foxglove.websocket.v1"}
    info = next(e for e in events if e["event"] == "serverInfo")
    assert info["name"].endswith("foxglove_node")
    channel = next(e for e in events if e["event"] == "channel")
    assert (channel["encoding"], channel["schemaName"], channel["schemaEncoding"]) == \
        ("cdr", "geometry_msgs/msg/PoseStamped", "ros2msg")
    messages = [e for e in events if e["event"] == "message"]
    assert len(messages) == 3
    for m in messages:
        assert_same_fields(pose, deserialize_message(base64.b64decode(m["data"]), PoseStamped), "pose",
                           same_type=True)
        assert abs(int(m["timestamp"]) - time.time_ns()) < 120e9      # log time: the bridge's receive time
    assert bridge.stop() == 0, bridge.log_text()[-3000:]
    print(f"\n@foxglove/ws-protocol 0.8 FoxgloveClient over foxglove.websocket.v1: serverInfo "
          f"{info['name']!r}, {len(messages)} PoseStamped messages decoded")
