"""recorder_node's start-up subscriptions and lost counts, end to end (a recorder process, rclpy here).

* /clock and /diagnostics are subscribed at start-up (before any other node publishes them): every message
  published right after the recorder is ready is recorded (published count = recorded count), from the
  publisher's first sequence number on, and the recorder's own diagnostics say so (``lost:/clock`` 0);
* a burst into a subscription of depth 1 loses messages: the loss is counted per topic from the
  publishers' sequence numbers, exactly (written + lost = published), on /diagnostics (level WARN), in the
  log line and in the bag's ``custom_data`` ``recorder_stats``.
"""
from __future__ import annotations

import re
import time

import pytest

from support.ros_helpers import spin_until

from spacecraft_gnc import bag as B
from spacecraft_gnc.ros import names

from test_recorder import QUIET_ENV, Publishers, _start_recorder, _wait_log

pytestmark = pytest.mark.ros

RECORDER = f"{names.NAMESPACE}/{names.RECORDER_NODE}"      # its diagnostic status name (the node's FQN)
STATE = names.absolute(names.STATE)


class DiagnosticsWatch:
    """The recorder's latest DiagnosticStatus, seen on /diagnostics by the test's node."""

    def __init__(self, pub: Publishers):
        from diagnostic_msgs.msg import DiagnosticArray
        from spacecraft_gnc.ros.diagnostics import status_values
        from spacecraft_gnc.ros.qos import STATUS
        self.latest: dict[str, str] = {}
        self.level = None
        self.seen = 0

        def on_array(msg):
            self.seen += 1
            for status in msg.status:
                if status.name == RECORDER:
                    self.latest, self.level = status_values(status), status.level
        self._sub = pub.node.create_subscription(DiagnosticArray, names.DIAGNOSTICS, on_array, STATUS)
        self._executor = pub.executor

    def wait_for(self, predicate, what: str, timeout: float = 20.0) -> dict[str, str]:
        try:
            spin_until(self._executor, lambda: self.latest and predicate(self.latest), timeout=timeout,
                       what=f"the recorder's diagnostics to show {what}")
        except TimeoutError as exc:
            raise TimeoutError(f"{exc} (the last of {self.seen}: {self.latest})") from None
        return self.latest


def test_clock_and_diagnostics_right_after_ready_are_all_recorded(ros_context, node_processes, tmp_path):
    from builtin_interfaces.msg import Time
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from rosgraph_msgs.msg import Clock
    from spacecraft_gnc.ros import qos

    bag = tmp_path / "bag"
    proc = _start_recorder(node_processes, bag, [names.CLOCK, names.DIAGNOSTICS], flush_period=0.2,
                           log_period=0.2)
    _wait_log(proc, r"ready: 2 of 2 topics subscribed at start-up")
    pub = Publishers(ros_context, name="clock_and_health")
    n_clock, n_diag = 300, 20
    try:
        # the recorder's subscriptions exist before any publisher of /clock does
        graph = pub.node
        spin_until(pub.executor, lambda: any(i.node_name == names.RECORDER_NODE and
                                             i.node_namespace == names.NAMESPACE
                                             for i in graph.get_subscriptions_info_by_topic(names.CLOCK)),
                   timeout=10, what="the recorder's /clock subscription in the graph")
        assert graph.count_publishers(names.CLOCK) == 0
        watch = DiagnosticsWatch(pub)
        clock = pub.add(names.CLOCK, Clock, qos=qos.STREAM)                 # the plant's profiles
        health = pub.add(names.DIAGNOSTICS, DiagnosticArray, qos=getattr(qos, "DIAGNOSTICS", qos.STATUS))
        pub.wait_matched([names.CLOCK, names.DIAGNOSTICS])   # our side's discovery; the recorder is ready
        for i in range(n_clock):
            clock.publish(Clock(clock=Time(sec=i, nanosec=0)))
        for i in range(n_diag):
            health.publish(DiagnosticArray(status=[DiagnosticStatus(
                name="/test/health_source", message=f"tick {i}", values=[KeyValue(key="i", value=str(i))])]))
            time.sleep(0.01)     # the writer keeps 10: paced like a node's health, not a burst
        values = watch.wait_for(lambda v: v.get(f"messages:{names.CLOCK}") == str(n_clock),
                                f"{n_clock} /clock messages")
    finally:
        pub.close()
    assert values[f"lost:{names.CLOCK}"] == "0" and values[f"before_first:{names.CLOCK}"] == "0", values
    assert f"lost:{names.DIAGNOSTICS}" in values and values["lost"] == "0", values
    assert {"bytes", "lag_s", "lag_max_s", f"received:{names.CLOCK}"} <= set(values)
    assert watch.level == DiagnosticStatus.OK
    # subscribed once, at start-up: no graph discovery was needed for either
    log = proc.log_text()
    assert log.count(f"subscribed {names.CLOCK} ") == 1 and log.count(f"subscribed {names.DIAGNOSTICS} ") == 1
    assert log.index(f"subscribed {names.CLOCK} ") < log.index("ready:")
    assert proc.stop() == 0, log

    run = B.read_run(bag)
    assert [m.clock.sec for _, m in run[names.CLOCK]] == list(range(n_clock))
    ours = [m.status[0] for _, m in run[names.DIAGNOSTICS] if m.status[0].name == "/test/health_source"]
    assert [s.message for s in ours] == [f"tick {i}" for i in range(n_diag)]
    assert any(m.status[0].name == RECORDER for _, m in run[names.DIAGNOSTICS])   # its own health too
    stats = B.bag_summary(bag)["recorder_stats"]["topics"][names.CLOCK]
    assert (stats["received"], stats["written"], stats["lost"], stats["before_first"]) == (n_clock, n_clock, 0, 0)


