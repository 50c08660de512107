"""``make bench``: every bench, side by side in one run, and one summary table of their headline figures
next to their peer or floor and the targets.

Each bench runs as its own process with ``--json`` (its output streams through, so the side-by-side detail
stays visible); its last line is one JSON object, from which the table takes:

* ``bench_slew``: PTR median [ms] over the seeded slew set, each peer's median, failures of both sides;
* ``bench_pointing``: the 601-node pointing problem's wall time including construction [s];
* ``bench_slew_table``: the 8,800-slew grid on 2 workers [min] (extrapolated from ``--sample``);
* ``bench_demo``: the closed loop's real-time factor through ROS, the ROS share per step and a bare
  rclpy ping-pong measured in the same run [ms];
* ``bench_transfer``: Bryson-Ho by shooting [ms], next to the peers it times;
* ``bench_milp``: the MILP scheduler's count in its 60-s limit and the time it took, next to greedy's count;
* ``bench_growth``: time per PTR iteration against the horizon K (pointing 151-2401, slew 30-240) next to a
  linear fit, and the PTR iterations per solve (a table of its own);
* ``bench_kernels``: the Riccati Newton system's flops, achieved GFlop/s and the perfect-kernel floor per
  path (a table of its own);
* ``bench_compare``: ``gnc compare --runs 100`` on 2 Dask workers, from scratch [s];
* ``bench_constellation``: the N = 12 constellation planned on a Dask LocalCluster of 2 (assign, pointing) [s];
* ``bench_urgent``: an urgent target mid-pass, request -> new reference and -> new gains, p50 / max over 10 [s];
* ``bench_realtime``: the onboard loop at wall-clock rate (10 Hz and 50 Hz, 120 s, the planner solving and a
  busy process beside it): sample-to-torque latency p50 / p99 / max [ms], control steps with no fresh torque.

The tables are printed (Markdown) with the date, the machine and the load average, and written to
``--output`` (default ``docs/bench_summary.md``). ``--quick`` uses small samples (a smoke run, not figures).
``--only NAME ...`` runs those benches and, when ``--output`` exists, replaces only their rows and tables in it
(the other benches' rows, tables and dates stay; a line under the title dates the rows re-run).
The targets are those of docs/performance.md ("Targets"); the closed loop through ROS has none (its
deadline figures are measured at wall-clock rate by ``bench_realtime``, docs/onboard.md).

usage: python bench/summary.py [--quick] [--only NAME ...] [--output FILE]
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import re
import subprocess
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

BENCH = Path(__file__).resolve().parent
REPO = BENCH.parent

#: name -> (arguments of a full run, of a --quick run)
RUNS = {
    "bench_slew": (["--repeats", "3"], ["--slews", "4", "--repeats", "1"]),
    "bench_pointing": (["--repeats", "5"], ["--repeats", "1"]),
    "bench_slew_table": (["--sample", "200"], ["--sample", "20"]),
    "bench_demo": (["--repeats", "3"], ["--repeats", "1", "--pingpong", "500"]),
    "bench_transfer": (["--repeats", "7"], ["--repeats", "1"]),
    "bench_milp": ([], ["--time-limit", "10"]),
    "bench_growth": (["--repeats", "1"], ["--pointing", "151", "301", "--slew", "30", "60"]),
    "bench_kernels": (["--repeats", "200"], ["--repeats", "20"]),
    "bench_compare": ([], ["--runs", "4", "--slews", "2"]),
    "bench_constellation": ([], ["--scenario", "config/scenario_constellation3.yaml"]),
    "bench_urgent": ([], ["--targets", "2"]),
    "bench_realtime": ([], ["--seconds", "20"]),
}
TARGETS = {"slew_ms": 15.0, "slew_ratio": 2.5, "pointing_s": 0.30, "grid_min": 2.0,
           "ros_vs_pingpong": 2.0, "transfer_ms": 10.0, "growth_ratio": 1.3, "growth_spread": 2,
           "compare_s": 300.0, "realtime_p99_ms": 20.0, "realtime_hz": 10.0}


def run(name: str, args: list[str]) -> tuple[dict | None, float, str]:
    """(the bench's last JSON line, wall seconds, why it failed or "")."""
    cmd = [sys.executable, str(BENCH / f"{name}.py"), *args, "--json"]
    print(f"== {name}: {' '.join(cmd[1:])}", flush=True)
    t0 = time.monotonic()
    proc = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.PIPE, text=True)
    last = None
    for line in proc.stdout:
        sys.stdout.write(line)
        if line.strip().startswith("{"):
            last = line
    code = proc.wait()
    wall = time.monotonic() - t0
    if code != 0:
        return None, wall, f"exit code {code}"
    try:
        return json.loads(last), wall, ""
    except (TypeError, ValueError):
        return None, wall, "no JSON line"


