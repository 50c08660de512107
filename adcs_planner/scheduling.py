"""Pointing schedulers for the remote-sensing scenario (attitude paper, sections V.B and VI.B).

A schedule picks (ground point, node) pairs; each pick becomes an :class:`AttitudeTarget` whose desired
attitude is the pointing frame towards that GP at that node (``Scenario.pointing_quaternions``) and whose
desired body rate is zero. The pointing problem adds the rate term at the node before, at and after each
observation (section V.B), so between two observations at nodes k < k' the spacecraft is free to slew only
on the ``k' - k - 2`` seconds between the rate-window edges.

Two schedulers:

- :func:`heuristic_schedule` — the paper's manually designed pattern: regions in access order, a sweep of
  33 GPs per region on 1-s samples, no return to a finished region, five of the six regions. The sweep is
  three scan lines of 11 GPs (grid columns 0, 5, 10) traversed along the ground track at one GP per second:
  the orbital motion carries an almost inertially fixed boresight from one GP to the next (8 km in ~1.07 s),
  which is what makes 1-s samples with zero-rate windows dynamically realizable; the cross-track "whisk"
  and the pitch-back happen between lines. Gaps between lines and regions are the paper's minimums (2 s
  intra-region, 15 s inter-region) or longer when the double-integrator estimate asks for it.
- :func:`greedy_schedule` — the paper's future work: a scheduler that uses the minimum-time slew estimator
  (:class:`adcs_planner.slew_table.SlewEstimator` interface, ``estimate(q_from, q_to)``) to chain, from
  the current observation, the unobserved accessible GP that can be observed earliest. It fits more GPs
  in the same window.

Transition rule (both schedulers, :func:`transition_feasible`): observing B at node k + dt after A at node k
is allowed when the attitude change is at most ``hold_rate * dt`` (small drift corrections that a FOH torque
can make with zero node rates), or when ``margin * T_min + pad <= dt - 2`` (a rest-to-rest slew between the
rate windows).
"""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from .quaternion import error_quaternion, quat_align, quat_angle, quat_to_axis_angle
from .slew_time import double_integrator_time, rest_to_rest_time
from .scenario import Scenario
from .schedule import AttitudeTarget, PointingSchedule

HOLD_RATE = math.radians(0.05)     # [rad/s] attitude drift a zero-node-rate interval can absorb
SLEW_MARGIN = 1.25                 # FOH on 1-s nodes is slower than the continuous-time minimum
SLEW_PAD = 1.0                     # [s]


# --- slew-time models ------------------------------------------------------------------------------------

def relative_axis_angle(q_from, q_to) -> tuple[np.ndarray, np.ndarray]:
    """Body-frame eigenaxis (..., 3) and angle (...) [rad] of the rotation q_from -> q_to (q_from^+ q_to)."""
    return quat_to_axis_angle(error_quaternion(q_from, q_to))


class DoubleIntegratorEstimator:
    """An estimator with the ``SlewEstimator`` interface from the double-integrator model. It is the
    heuristic's own "insight" model and a stand-in for tests; it is NOT the slew table."""

    def __init__(self, spacecraft=None):
        if spacecraft is None:
            from .spacecraft import default_spacecraft
            spacecraft = default_spacecraft()
        self.spacecraft = spacecraft

    def estimate_axis_angle(self, axis, angle_rad, method: str = "table"):
        axis = np.atleast_2d(axis)
        T = double_integrator_time(angle_rad, axis, self.spacecraft)
        return np.atleast_1d(T), np.full(np.shape(np.atleast_1d(T)), np.nan), None

    def estimate(self, q_from, q_to):
        axis, angle = relative_axis_angle(q_from, q_to)
        return float(double_integrator_time(angle, axis, self.spacecraft)), float("nan")


