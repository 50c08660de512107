"""The nodes the loop exchanges no message with (schedule, transfer, recorder, estimator) are watched on
their ``~/alive`` (``ros.peers.offer_alive`` / ``watch_alive``): the plant and the tracker name such a node
on /diagnostics within 2 s of its SIGKILL ("lost", its lease ran out) and of its SIGTERM ("stopped", its
writer deleted by a clean shutdown), and report it back when it returns. The recorder stands for the four
(the same code watches each); a clean stop is also what a SIGTERMed plant looks like to the tracker.
Before this, such a node's death was named by nobody (docs/reliability.md, Chaos campaign)."""
from __future__ import annotations

import os
import signal
import time

import pytest

from support.contract import ContractClient

pytestmark = pytest.mark.ros

DETECT_WITHIN = 2.0   # [s] the bound docs/reliability.md states
WATCHERS = ("plant_node", "tracker_node")


def _peer(client, watcher: str, role: str) -> dict:
    _, message, values = client.health.get(client.names.absolute(watcher), (None, "", {}))
    return {"state": values.get(f"peer_{role}"), "lost_at": float(values.get(f"peer_{role}_lost_at", 0) or 0),
            "nodes": values.get(f"peer_{role}_nodes", ""), "message": message}


def _wait_alive(client, role: str, watchers=WATCHERS, timeout: float = 60.0) -> None:
    client.spin_until(lambda: all(_peer(client, w, role)["state"] == "alive" for w in watchers), timeout,
                      f"{', '.join(watchers)} to see {role} alive")


def _detected(client, role: str, killed_at: float, state: str, watchers=WATCHERS) -> dict[str, float]:
    client.spin_until(lambda: all(_peer(client, w, role)["state"] == state
                                  and _peer(client, w, role)["lost_at"] > killed_at for w in watchers), 10,
                      f"{', '.join(watchers)} to report {role} {state}")
    return {w: _peer(client, w, role)["lost_at"] - killed_at for w in watchers}


def test_a_recorder_killed_or_stopped_is_named_by_the_plant_and_the_tracker(ros_context, node_processes, tmp_path):
    client = ContractClient(ros_context, "alive_watch")
    try:
        for exe in WATCHERS:
            node_processes.start(exe)
        recorder = node_processes.start("recorder_node", ros_args=["-p", f"output_dir:={tmp_path}/bag1"])
        _wait_alive(client, "recorder_node")
        killed_at = time.time()
        os.kill(recorder.pid, signal.SIGKILL)
        lost = _detected(client, "recorder_node", killed_at, "lost")
        for w in WATCHERS:
            assert _peer(client, w, "recorder_node")["nodes"] == "/gnc/recorder_node"
            assert _peer(client, w, "recorder_node")["message"].startswith("lost recorder_node /gnc/recorder_node")
        recorder.popen.wait(10)

        recorder = node_processes.start("recorder_node", ros_args=["-p", f"output_dir:={tmp_path}/bag2"])
        _wait_alive(client, "recorder_node")                 # reported back
        stopped_at = time.time()
        recorder.popen.send_signal(signal.SIGTERM)
        stopped = _detected(client, "recorder_node", stopped_at, "stopped")
        assert recorder.popen.wait(15) == 0
        for w in WATCHERS:
            assert _peer(client, w, "recorder_node")["message"] == \
                "lost recorder_node /gnc/recorder_node: stopped, left recorder_node/alive"
    finally:
        client.close()
    print(f"\nrecorder SIGKILL named after {lost} s; SIGTERM after {stopped} s")
    assert all(0.0 < s <= DETECT_WITHIN for s in lost.values()), lost
    assert all(0.0 < s <= DETECT_WITHIN for s in stopped.values()), stopped