def _met(ok: bool) -> str:
    return "met" if ok else "**not met**"


def rows_of(name: str, out: dict) -> list[tuple[str, str, str, str]]:
    """(figure, value, peer or floor, target) rows of one bench's JSON."""
    if name == "bench_slew":
        ptr, peers = out["ptr_ms"], out.get("peers_ms") or {}
        peer_text = ", ".join(f"{k} {v:.1f} ms" for k, v in peers.items()) or "not run"
        strongest = min(peers.values()) if peers else None
        ratio = f"; peer/PTR {strongest / ptr:.2f}x" if strongest else ""
        fails = f"failures PTR {out.get('ptr_failures', '?')}, peer {out.get('peer_failures', '?')}"
        target = f"<= {TARGETS['slew_ms']:g} ms: {_met(ptr <= TARGETS['slew_ms'])}"
        if strongest:
            target += f"; >= {TARGETS['slew_ratio']:g}x peer: {_met(strongest / ptr >= TARGETS['slew_ratio'])}"
        return [("minimum-time slew, median", f"{ptr:.1f} ms", f"{peer_text}{ratio}; {fails}", target)]
    if name == "bench_pointing":
        wall = out["wall_s"]
        head = out.get("path", "")
        others = {k[len("wall_s_"):]: v for k, v in out.items() if k.startswith("wall_s_") and k != f"wall_s_{head}"}
        peer_text = ", ".join(f"{p} {v:.3f} s ({v / wall:.2f}x)" for p, v in others.items())
        return [(f"601-node pointing incl. construction ({head or 'defaults'})", f"{wall:.3f} s", peer_text,
                 f"<= {TARGETS['pointing_s']:g} s: {_met(wall <= TARGETS['pointing_s'])}")]
    if name == "bench_slew_table":
        grid = out["grid_min"]
        return [("8,800-slew grid, 2 workers (extrapolated)", f"{grid:.2f} min", "",
                 f"<= {TARGETS['grid_min']:g} min: {_met(grid <= TARGETS['grid_min'])}")]
    if name == "bench_demo":
        rtf, ros, floor = out["rtf"], out["ros_ms_per_step"], out["pingpong_ms"]
        return [("closed loop through ROS, 10 Hz, recorder on", f"{rtf:.0f}x real time",
                 f"ROS {ros:.3f} ms/step; ping-pong {floor:.3f} ms ({ros / floor:.1f}x)",
                 f"ROS <= {TARGETS['ros_vs_pingpong']:g}x ping-pong: "
                 f"{_met(ros <= TARGETS['ros_vs_pingpong'] * floor)}")]
    if name == "bench_growth":
        rows = []
        for problem, g in ((p, out[p]) for p in ("pointing", "slew") if p in out):
            its = f"PTR iterations {min(g['iterations'])}-{max(g['iterations'])}"
            target = ""
            if problem == "pointing":
                target = (f"<= {TARGETS['growth_ratio']:g}x of linear: "
                          f"{_met(g['max_fit_ratio'] <= TARGETS['growth_ratio'])}; iterations flat (+-1): "
                          f"{_met(g['iteration_spread'] <= TARGETS['growth_spread'])}")
            rows.append((f"{problem} time per PTR iteration, K = {g['K'][0]}-{g['K'][-1]}",
                         f"{g['max_fit_ratio']:.2f}x of linear (largest)", its, target))
        return rows
    if name == "bench_kernels":
        return [("Riccati Newton system, slew (factor + 2 solves)", f"{out['newton_us']:.0f} us",
                 f"{out['factor_gflops']:.2f} / {out['solve_gflops']:.2f} GFlop/s (factor / solve); floor "
                 f"{out['newton_floor_us']:.1f} us at {out['peak_gflops']:.0f} GFlop/s", "")]
    if name == "bench_transfer":
        results = out["results"]
        ours = results["limited_newton"]["median_ms"]
        peers = ", ".join(f"{k} {v['median_ms']:.1f} ms" for k, v in results.items()
                          if k != "limited_newton" and isinstance(v, dict) and v.get("median_ms") is not None)
        return [("Bryson-Ho transfer (single shooting)", f"{ours:.2f} ms", peers,
                 f"<= {TARGETS['transfer_ms']:g} ms: {_met(ours <= TARGETS['transfer_ms'])}")]
    if name == "bench_milp":
        return [("MILP scheduler, default scenario", f"{out['count']} targets in {out['time_s']:.1f} s",
                 f"greedy {out['greedy']} targets in {out['greedy_s']:.2f} s; largest window gap {out['gap']:.2g}",
                 f">= greedy within {out['time_limit_s']:g} s: "
                 f"{_met(out['count'] >= out['greedy'] and out['time_s'] <= out['time_limit_s'] + 5)}")]
    if name == "bench_compare":
        wall = out["wall_s"]
        return [(f"gnc compare, {out['runs']} runs x the schedule and {out['slews']} slews, {out['workers']} workers",
                 f"{wall:.0f} s", f"planning {out['plan_s']:.0f} s; load {out['load_before']:.1f} -> "
                 f"{out['load_after']:.1f}", f"<= {TARGETS['compare_s']:g} s: {_met(wall <= TARGETS['compare_s'])}")]
    if name == "bench_constellation":
        return [(f"constellation N = {out['satellites']} planned ({out['scheduler']}), Dask LocalCluster of "
                 f"{out['workers']}", f"{out['wall_s']:.0f} s",
                 f"assign {out['assign_s']:.0f} s, pointing {out['pointing_s']:.0f} s; {out['total']} targets "
                 f"({out['single_name']} alone {out['single']}); PTR converged {out['converged']}/{out['planned']}, "
                 f"Table 4 {out['table4']}; load {out['load_before']:.1f} -> {out['load_after']:.1f}", "")]
    if name == "bench_urgent":
        ref, gains = out["to_reference"], out["to_gains"]
        timed = gains["p50"] == gains["p50"]                      # NaN: run with --no-gains
        design = (f"-> new gains {gains['p50']:.1f} / {gains['max']:.1f} s; " if timed
                  else "gains not timed (--no-gains); ")
        return [(f"urgent target mid-pass, request -> new reference, p50 / max of {out['targets']}",
                 f"{ref['p50']:.1f} / {ref['max']:.1f} s",
                 f"{design}scheduler {out['schedule']['p50']:.1f}, replan {out['replan']['p50']:.1f} s (p50); observed "
                 f"{out['observed']}/{out['targets']}, replans converged {out['converged']}, within the "
                 f"{out['lead_s']}-s lead {out['within_lead']}; load {out['load_before']:.1f} -> "
                 f"{out['load_after']:.1f}", "")]
    if name == "bench_realtime":
        return [realtime_row(r, out["seconds"]) for r in out["rates"].values()]
    return []