def estimate_times(estimator, q_from, q_to) -> np.ndarray:
    """Minimum slew times for many pairs at once: the estimator's vectorized ``estimate_axis_angle`` when
    it has one, else a loop over ``estimate(q_from, q_to)``."""
    q_from = np.atleast_2d(q_from)
    q_to = np.atleast_2d(q_to)
    q_from, q_to = np.broadcast_arrays(q_from, q_to)
    if len(q_to) == 0:
        return np.zeros(0)
    if hasattr(estimator, "estimate_axis_angle"):
        axis, angle = relative_axis_angle(q_from, q_to)
        T = np.zeros(len(angle))
        big = angle > 1e-9
        if big.any():
            T[big] = np.asarray(estimator.estimate_axis_angle(axis[big], angle[big])[0], dtype=float)
        return T
    return np.array([estimator.estimate(a, b)[0] for a, b in zip(q_from, q_to)], dtype=float)


def transition_feasible(angle, t_slew, dt, hold_rate=HOLD_RATE, margin=SLEW_MARGIN, pad=SLEW_PAD):
    """The scheduling rule of the module docstring (vectorized)."""
    dt = np.asarray(dt, dtype=float)
    return (np.asarray(angle) <= hold_rate * dt) | (margin * np.asarray(t_slew) + pad <= dt - 2.0)


# --- the pointing table ---------------------------------------------------------------------------------

@dataclass
class PointingTable:
    """Desired attitudes and access of every GP at every node, computed once per scenario."""
    scenario: Scenario
    q: np.ndarray            # (N, K, 4)
    access: np.ndarray       # (N, K) bool
    off_nadir: np.ndarray    # (N, K) [rad]
    q_nadir: np.ndarray      # (K, 4) pointing frame towards the sub-satellite direction

    @classmethod
    def build(cls, scenario: Scenario) -> "PointingTable":
        from .scenario import pointing_frame_quaternion
        geo = scenario.geometry()
        r, v = scenario.sat_state()
        q = pointing_frame_quaternion(geo["los"], r[None], v[None])
        q_nadir = pointing_frame_quaternion(-r / np.linalg.norm(r, axis=-1, keepdims=True), r, v)
        return cls(scenario, q, geo["access"], geo["off_nadir"], q_nadir)


def _table(scenario_or_table) -> PointingTable:
    if isinstance(scenario_or_table, PointingTable):
        return scenario_or_table
    return PointingTable.build(scenario_or_table)


def schedule_from_picks(table: PointingTable, picks, schedule_id: str, **settings) -> PointingSchedule:
    """A :class:`PointingSchedule` from (gp, node) picks: zero desired rate, observation targets, sign
    continuity of consecutive quaternions (the eq. 17 cost is sign-sensitive), start at rest pointing at
    nadir, end at rest (eq. 24) with a free final attitude."""
    sc = table.scenario
    t = sc.times
    q0 = table.q_nadir[0]
    targets = []
    prev = q0
    for gp, k in sorted(picks, key=lambda p: p[1]):
        q = quat_align(table.q[gp, k], prev)
        prev = q
        targets.append(AttitudeTarget(t=float(t[k]), q=tuple(float(v) for v in q), w=(0.0, 0.0, 0.0),
                                      rate_constrained=True, observation=True, label=sc.gp_label(gp)))
    return PointingSchedule(schedule_id=schedule_id, horizon=float(sc.horizon), K=int(sc.K),
                            q0=tuple(float(v) for v in q0), targets=targets, **settings)


def picks_of(schedule: PointingSchedule, scenario: Scenario) -> list[tuple[int, int]]:
    """Recover (gp, node) pairs from a schedule built by this module (labels + times)."""
    gp = scenario.ground_points()
    names = [r.name for r in scenario.regions]
    n = scenario.grid_n
    out = []
    for tg in schedule.targets:
        region, rc = tg.label.split("/")
        ri = names.index(region)
        row, col = int(rc[1:3]), int(rc[4:6])
        idx = np.flatnonzero((gp["region"] == ri) & (gp["index"] == row * n + col))[0]
        out.append((int(idx), int(round(tg.t / scenario.dt))))
    return out


# --- (a) the paper's heuristic ------------------------------------------------------------------------

