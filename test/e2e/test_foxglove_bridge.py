"""foxglove_node with real node processes: the closed loop's states reach a Foxglove WebSocket client
byte for byte (CDR forwarded unchanged, the bag's ros2msg schema advertised), and the node's start-up
errors and clean shutdown.

The client is test/support/foxglove_client.py (protocol v1 over a stdlib WebSocket); the plant's states
it decodes are compared field by field, by (run_id, step), with the ones an in-process subscriber
(ContractClient) received from the plant over DDS.
"""
from __future__ import annotations

import re
import socket
import time

import pytest

from support.contract import ContractClient
from support.foxglove_client import FoxgloveClient
from support.ros_helpers import assert_same_fields
from test_ros_contract import reference

pytestmark = pytest.mark.ros

READY = re.compile(r"ready: ws://127\.0\.0\.1:(\d+) ")
STATE_TYPE = "spacecraft_gnc_msgs/msg/GyrostatState"
HORIZON = 20.0   # [s] of the synthetic reference: 200 control steps of DT (states 0..200)
DT = 0.1         # [s] the tracker's control step (its default)


@pytest.fixture
def client(ros_context):
    c = ContractClient(ros_context, name="foxglove_test_client")
    yield c
    c.close()


def start_bridge(node_processes, *ros_args: str):
    """foxglove_node on a free loopback port (port 0: the node logs the one it got); (process, port)."""
    from spacecraft_gnc.ros.processes import wait_for
    proc = node_processes.start("foxglove_node", ros_args=["-p", "port:=0", *ros_args])
    wait_for(lambda: READY.search(proc.log_text()) or not proc.alive(), 60, what="foxglove_node ready")
    assert proc.alive(), proc.log_text()
    return proc, int(READY.search(proc.log_text()).group(1))


def log_tails(node_processes, lines: int = 15) -> str:
    return "\n".join(f"--- {p.name} (pid {p.pid}, {'alive' if p.alive() else p.popen.returncode}):\n"
                     + "\n".join(p.log_text().splitlines()[-lines:]) for p in node_processes.processes)