def realtime_row(r: dict, seconds: float) -> tuple[str, str, str, str]:
    """One rate of bench_realtime: the latency, the steps without a fresh torque, where the time goes."""
    lat, st, p = r["latency"], r["stages"], r["planner"]
    if p.get("solved_in_run"):
        solve = f"planner solved in {p['solve_wall_s']:.1f} s from {p['solve_start_s']:.0f} s into the loop"
    elif p.get("solve_start_s") is not None:
        solve = f"planner solving from {p['solve_start_s']:.0f} s into the loop to its end (no result in the run)"
    else:
        solve = "planner: no solve in the run"
    where = (f"p99 CPU: estimator filter {st['estimator_filter_cpu']['p99_ms']:.2f} ms, tracker "
             f"{st['tracker_answer_cpu']['p99_ms']:.2f} ms; p99 wall: plant step {st['plant_step']['p99_ms']:.2f} ms, "
             f"estimator {st['estimator_step']['p99_ms']:.2f} ms, tracker {st['tracker_answer']['p99_ms']:.2f} ms")
    unmatched = f", {r['unmatched']} answers matching no step" if r.get("unmatched") else ""
    peer = (f"no fresh torque {r['missing']} of {r['steps']} steps (late {r['late']}{unmatched}); {where}; {solve}; "
            f"load {r['load_average'][0]:.1f}")
    target, rate = "", f"{r['rate_hz']:g}"
    if r["rate_hz"] == TARGETS["realtime_hz"] and not r.get("loop_priority"):
        target = (f"0 steps without a fresh torque: {_met(r['missing'] == 0)}; p99 <= {TARGETS['realtime_p99_ms']:g} "
                  f"ms: {_met(lat['p99_ms'] <= TARGETS['realtime_p99_ms'])}")
    nice = f", loop at {r['loop_priority']}" if r.get("loop_priority") else ""
    return (f"sensor-to-torque latency at {rate} Hz, p50 / p99 / max, {seconds:g}-s run, planner solving + busy "
            f"process{nice}", f"{lat['p50_ms']:.1f} / {lat['p99_ms']:.1f} / {lat['max_ms']:.1f} ms", peer, target)


