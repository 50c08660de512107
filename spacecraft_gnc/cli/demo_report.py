"""The lines ``gnc demo`` prints after a run: the reference, the loop, Table 5 from the bag and in process (and
with the estimate fed back, the truth-fed loop and the estimation error), transport, bag check, message
accounting and time base (docs/recording.md)."""
from __future__ import annotations


def report_lines(s: dict) -> list[str]:
    """The demo's printed summary of ``summary.json``'s dict, one string per line."""
    cl, ip, ol = s.get("closed_loop") or {}, s["in_process"]["closed_loop"], s["in_process"]["open_loop"]
    lines = [
        f"reference: {s['reference']['K']} nodes, converged={s['reference']['converged']} in "
        f"{s['reference']['iterations']} PTR iterations ({s['reference']['solve_time_s']:.1f} s)",
        f"loop: {s['states_recorded']}/{s['steps'] + 1} states recorded, lock-step complete: "
        f"{s['lockstep_complete']}, real-time factor {s['real_time_factor']:.1f}x "
        f"({s['sim_time_s']:.0f} s sim in {s['loop_wall_time_s']:.1f} s)",
        "Table 5 metrics            q_e_max    q_e_avg    w_e_max    w_e_avg"
        + ("   (closed loop: the estimate fed back)" if "estimation" in s else ""),
        f"  closed loop (from bag)  {_row(cl)}",
        f"  closed loop (in-proc.)  {_row(ip)}",
        f"  open loop (in-proc.)    {_row(ol)}",
        *_onboard_lines(s),
        _transport_line(s),
        f"bag check: rosbags and mcap readers agree: {s['bag_check']['agree']} "
        f"({s['bag_check']['mcap_message_count']} messages) {'; '.join(s['bag_check']['problems'])}",
        _messages_line(s["messages"]),
        f"time base: every header stamp within {s['time_base']['control_step_s']:g} s of a recorded /clock "
        f"value: {s['time_base']['one_base']}{_others_text(s)}",
        f"summary: {s['run_dir']}/summary.json",
    ]
    return lines


def _transport_line(s: dict) -> str:
    if "transport_max_state_diff" not in s:
        return f"transport: not compared ({s.get('problem', 'no in-process loop')})"
    flown = s.get("designs", {}).get("flown", [])
    return (f"transport: max |x_bag - x_in-process| = {s['transport_max_state_diff']:.3g}"
            + (f" ({len(flown)} designs flown)" if len(flown) > 1 else ""))


def _onboard_lines(s: dict) -> list[str]:
    """With the estimate in the loop: the truth-fed loop's metrics beside, and the estimation error."""
    if "estimation" not in s:
        return []
    e, ip = s["estimation"], s["estimation"]["in_process"]
    return [f"  truth feedback (in-p.)  {_row(s['in_process']['truth_feedback'])}",
            f"estimation: attitude error max {e.get('attitude_error_max_arcsec', float('nan')):.1f} / RMS "
            f"{e.get('attitude_error_rms_arcsec', float('nan')):.1f} arcsec from the bag ({e['estimates_recorded']} "
            f"estimates); in process {ip['attitude_error_max_arcsec']:.1f} / {ip['attitude_error_rms_arcsec']:.1f} "
            f"arcsec, NEES {ip['nees_mean']:.2f} (6 dof), NIS {ip['nis_mean']:.2f} (3 dof), "
            f"{ip['updates_used']} updates, {ip['updates_rejected']} rejected"]


def _others_text(s: dict) -> str:
    """The /diagnostics of nodes outside the run (a live viewer): counted apart, named here."""
    others = sorted(s["time_base"].get("other_publishers")
                    or s["messages"]["topics"].get("/diagnostics", {}).get("others", {}))
    return f" (also on /diagnostics, outside the run: {', '.join(others)})" if others else ""


def _messages_line(m: dict) -> str:
    if m["complete"]:
        total = sum(v["recorded"] for v in m["topics"].values())
        return f"messages: published = recorded on all {len(m['topics'])} topics ({total} messages, 0 lost)"
    bad = ", ".join(f"{t} {v['recorded']}/{v['published']}" for t, v in m["topics"].items() if v["lost"])
    return f"messages: LOST {m['lost']} (recorded/published: {bad})"


def _row(m: dict) -> str:
    """One line of the Table 5 metrics (nan where the run has none)."""
    q_max, q_avg, w_max, w_avg = (m.get(k, float("nan")) for k in ("q_e_max", "q_e_avg", "w_e_max", "w_e_avg"))
    return f"{q_max:9.5f}  {q_avg:9.5f}  {w_max:9.2e}  {w_avg:9.2e}"
