"""How much a SIGKILLed recorder loses, measured against its flush period (a recorder process, a steady
200 Hz stream from here): after ``gnc bag-repair`` the bag holds a prefix of the stream, in order, and
what is missing is at most what arrived during one flush period (plus the messages still in flight)."""
from __future__ import annotations

import signal
import time

import pytest

from spacecraft_gnc import bag as B
from spacecraft_gnc.ros import names

from test_recorder import Publishers, _start_recorder, _wait_log

pytestmark = pytest.mark.ros

STATE = names.absolute(names.STATE)
RATE = 200.0      # [Hz]
SLACK = 0.1       # [s] timer jitter and delivery: the bound is RATE * (flush_period + SLACK)


@pytest.mark.parametrize("flush_period", [0.1, 0.5])
def test_sigkill_loses_at_most_one_flush_period(ros_context, node_processes, tmp_path, flush_period):
    import spacecraft_gnc_msgs.msg as msgs
    bag = tmp_path / "bag"
    proc = _start_recorder(node_processes, bag, [STATE], flush_period=flush_period, log_period=0.0)
    _wait_log(proc, r"ready: 1 of 1 topics subscribed at start-up")
    pub = Publishers(ros_context, name="steady_source")
    sent = 0
    try:
        states = pub.add(STATE, msgs.GyrostatState)
        pub.wait_matched([STATE])
        start = time.monotonic()
        kill_at = start + 1.0 + 0.37 * flush_period          # not in step with the flushes
        while time.monotonic() < kill_at:
            states.publish(msgs.GyrostatState(step=sent))
            sent += 1
            time.sleep(max(0.0, start + sent / RATE - time.monotonic()))
        proc.signal(signal.SIGKILL)
        proc.popen.wait(10)
    finally:
        pub.close()
    assert proc.popen.returncode == -signal.SIGKILL
    report = B.repair_bag(bag)
    steps = [m.step for _, m in B.read_run(bag)[STATE]]
    assert steps == list(range(report["recovered"]))              # a prefix, in order
    lost = sent - report["recovered"]
    print(f"\nflush_period {flush_period} s, {RATE:g} Hz: SIGKILL after {sent} published, {report['recovered']} "
          f"recovered, {lost} lost ({lost / RATE:.3f} s of stream; bound {RATE * (flush_period + SLACK):.0f})")
    assert 0 <= lost <= RATE * (flush_period + SLACK)