def detail_tables(outputs: dict) -> list[str]:
    """The growth table (bench_growth) and the floor table (bench_kernels), Markdown lines."""
    lines = []
    g = outputs.get("bench_growth")
    if g:
        lines += ["", "## Growth with the horizon (`bench_growth`, CPU time per PTR iteration)", "",
                  "| problem | K | ms per PTR iteration | linear fit | ratio | PTR iterations | interior-point "
                  "iterations per subproblem |", "|---|---|---|---|---|---|---|"]
        for problem in ("pointing", "slew"):
            if problem not in g:
                continue
            p = g[problem]
            a, b = p["fit"]
            for K, t, it, ipm in zip(p["K"], p["cpu_ms_per_iter"], p["iterations"], p["solver_iterations"]):
                fit = a + b * K
                lines.append(f"| {problem} | {K} | {t:.2f} | {fit:.2f} | {t / fit:.2f} | {it} | {ipm:.1f} |")
    k = outputs.get("bench_kernels")
    if k:
        lines += ["", "## The floor (`bench_kernels`): the Riccati Newton system against a perfect kernel", "",
                  f"factor {k['factor_flops'] / 1e3:.0f} kflop at {k['factor_gflops']:.2f} GFlop/s, solve "
                  f"{k['solve_flops'] / 1e3:.1f} kflop at {k['solve_gflops']:.2f} GFlop/s (slew, K = {k['K']}); "
                  f"peak of one core {k['peak_gflops']:.1f} GFlop/s.", "",
                  "| path | kflop per Newton system | PTR x interior-point iterations | kernels at the measured "
                  "rate [ms] | perfect kernel [ms] |", "|---|---|---|---|---|"]
        for name, p in k.get("paths", {}).items():
            lines.append(f"| {name} | {p['newton_kflop']:.0f} | {p['ptr_iterations']} x {p['ipm_iterations']:.1f} | "
                         f"{p['kernel_ms']:.2f} | {p['floor_ms']:.3f} |")
    return lines


def machine() -> str:
    load = " ".join(f"{x:.2f}" for x in os.getloadavg())
    return (f"{datetime.now(timezone.utc):%Y-%m-%d %H:%M} UTC, {platform.node()}, {os.cpu_count()} CPUs, "
            f"Python {platform.python_version()}, load average {load} (1, 5, 15 min)")


ROW_BENCH = re.compile(r"\(`(bench_\w+)`")
TABLE_HEAD = "| figure | value | peer or floor (same run) | target |"


def _bench_of(text: str) -> str | None:
    """The bench a row's first cell or a section's heading names (a FAILED row: the name alone)."""
    m = ROW_BENCH.search(text)
    return m.group(1) if m else (text.strip() if text.strip() in RUNS else None)