def test_the_loops_states_reach_a_websocket_client_unchanged(client, node_processes):
    from rclpy.serialization import deserialize_message
    from spacecraft_gnc_msgs.msg import GyrostatState
    from spacecraft_gnc.bag import message_definition
    started = time.monotonic()
    bridge, port = start_bridge(node_processes)
    node_processes.start("plant_node")
    ws = FoxgloveClient("127.0.0.1", port)
    try:
        channel = ws.wait_for_channel("/gnc/state")
        assert ws.subprotocol in ("foxglove.sdk.v1", "foxglove.websocket.v1")
        assert (channel["encoding"], channel["schemaEncoding"], channel["schemaName"]) == \
            ("cdr", "ros2msg", STATE_TYPE)
        assert channel["schema"] == message_definition(STATE_TYPE)     # the text a bag embeds
        ws.run()
        ws.subscribe(channel["id"])
        client.spin_until(lambda: client.values("foxglove_node").get("clients") == "1", 30,
                          "the bridge to count the subscribed client")

        # The lock-step loop runs 200 steps in well under a second once the tracker answers: the plant's
        # state reaches the bridge (and the test) first, so neither can match the plant's writer late.
        # (Until its first command the plant publishes step 0 again to each new subscriber.)
        loop_start = time.time_ns()
        client.ref_pub.publish(reference(T=HORIZON)[1])
        client.spin_until(lambda: ws.received(channel["id"]) and client.states, 60,
                          "step 0 at the WebSocket client and at the test's subscriber")
        node_processes.start("tracker_node")
        every_step = set(range(int(round(HORIZON / DT)) + 1))
        try:
            client.spin_until(lambda: any(s.done for s in client.plant_status)
                              and {s.step for s in client.states} >= every_step, 120, "the end of the run")
        except TimeoutError as exc:
            raise AssertionError(f"{exc}: {len(client.states)} states\n{log_tails(node_processes)}") from None
        sent = {(s.run_id, s.step): s for s in client.states}

        def keys():
            return {(m.run_id, m.step) for m in (deserialize_message(f.payload, GyrostatState)
                                                 for f in ws.received(channel["id"]))}
        try:
            client.spin_until(lambda: keys() >= set(sent) or ws.error, 30, "every state at the WebSocket client")
        except TimeoutError:
            pass
        assert ws.error is None, ws.error
        frames = ws.received(channel["id"])
        bridge_health = {k: v for k, v in client.values("foxglove_node").items() if "state" in k or k == "clients"}
    finally:
        ws.close()
    elapsed = time.monotonic() - started

    decoded = [deserialize_message(f.payload, GyrostatState) for f in frames]
    missing = sorted(set(sent) - {(m.run_id, m.step) for m in decoded})
    assert not missing, f"{len(missing)} states never reached the WebSocket client ({missing[:10]}...); " \
                        f"bridge: {bridge_health}\n{log_tails(node_processes)}"
    for got in decoded:
        key = (got.run_id, got.step)
        assert key in sent, f"state {key} reached the WebSocket client but not the test's subscriber"
        assert_same_fields(sent[key], got, f"state{key}", same_type=True)
    steps = {m.step for m in decoded}
    assert len(steps) >= 100 and steps >= every_step, sorted(steps)
    # log time = the bridge's receive time (system clock): during the run, in order
    times = [f.log_time for f in frames]
    assert loop_start <= times[0] and times == sorted(times) and times[-1] <= time.time_ns()
    client.spin_until(lambda: client.values("foxglove_node").get("forwarded:/gnc/state") == str(len(frames)),
                      10, "the bridge's forwarded count on /diagnostics")
    assert client.values("foxglove_node")["publishers:/gnc/state"] == "1"
    assert bridge.stop() == 0, bridge.log_text()[-3000:]
    assert "server stopped" in bridge.log_text()
    print(f"\n{len(decoded)} GyrostatState frames ({len(steps)} steps) decoded from the WebSocket, equal field by "
          f"field to the plant's; {elapsed:.1f} s from start-up to the end of the run")


def test_a_topic_the_suite_does_not_know_is_found_once_published_then_ctrl_c_frees_the_port(client,
                                                                                           node_processes):
    from geometry_msgs.msg import PoseStamped
    from rclpy.serialization import deserialize_message
    from spacecraft_gnc.bag import message_definition
    from spacecraft_gnc.ros import names
    assert names.topic_type("probe_pose") is None          # found in the graph, not subscribed at start-up
    bridge, port = start_bridge(node_processes, "-p", "topics:=['/diagnostics', 'probe_pose']",
                                "-p", "discovery_period:=0.2")
    pub = client.node.create_publisher(PoseStamped, "probe_pose", 10)
    pose = PoseStamped()
    pose.header.frame_id, pose.pose.orientation.w, pose.pose.position.x = "eci", 1.0, 0.25
    with FoxgloveClient("127.0.0.1", port) as ws:
        ws.run()
        assert ws.wait_for_channel("/diagnostics")["schemaName"] == "diagnostic_msgs/msg/DiagnosticArray"
        pub.publish(pose)                    # a publisher in the graph: the bridge subscribes to it
        channel = ws.wait_for_channel("/gnc/probe_pose", timeout=30)
        assert (channel["encoding"], channel["schemaName"]) == ("cdr", "geometry_msgs/msg/PoseStamped")
        assert channel["schema"] == message_definition("geometry_msgs/msg/PoseStamped")
        ws.subscribe(channel["id"])
        client.spin_until(lambda: client.values("foxglove_node").get("clients") == "1", 30, "the subscription")
        deadline = time.monotonic() + 30
        while not ws.received(channel["id"]) and time.monotonic() < deadline:
            pub.publish(pose)
            client.spin_for(0.1)
        got = deserialize_message(ws.received(channel["id"])[0].payload, PoseStamped)
    assert_same_fields(pose, got, "pose", same_type=True)
    assert bridge.stop() == 0, bridge.log_text()
    assert "SIGINT: stopping the Foxglove server" in bridge.log_text()
    with socket.socket() as again:            # the server released its port (as a restarted server binds it)
        again.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        again.bind(("127.0.0.1", port))


