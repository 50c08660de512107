"""Chaos campaign: nodes killed at random (SIGKILL or SIGTERM) during a long lock-step loop, restarted after
a random delay; after each event the loss named on /diagnostics, the node and the loop back; at the end the
loop's invariants and the recorder's bags repaired, with the windows its deaths lost
(spacecraft_gnc/cli/chaos_campaign.py). The seed reproduces the sequence of faults.

    python bench/bench_chaos.py [--seed 28] [--events 200] [--reference 60] [--victims plant_node,...]
                                [--minutes M] [--run-dir DIR] [--json]

Prints one line per event and the campaign's figures (detection latency p50/p99/max, time back, loop
resumed, lost windows); ``--json``: the last line is the whole report (also in RUN_DIR/chaos.json). Exit 1
when an invariant failed, a bag was not repaired or a watched loss was not reported within 2 s.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def print_summary(r: dict) -> None:
    print(f"chaos: seed {r['seed']}, {r['events']} of {r['planned']} events {r['by_victim']} in {r['wall_s']:.0f} s, "
          f"{r['segments']} references, {r['invariants']['runs']} runs, {r['invariants']['states']} states")
    print(f"  detection [s]: {r['detection_s']}; by signal {r['detection_by_signal_s']}; late or missed: {len(r['late_or_missed'])} "
          f"{r['late_or_missed'][:5]}")
    print(f"  back [s]: {r['back_s']}; loop resumed [s]: {r['loop_resumed_s']}; unrecovered: {r['unrecovered']}")
    print(f"  recorder: {len(r['bags']['bags'])} bags, lost window [s]: {r['lost_window_s']}, before the kill "
          f"[s]: {r['before_kill_s']}; problems: {r['bags']['problems']}")
    print(f"  invariants: {'ok' if r['invariants']['ok'] else 'FAILED'} ({r['invariants']['reoffered']} states "
          f"offered again; steps twice {r['invariants']['steps_twice']}; after a plant's death "
          f"{r['invariants']['states_after_plant_death']})")


def main() -> int:
    from spacecraft_gnc.cli.chaos_campaign import VICTIMS, run_campaign
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seed", type=int, default=28)
    ap.add_argument("--events", type=int, default=200)
    ap.add_argument("--reference", type=float, default=60.0, help="seconds of each synthetic reference (run)")
    ap.add_argument("--victims", default=",".join(VICTIMS), help="comma-separated node executables")
    ap.add_argument("--run-dir", type=Path, default=None, help="default runs/chaos-YYYYmmdd-HHMMSS")
    ap.add_argument("--minutes", type=float, default=float("inf"),
                    help="wall-time budget: stop after the event under way (the report says how many flew)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    import domain_coordinator
    run_dir = args.run_dir or ROOT / "runs" / time.strftime("chaos-%Y%m%d-%H%M%S")
    run_dir.mkdir(parents=True, exist_ok=False)
    with domain_coordinator.domain_id() as domain:
        report = run_campaign(args.seed, args.events, run_dir, int(domain), args.reference,
                              tuple(v for v in args.victims.split(",") if v), log=lambda s: print(s, flush=True),
                              budget_s=60.0 * args.minutes)
    (run_dir / "chaos.json").write_text(json.dumps(report, indent=1, default=float))
    print_summary(report)
    if args.json:
        print(json.dumps(report, default=float))
    ok = report["invariants"]["ok"] and report["bags"]["ok"] and not report["late_or_missed"] \
        and not report["unrecovered"]
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