def parse_summary(text: str) -> dict:
    """A written summary's parts: ``title``, ``dates`` (the lines before the table), ``rows`` [(bench, line)]
    and ``sections`` [(bench, lines)] (each ``## `` table after the main one)."""
    lines = text.splitlines()
    out = {"title": lines[0] if lines else "# Bench summary", "dates": [], "rows": [], "sections": []}
    part = "dates"
    for line in lines[1:]:
        if line.startswith(TABLE_HEAD):
            part = "rows"
        elif line.startswith("## "):
            part = "sections"
            out["sections"].append((_bench_of(line), [line]))
        elif part == "dates" and line.strip():
            out["dates"].append(line)
        elif part == "rows" and line.startswith("| ") and not line.startswith("|---"):
            out["rows"].append((_bench_of(line.split("|")[1]), line))
        elif part == "sections":
            out["sections"][-1][1].append(line)
    return out


def merged_summary(old: str, ran: list[str], rows: list[tuple[str, str]], sections: list[str], dates: str) -> str:
    """``old`` (a written summary) with the rows and tables of the benches ``ran`` replaced: ``rows`` [(bench,
    table line)] and ``sections`` (Markdown lines of their tables); ``dates`` a line dating the re-run rows
    (it replaces an earlier line for the same benches)."""
    prev = parse_summary(old)
    key = dates.split(":")[0]
    date_lines = [d for d in prev["dates"] if not d.startswith(key)] + [dates]
    by_name: dict = {}
    for name, line in prev["rows"]:
        by_name.setdefault(name, []).append(line)
    for name in ran:
        by_name[name] = [line for n, line in rows if n == name]
    order = [*RUNS, *(n for n in by_name if n not in RUNS)]
    table = [TABLE_HEAD, "|---|---|---|---|", *(line for n in order for line in by_name.get(n, []))]
    kept = [line for name, lines in prev["sections"] if name not in ran for line in ["", *lines]]
    body = [prev["title"], "", *(x for d in date_lines for x in (d, "")), *table, *_trim(kept), *sections, ""]
    return "\n".join(body)


def _trim(lines: list[str]) -> list[str]:
    """Section lines without the blank lines a parse left at their ends (one blank line between sections)."""
    out: list[str] = []
    for line in lines:
        if line.strip() or (out and out[-1].strip()):
            out.append(line)
    while out and not out[-1].strip():
        out.pop()
    return ([""] + out) if out and out[0].strip() else out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="small samples: a smoke run, not figures")
    ap.add_argument("--only", nargs="+", choices=tuple(RUNS),
                    help="run only these benches; their rows replace theirs in an existing --output")
    ap.add_argument("--output", type=Path, default=REPO / "docs" / "bench_summary.md")
    args = ap.parse_args(argv)
    started = machine()
    rows, failed, outputs = [], [], {}
    names = list(args.only or RUNS)
    for name in names:
        out, wall, why = run(name, RUNS[name][1 if args.quick else 0])
        outputs[name] = out
        if out is None:
            failed.append(f"{name}: {why}")
            rows.append((name, (name, "FAILED", why, "")))
            continue
        try:
            rows += [(name, (f"{fig} (`{name}`, {wall:.0f} s)", *rest)) for fig, *rest in rows_of(name, out)]
        except (KeyError, TypeError, ZeroDivisionError) as exc:
            failed.append(f"{name}: unexpected JSON ({exc!r})")
            rows.append((name, (name, "FAILED", f"unexpected JSON ({exc!r})", "")))
    lines = [(name, f"| {' | '.join(r)} |") for name, r in rows]
    if args.only and args.output.exists():
        dates = f"Rows of {', '.join(names)} (`--only`{', quick' if args.quick else ''}): started {started}; " \
                f"ended {machine()}."
        text = merged_summary(args.output.read_text(encoding="utf-8"), names, lines, detail_tables(outputs), dates)
    else:
        table = [TABLE_HEAD, "|---|---|---|---|", *(line for _, line in lines)]
        text = "\n".join([f"# Bench summary{' (quick: not figures)' if args.quick else ''}", "",
                          f"Started {started}; ended {machine()}.", "", *table, *detail_tables(outputs), ""])
    print("\n" + text)
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(text, encoding="utf-8")
    print(f"written to {args.output}")
    if failed:
        print("bench failures: " + "; ".join(failed), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