def sweep_order(n: int = 11, columns=(0, 5, 10)) -> list[list[int]]:
    """Scan lines of the heuristic sweep: for each grid column, the within-region GP indices of rows
    0..n-1 (rows advance along the ground track, so the orbital motion carries the boresight along)."""
    return [[row * n + c for row in range(n)] for c in columns]


def _earliest(table, q_from, k_from, gp, k_min, est, k_max, hold_rate, margin, pad):
    """Earliest node >= k_min at which ``gp`` is accessible and reachable from (q_from, k_from)."""
    for k in range(max(k_min, k_from + 1), k_max + 1):
        if not table.access[gp, k]:
            continue
        q_to = table.q[gp, k]
        ang = float(quat_angle(q_from, q_to))
        T = 0.0 if ang <= hold_rate * (k - k_from) else float(estimate_times(est, q_from, q_to)[0])
        if transition_feasible(ang, T, k - k_from, hold_rate, margin, pad):
            return k
    return None


def _sweep_region(table, region, start_q, start_k, est, line_gap, region_gap, hold_rate, margin, pad,
                  columns, first):
    """Schedule one region's sweep (3 lines x 11 GPs on consecutive seconds). None if it does not fit."""
    sc = table.scenario
    gp = sc.ground_points()
    base = np.flatnonzero(gp["region"] == region)
    k_last = sc.K - 2                                          # rate window needs node k + 1
    picks = []
    q, k = start_q, start_k
    for li, line in enumerate(sweep_order(sc.grid_n, columns)):
        ids = base[line]
        gap = (1 if first else region_gap) if li == 0 else line_gap
        k_min = k + gap
        while True:
            k0 = _earliest(table, q, k, ids[0], k_min, est, k_last - len(ids) + 1, hold_rate, margin, pad)
            if k0 is None:
                return None
            ks = k0 + np.arange(len(ids))
            if table.access[ids, ks].all():
                qs = table.q[ids, ks]
                ang = quat_angle(qs[:-1], qs[1:])
                if np.all(ang <= hold_rate):
                    break
            k_min = k0 + 1
        picks += list(zip(ids.tolist(), ks.tolist()))
        q, k = table.q[ids[-1], ks[-1]], int(ks[-1])
    return picks


def heuristic_schedule(scenario, n_regions: int | None = 5, columns=(0, 5, 10), line_gap: int = 2,
                       region_gap: int = 15, estimator=None, hold_rate: float = HOLD_RATE,
                       margin: float = SLEW_MARGIN, pad: float = SLEW_PAD, schedule_id: str = "heuristic",
                       **settings) -> PointingSchedule:
    """The paper's heuristic schedule (section V.B): regions in order of first access, a 33-GP sweep per
    region (:func:`sweep_order`), no return to a finished region, ``n_regions`` regions (the paper visits
    five of six; the subset that fits the most GPs wins, ties to the smallest total slew angle).

    ``line_gap``/``region_gap`` [s] are the minimum node gaps between scan lines and between regions (the
    paper's 2-s and 15-s slew insights); a gap grows until ``estimator`` (default: the double-integrator
    model, the paper's "insight" level) says the slew fits. ``settings`` go to :class:`PointingSchedule`
    (gamma, rho, form, ...)."""
    table = _table(scenario)
    sc = table.scenario
    est = estimator if estimator is not None else DoubleIntegratorEstimator()
    order = [i for _, i in sorted((ra[0], i) for i, ra in enumerate(sc.region_access()) if np.isfinite(ra[0]))]
    count = len(order) if n_regions is None else min(n_regions, len(order))
    best = None
    for subset in itertools.combinations(order, count):
        picks, q, k, first = [], table.q_nadir[0], 0, True
        for region in subset:
            got = _sweep_region(table, region, q, k, est, line_gap, region_gap, hold_rate, margin, pad,
                                columns, first)
            if got is None:
                continue                                       # skipped; never returned to
            picks += got
            q, k, first = table.q[got[-1][0], got[-1][1]], got[-1][1], False
        qs = np.array([table.q[g, kk] for g, kk in picks]) if picks else np.zeros((0, 4))
        slew = float(np.sum(quat_angle(qs[:-1], qs[1:]))) if len(qs) > 1 else 0.0
        key = (len(picks), -slew)
        if best is None or key > best[0]:
            best = (key, picks)
    return schedule_from_picks(table, best[1] if best else [], schedule_id, **settings)


