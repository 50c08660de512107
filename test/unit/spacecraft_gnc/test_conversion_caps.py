"""Message caps checked before any array is built: references, and schedules (sizes first)."""
from __future__ import annotations

import time

import numpy as np
import pytest


def _reference_msg(K=3):
    from adcs_tracker.synthetic import synthetic_reference
    from spacecraft_gnc.ros.conversions import reference_msg
    ref = synthetic_reference("smooth", T=float(K - 1), h=1.0, seed=1)
    return reference_msg(ref, 0.0, reference_id="r")


@pytest.mark.parametrize("mutate, field", [
    (lambda m: setattr(m, "node_times", [0.0]), "node_times"),
    (lambda m: setattr(m, "node_times", list(np.arange(6000.0))), "node_times"),
    (lambda m: setattr(m, "node_times", [0.0, 2.0, 1.0]), "node_times"),
    (lambda m: setattr(m, "node_times", [0.0, float("nan"), 2.0]), "node_times"),
    (lambda m: setattr(m, "reference_id", "x" * 300), "reference_id"),
    (lambda m: setattr(m, "states", [0.0] * 5), "states"),
    (lambda m: setattr(m, "inputs", [0.0] * 5), "inputs"),
])
def test_reference_caps_name_the_field(mutate, field):
    from spacecraft_gnc.ros.conversions import reference_from_msg
    msg = _reference_msg()
    mutate(msg)
    with pytest.raises(ValueError, match=f"^{field}: "):
        reference_from_msg(msg)


def test_a_schedule_message_over_the_target_cap_is_refused_before_conversion():
    from spacecraft_gnc_msgs.msg import AttitudeTarget, PointingSchedule
    from spacecraft_gnc.ros.conversions import schedule_from_msg
    msg = PointingSchedule(horizon=600.0, node_count=601)
    msg.targets = [AttitudeTarget()] * 100_000            # ~8 MB on the wire
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match="targets"):
        schedule_from_msg(msg)
    assert time.perf_counter() - t0 < 0.1
