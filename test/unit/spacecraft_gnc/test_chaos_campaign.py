"""spacecraft_gnc.cli.chaos_campaign: the campaign's plan comes from its seed alone, within its ranges, and
its summary's figures from the events (the campaign itself runs in test/e2e/test_chaos.py)."""
from __future__ import annotations

import pytest

from spacecraft_gnc.cli.chaos_campaign import SIGNALS, VICTIMS, Fault, Outcome, plan, summary


def test_the_seed_reproduces_the_plan():
    a, b, c = plan(7, 300), plan(7, 300), plan(8, 300)
    assert a == b and a != c
    assert {f.victim for f in a} == set(VICTIMS) and {f.signal for f in a} == set(SIGNALS)
    assert all(1.0 <= f.run_s <= 6.0 and 0.2 <= f.down_s <= 3.0 for f in a)
    assert [f.index for f in a] == list(range(300))
    assert plan(7, 10) == a[:10]                     # a longer campaign of a seed begins with the shorter one


def test_plan_checks_its_inputs():
    with pytest.raises(ValueError, match="events"):
        plan(1, 0)
    with pytest.raises(ValueError, match="victims"):
        plan(1, 5, victims=("gnc_node",))
    assert {f.victim for f in plan(1, 50, victims=("plant_node",))} == {"plant_node"}


def test_summary_figures():
    outs = [Outcome(Fault(0, "plant_node", "SIGKILL", 1.0, 1.0), detection_s={"tracker_node": 1.0}, back_s=3.0,
                    loop_s=4.0),
            Outcome(Fault(1, "tracker_node", "SIGTERM", 1.0, 1.0), detection_s={"plant_node": None}, back_s=2.0,
                    loop_s=None),
            Outcome(Fault(2, "recorder_node", "SIGKILL", 1.0, 1.0), back_s=5.0)]
    bags = {"windows": [{"window_s": 2.5, "before_kill_s": 0.05}], "bags": [], "problems": [], "ok": True}
    s = summary(outs, {"ok": True}, bags)
    assert s["events"] == 3 and s["by_victim"] == {"plant_node": 1, "tracker_node": 1, "recorder_node": 1}
    assert s["detection_s"] == {"n": 1, "p50": 1.0, "p99": 1.0, "max": 1.0}
    assert [m["index"] for m in s["late_or_missed"]] == [1] and s["unrecovered"] == [1]
    assert s["back_s"]["max"] == 5.0 and s["loop_resumed_s"]["n"] == 1 and s["lost_window_s"]["p50"] == 2.5