# --- (b) greedy throughput scheduler with the slew estimator -----------------------------------------

def run_lengths(table: PointingTable, hold_rate: float = HOLD_RATE) -> tuple[np.ndarray, np.ndarray]:
    """Along-track runs: ``step_ok[n, k]`` when GP n at node k can be followed by the next GP of its scan
    column (row + 1) at node k + 1 within the hold rule, and ``L[n, k]`` the length of the run of such
    1-s steps that starts at (n, k). Backward recursion over nodes, vectorized over GPs."""
    sc = table.scenario
    gp = sc.ground_points()
    N, K = table.access.shape
    n = sc.grid_n
    has_next = gp["row"] < n - 1
    nxt = np.where(has_next, np.arange(N) + n, np.arange(N))
    step_ok = np.zeros((N, K), dtype=bool)
    dots = np.abs(np.sum(table.q[:, :-1] * table.q[nxt, 1:], axis=-1))
    ang = 2.0 * np.arccos(np.clip(dots, -1.0, 1.0))
    step_ok[:, :-1] = has_next[:, None] & table.access[:, :-1] & table.access[nxt, 1:] & (ang <= hold_rate)
    L = table.access.astype(int)
    for k in range(K - 2, -1, -1):
        L[:, k] = np.where(step_ok[:, k], 1 + L[nxt, k + 1], L[:, k])
    return step_ok, L


def greedy_schedule(scenario, estimator=None, max_gap: int = 90, hold_rate: float = HOLD_RATE,
                    margin: float = SLEW_MARGIN, pad: float = SLEW_PAD, max_targets: int | None = None,
                    batch: int = 64, min_run: int = 3, schedule_id: str = "greedy", progress=None,
                    **settings) -> PointingSchedule:
    """Greedy throughput scheduler (the paper's future work). From the current observation (attitude q at
    node k) it considers every unobserved GP n accessible at a node k' in the next ``max_gap`` seconds,
    the along-track run of L GPs that can follow it at 1-s steps (:func:`run_lengths`), and picks the
    reachable start with the best throughput L / (k' - k + L - 1) (ties: earlier, then smaller attitude
    change); the whole run is scheduled, and the search repeats from its end. "Reachable" is the rule of
    :func:`transition_feasible` with the minimum slew time of ``estimator`` (default
    :func:`adcs_planner.slew_table.default_estimator`); a double-integrator lower bound prunes the pairs
    before the estimator is asked, best score first, ``batch`` pairs at a time. A start that needs a slew
    must open a run of at least ``min_run`` GPs: the penalty form (eq. 17, rho = 1) rather misses a lone GP
    than pays the effort of a slew to it (measured: three lone end-of-window GPs missed by 4.7-5.4 deg
    with ``min_run = 1``)."""
    table = _table(scenario)
    sc = table.scenario
    if estimator is None:
        from .slew_table import default_estimator
        estimator = default_estimator()
    from .spacecraft import default_spacecraft
    craft = default_spacecraft()
    a_opt = float((craft.tau_max() / np.diag(craft.J)).max())     # optimistic accel: lower bound on T
    step_ok, L_all = run_lengths(table, hold_rate)
    N, K = table.access.shape
    nxt = np.minimum(np.arange(N) + sc.grid_n, N - 1)
    k_last = K - 2                                                # rate window needs node k + 1
    done = np.zeros(N, dtype=bool)
    picks: list[tuple[int, int]] = []
    q, k = table.q_nadir[0], 0
    while k < k_last and (max_targets is None or len(picks) < max_targets):
        ks = np.arange(k + 1, min(k + max_gap, k_last) + 1)
        if len(ks) == 0:
            break
        dt = (ks - k).astype(float)
        acc = table.access[:, ks] & ~done[:, None]                               # (N, G)
        ang = 2.0 * np.arccos(np.clip(np.abs(table.q[:, ks] @ q), -1.0, 1.0))      # (N, G)
        hold_ok = acc & (ang <= hold_rate * dt[None])
        L = np.minimum(L_all[:, ks], k_last - ks[None] + 1)
        maybe = (acc & ~hold_ok & (margin * rest_to_rest_time(ang, a_opt) + pad <= dt[None] - 2.0)
                 & (L >= min_run))
        score = np.where(hold_ok | maybe, L / (dt[None] + np.maximum(L, 1) - 1.0), -1.0)
        cn, cg = np.nonzero(score > 0)
        if len(cn) == 0:
            break
        order = np.lexsort((ang[cn, cg], cg, -score[cn, cg]))
        cn, cg = cn[order], cg[order]
        chosen = None
        for b in range(0, len(cn), batch):
            bn, bg = cn[b:b + batch], cg[b:b + batch]
            ok = hold_ok[bn, bg].copy()
            need = ~ok
            if need.any():
                T = estimate_times(estimator, np.broadcast_to(q, (int(need.sum()), 4)),
                                   table.q[bn[need], ks[bg[need]]])
                ok[need] = transition_feasible(ang[bn[need], bg[need]], T, dt[bg[need]], hold_rate, margin, pad)
            if ok.any():
                i = int(np.argmax(ok))
                chosen = (int(bn[i]), int(ks[bg[i]]))
                break
        if chosen is None:
            break
        n_, k_ = chosen
        while True:                                                  # take the run
            picks.append((n_, k_))
            done[n_] = True
            if (max_targets is not None and len(picks) >= max_targets) or k_ >= k_last:
                break
            m = int(nxt[n_])
            if not step_ok[n_, k_] or done[m]:
                break
            n_, k_ = m, k_ + 1
        q, k = table.q[n_, k_], k_
        if progress is not None:
            progress(k)
    return schedule_from_picks(table, picks, schedule_id, **settings)


