"""Timers that must keep firing run on the steady clock: /clock stepped backwards by 995 s while the plant
runs in real-time mode and the tracker and planner run on /clock (use_sim_time). The plant keeps stepping
at 10 Hz, the tracker keeps answering, and every node's /diagnostics keep coming once a second (a timer
on ROS time would stall for the length of the step)."""
from __future__ import annotations

import time

import pytest

from support.contract import ContractClient

pytestmark = pytest.mark.ros


def test_backward_clock_step_stalls_no_timer(ros_context, node_processes):
    from diagnostic_msgs.msg import DiagnosticArray
    from rosgraph_msgs.msg import Clock
    from spacecraft_gnc.ros import names
    from spacecraft_gnc.ros.conversions import stamp
    from spacecraft_gnc.ros.qos import STREAM
    from test_ros_contract import reference

    client = ContractClient(ros_context, "clock_step")
    arrivals: dict[str, list[float]] = {}
    original = client._on_diagnostics

    def on_diagnostics(msg):
        original(msg)
        for status in msg.status:
            arrivals.setdefault(status.name, []).append(time.monotonic())
    client.node.create_subscription(DiagnosticArray, names.DIAGNOSTICS, on_diagnostics, 10)
    clock_pub = client.node.create_publisher(Clock, names.CLOCK, STREAM)
    try:
        node_processes.start("plant_node", ros_args=["-p", "mode:=realtime", "-p", "dt:=0.1"])
        node_processes.start("tracker_node", ros_args=["-p", "use_sim_time:=true"])
        node_processes.start("planner_node", ros_args=["-p", "use_sim_time:=true"])
        watched = [names.absolute(n) for n in ("plant_node", "tracker_node", "planner_node")]
        sim = 1000.0

        def tick(seconds: float) -> None:
            nonlocal sim
            end = time.monotonic() + seconds
            while time.monotonic() < end:
                clock_pub.publish(Clock(clock=stamp(sim)))
                sim += 0.05
                client.spin_for(0.05)

        tick(3.0)
        client.spin_until(lambda: all(n in arrivals for n in watched), 30, "every node's diagnostics")
        client.ref_pub.publish(reference(T=60.0)[1])
        client.spin_until(lambda: len(client.torques) >= 10, 60, "the real-time loop")
        sim = 5.0                                              # 995 s backwards
        stepped = time.monotonic()
        n_states, n_torques = len(client.states), len(client.torques)
        tick(4.0)
        after = {n: [t for t in arrivals[n] if t > stepped] for n in watched}
        for name, times in after.items():
            assert len(times) >= 3, f"{name}: {len(times)} diagnostics in the 4 s after the clock step"
            gaps = [b - a for a, b in zip([stepped, *times], times)]
            assert max(gaps) < 1.6, (name, gaps)
        assert len(client.states) - n_states >= 30, "the real-time plant stalled after the clock step"
        assert len(client.torques) - n_torques >= 30, "the tracker stalled after the clock step"
    finally:
        client.close()
