"""A short chaos campaign (spacecraft_gnc/cli/chaos_campaign.py): seed 166's ten events kill every node of
the suite at least once (SIGKILL the plant, tracker, planner and recorder; SIGTERM the plant, tracker and
planner) during a lock-step loop and restart each after a random delay. Asserted: every SIGKILL and
every SIGTERM of every node named on /diagnostics by each of its watchers within 2 s of the kill
("lost", or "stopped" for a clean shutdown: ``ros.peers``; the schedule, transfer, recorder and
estimator nodes through their ``~/alive``); every node back and
the loop resumed after each event; no step twice in a run and no state of a run after its plant died; the
recorder's bags repaired and verified by both readers, a SIGKILLed recorder losing at most one flush period
(plus 1 s of a loaded machine) before its death. Not asserted:
whether a watcher's ``peer_<role>`` read "alive" before the kill (a restarted watcher often never says so,
yet reports the loss). The long campaign is bench/bench_chaos.py."""
from __future__ import annotations

import json

import pytest

from spacecraft_gnc.cli.chaos_campaign import DETECT_WITHIN, FLUSH_PERIOD, VICTIMS, WATCHERS, plan, run_campaign

pytestmark = [pytest.mark.ros, pytest.mark.slow]

SEED, EVENTS = 166, 10


def test_short_campaign(tmp_path, domain_id):
    faults = plan(SEED, EVENTS)
    assert {f.victim for f in faults} == set(VICTIMS)                # the seed's plan, as the docstring says
    assert {f.victim for f in faults if f.signal == "SIGKILL"} >= {"plant_node", "tracker_node", "planner_node",
                                                                    "recorder_node"}
    assert set(WATCHERS) == set(VICTIMS)                             # every node is watched by someone
    report = run_campaign(SEED, EVENTS, tmp_path / "run", domain_id, reference_s=30.0)
    print(json.dumps({k: v for k, v in report.items() if k != "outcomes"}, default=float))
    assert report["events"] == EVENTS
    assert [o["victim"] for o in report["outcomes"]] == [f.victim for f in faults]
    for o in report["outcomes"]:
        if o["victim"] in WATCHERS:                                    # SIGKILL and SIGTERM alike
            assert set(o["detection_s"]) == set(WATCHERS[o["victim"]]), o
            assert all(s is not None and 0.0 < s <= DETECT_WITHIN for s in o["detection_s"].values()), o
    assert not report["unrecovered"], report["outcomes"]
    assert report["invariants"]["ok"], report["invariants"]
    assert report["bags"]["ok"], report["bags"]
    assert len(report["bags"]["bags"]) == 1 + sum(f.victim == "recorder_node" for f in faults)
    assert all(b["verified"] for b in report["bags"]["bags"])
    for w in report["bags"]["windows"]:
        if w["signal"] == "SIGKILL":
            assert w["before_kill_s"] <= FLUSH_PERIOD + 1.0, w
        assert w["window_s"] >= w["down_s"] - FLUSH_PERIOD - 1.0, w      # nothing recorded while it was down