def schedule_stats(schedule: PointingSchedule) -> dict:
    """Target count, regions visited, time span and the largest attitude step between targets."""
    regions = sorted({tg.label.split("/")[0] for tg in schedule.targets if "/" in tg.label})
    qs = schedule.quaternions
    steps = quat_angle(qs[:-1], qs[1:]) if len(qs) > 1 else np.zeros(0)
    t = schedule.times
    return {"schedule_id": schedule.schedule_id, "targets": len(schedule.targets), "regions": regions,
            "t_first": float(t.min()) if len(t) else float("nan"),
            "t_last": float(t.max()) if len(t) else float("nan"),
            "max_step_deg": float(np.degrees(steps.max())) if len(steps) else 0.0}


SCHEDULERS = ("heuristic", "greedy")


def make_schedule(scenario, scheduler: str = "heuristic"):
    """(schedule, pointing table, info) from a scenario with the named scheduler (``SCHEDULERS``); info
    says which scheduler and slew estimator were used and how long it took. Greedy falls back to the
    double-integrator estimator, with a warning, when the slew table cannot be loaded."""
    import logging
    import time

    if scheduler not in SCHEDULERS:
        raise ValueError(f"scheduler: must be one of {SCHEDULERS}, got {scheduler!r}")
    t0 = time.perf_counter()
    table = PointingTable.build(scenario)
    info = {"scheduler": scheduler}
    if scheduler == "heuristic":
        sched = heuristic_schedule(table)
        info["estimator"] = "double-integrator (gap sizing)"
    else:
        try:
            from .slew_table import default_estimator
            est = default_estimator()
            info["estimator"] = "slew table"
        except Exception as exc:                                          # table missing or unusable
            logging.getLogger(__name__).warning("slew table unavailable (%s); greedy uses the "
                                                "double-integrator model", exc)
            est = DoubleIntegratorEstimator()
            info["estimator"] = "double-integrator (slew table unavailable)"
        sched = greedy_schedule(table, estimator=est)
    info["schedule_time_s"] = time.perf_counter() - t0
    return sched, table, info