def test_a_burst_into_a_depth_1_queue_is_counted_as_lost(ros_context, node_processes, tmp_path, capsys):
    """queue_depth 1 and bursts of states (reliable) and of strings (a best-effort KEEP_LAST publisher on a
    topic found by discovery): what the queue overwrote (or the transport dropped) is counted exactly from
    the sequence numbers: written + lost + before the first received = published."""
    import spacecraft_gnc_msgs.msg as msgs
    from std_msgs.msg import String
    from spacecraft_gnc.cli import main as gnc
    from spacecraft_gnc.ros.diagnostics import WARN

    burst = "/test/burst"
    bag = tmp_path / "bag"
    proc = _start_recorder(node_processes, bag, [STATE, burst], queue_depth=1, flush_period=0.2,
                           log_period=0.2)
    _wait_log(proc, r"ready: 1 of 2 topics subscribed at start-up")
    pub = Publishers(ros_context, name="burst_source")
    published = {STATE: 0, burst: 0}
    try:
        watch = DiagnosticsWatch(pub)
        states = pub.add(STATE, msgs.GyrostatState)                      # STREAM: reliable, depth 1000
        strings = pub.add(burst, String, best_effort=True)               # best effort, KEEP_LAST 100
        pub.wait_matched([STATE])
        _wait_log(proc, rf"subscribed {burst} ")
        pub.wait_matched([burst])
        watch.wait_for(lambda v: True, "a first status")    # matched before the bursts load the transport

        def accounted(v, t):       # written and lost (its "before_first" part included)
            return sum(int(v.get(f"{key}:{t}", 0)) for key in ("messages", "lost"))

        def settled(v):
            return all(accounted(v, t) == n for t, n in published.items())
        for attempt in range(5):           # loss needs the recorder to fall behind: burst until it does
            for i in range(2000):
                m = msgs.GyrostatState(step=published[STATE])
                states.publish(m)
                published[STATE] += 1
                if i % 20 == 0:
                    strings.publish(String(data=str(published[burst])))
                    published[burst] += 1
            # Best effort: a message lost at the end leaves no gap behind it. Once idle, one more closes the
            # gaps (sent again until one arrives: each counts as published).
            for _ in range(10):
                time.sleep(0.3)
                strings.publish(String(data=str(published[burst])))
                published[burst] += 1
                try:
                    values = watch.wait_for(settled, f"written + lost = published {published}", timeout=3.0)
                    break
                except TimeoutError:
                    continue
            values = watch.wait_for(settled, f"written + lost = published {published}")
            if int(values[f"lost:{STATE}"]) > 0:
                break
        time.sleep(1.5)                     # nothing more arrives: the counts stay settled
        values = watch.wait_for(settled, "the same counts a second later")
    finally:
        pub.close()
    lost = {t: int(values[f"lost:{t}"]) for t in published}
    before = {t: int(values[f"before_first:{t}"]) for t in published}
    written = {t: int(values[f"messages:{t}"]) for t in published}
    assert lost[STATE] > 0 and int(values["lost"]) == sum(lost.values()) and watch.level == WARN
    notes = [f"lost {lost[STATE]}"] * bool(lost[STATE]) + [f"{before[STATE]} before the first"] * bool(before[STATE])
    assert f"{STATE}: {written[STATE]} ({', '.join(notes)})" in proc.log_text()
    assert proc.stop() == 0, proc.log_text()

    summary = B.bag_summary(bag)
    stats = summary["recorder_stats"]["topics"]
    print(f"\nqueue_depth 1, {published} published in bursts: {written} written, {lost} lost, of which "
          f"{before} before the first received; per topic (rmw's message-lost event / sequence numbers): "
          + ", ".join(f"{t} {stats[t]['lost_middleware']}/{stats[t]['lost_sequence'] + stats[t]['before_first']}"
                      for t in published))
    for topic, n in published.items():
        e = stats[topic]
        assert e["written"] + e["lost"] == n and e["received"] == e["written"], (topic, e)
        assert summary["topics"][topic]["count"] == e["written"]
    steps = [m.step for _, m in B.read_run(bag)[STATE]]
    assert steps == sorted(set(steps)) and steps[-1] == published[STATE] - 1   # the newest always arrives
    assert gnc(["bag-info", str(bag)]) == 0
    assert f"recorder: {sum(lost.values())} messages lost [{STATE}: {lost[STATE]} of {published[STATE]}" in \
        capsys.readouterr().out
