"""The lock-step loop's in-place messages (conversions.LoopMessages) equal the ones built new each step,
field by field, also after a CDR round trip (the bytes themselves may differ in alignment padding)."""
from __future__ import annotations

import numpy as np


def _info(rng, saturated: bool) -> dict:
    return {"torque": rng.normal(size=4), "feedforward": rng.normal(size=4), "saturated": saturated,
            "attitude_error": rng.normal(size=3), "rate_error": rng.normal(size=3),
            "quaternion_error": float(rng.random())}


def test_loop_messages_equal_new_messages():
    from builtin_interfaces.msg import Time
    from rclpy.serialization import deserialize_message, serialize_message
    from spacecraft_gnc.ros.conversions import (LoopMessages, clock_msg, reference_sample_msg, state_msg,
                                                torque_msg, tracking_error_msg)
    rng = np.random.default_rng(7)
    loop = LoopMessages()
    for step in range(5):
        x, stamp = rng.normal(size=11), Time(sec=1000 + step, nanosec=100_000_000 * step)
        ids = {"reference_id": f"ref-{step}", "run_id": f"run-{step % 2}"}
        new = state_msg(x, step, 0.1 * step, stamp_time=stamp, child_frame_id="body", **ids)
        reused = loop.state(x, step, 0.1 * step, stamp, child_frame_id="body", **ids)
        assert reused == new
        assert deserialize_message(serialize_message(reused), type(new)) == new
        info = _info(rng, saturated=bool(step % 2))
        for made, built in ((torque_msg(info, step, 0.1, new), loop.torque(info, step, 0.1, new)),
                            (tracking_error_msg(info, step, new), loop.error(info, step, new))):
            assert built == made
            assert deserialize_message(serialize_message(built), type(made)) == made
        ff = rng.normal(size=4)
        assert loop.sample(x, ff, step, 0.1 * step, new) == reference_sample_msg(x, ff, step, 0.1 * step, new)
        ns = (1000 + step) * 10**9 + 100_000_000 * step
        assert loop.clock(ns) == clock_msg(ns * 1e-9)
    # a state without one (no stamp, ids) answers as the functions do
    info = _info(rng, saturated=False)
    assert LoopMessages().torque(info, 3, 0.1) == torque_msg(info, 3, 0.1)