@pytest.mark.parametrize("args, message", [
    (["-p", "port:=70000"], r"parameter port: value out of range"),
    (["-p", "prot:=8765"], r"parameter prot: foxglove_node has no such parameter \(did you mean 'port'\?\)"),
    (["-p", "host:=no.such.host.invalid"], r"parameter host: cannot listen on no.such.host.invalid:"),
    (["-p", "port:={busy}"], r"parameter port: cannot listen on 127.0.0.1:\d+: .*in use"),
    (["-p", "topics:=['']"], r"parameter topics: '' is not a topic name"),
])
def test_bad_parameters_exit_2_naming_the_parameter(node_processes, args, message):
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        args = [a.replace("{busy}", str(busy.getsockname()[1])) for a in args]
        proc = node_processes.start("foxglove_node", ros_args=args)
        assert proc.popen.wait(60) == 2, proc.log_text()
    assert re.search(message, proc.log_text()), proc.log_text()
    assert "Traceback" not in proc.log_text()


def test_the_layout_shows_what_the_shipped_bridge_forwards():
    """config/foxglove_layout.json: every panel of the mosaic (and of its tabs) is configured, and every topic
    it shows is one config/foxglove_node.yaml forwards, with the plotted fields in that topic's message."""
    import importlib
    import json
    from pathlib import Path
    import yaml
    from spacecraft_gnc.nodes.foxglove_node import PARAMS
    from spacecraft_gnc.ros import names
    config = Path(__file__).resolve().parents[2] / "config"
    layout = json.loads((config / "foxglove_layout.json").read_text())
    panels = layout["configById"]

    def leaves(node):
        if isinstance(node, str):
            tabs = panels[node].get("tabs", [])
            return [node] + [leaf for tab in tabs for leaf in leaves(tab["layout"])]
        return leaves(node["first"]) + leaves(node["second"])
    assert sorted(leaves(layout["layout"])) == sorted(panels)
    assert {p.split("!")[0] for p in panels} >= {"3D", "Plot", "DiagnosticSummary"}

    (section,) = yaml.safe_load((config / "foxglove_node.yaml").read_text()).values()
    shipped = section["ros__parameters"]
    defaults = {p.name: p.default for p in PARAMS}
    assert set(shipped) <= set(defaults)
    assert {k: v for k, v in shipped.items() if k != "topics"} == {k: defaults[k] for k in shipped if k != "topics"}
    assert set(shipped["topics"]) >= set(names.RUN_TOPICS)
    forwarded = {names.absolute(t) for t in shipped["topics"]}

    text = json.dumps(panels)
    shown = set(re.findall(r'"(/(?:gnc/)?[a-z_]+)[".\[]', text)) - {names.absolute(n) for n in names.ENDPOINTS}
    assert shown >= {"/gnc/state", "/gnc/torque_command", "/gnc/tracking_error", "/diagnostics", "/tf",
                     "/gnc/pose", "/gnc/reference_pose", "/gnc/line_of_sight", "/gnc/reference_sample"}
    assert shown <= forwarded, sorted(shown - forwarded)
    assert set(panels["3D!attitude"]["transforms"]) == {"frame:eci", "frame:body", "frame:body_reference"}
    for path in re.findall(r'"(/gnc/[a-z_]+\.[a-z_.\[\]0-9]+)"', text):
        topic, _, fields = path.partition(".")
        msgtype = names.topic_type(topic)
        pkg, _, name = msgtype.split("/")
        msg = getattr(importlib.import_module(f"{pkg}.msg"), name)()
        for field in fields.split("."):
            base, _, index = field.partition("[")
            assert hasattr(msg, base), f"{path}: {msgtype} has no field {base}"
            msg = getattr(msg, base)
            if index:
                assert int(index.rstrip("]")) < len(msg), path
