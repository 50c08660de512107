"""Read a recorded closed-loop run back and compute what the demo reports (ROS-free: rosbags only).

``analyze_run`` rebuilds the reference and the state/torque histories from the bag, computes the Table 5
metrics of the recorded closed loop (adcs_tracker.simulate.reference_metrics), and, for comparison, runs
the in-process open- and closed-loop simulations of the same reference with the same core functions the
nodes call, flown with the designs the tracker recorded (:mod:`.designs`: its parameters as they were at
each step, a live change included). The ROS transport must add no error: ``transport_max_state_diff``
<= 1e-6. A bag without the designs gets no transport comparison: ``designs.problem`` says why.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adcs_planner.reference import ReferenceTrajectory

from ..ros import names
from ..ros.conversions import reference_from_msg, state_array
from .designs import flown_designs, stamp_ns


@dataclass
class RecordedRun:
    reference: ReferenceTrajectory
    states: np.ndarray          # (n, 11) by step (first received state per step)
    steps: np.ndarray           # (n,) the step indices present
    torques: np.ndarray         # (m, 4) commanded torque by step
    torque_steps: np.ndarray
    counts: dict                # messages per topic
    plant_status: dict | None
    namespace: str = names.NAMESPACE
    reference_id: str = ""
    stamps: np.ndarray = None   # (n,) [ns] the states' stamps, by step as ``steps``
    run_id: str = ""


@dataclass
class RecordedEstimation:
    """An onboard run's recorded estimate beside its recorded true state, at the control steps holding
    both (``state_estimate`` and ``attitude_estimate`` of the run, ``state``). The plant publishes no true
    gyro bias, so the bias estimate has no truth to compare with."""
    steps: np.ndarray           # (n,) control steps
    attitude_error: np.ndarray  # (n, 3) a of the true attitude w.r.t. the estimate [rad], body axes (O5)
    sigma: np.ndarray           # (n, 6) sqrt(diag P) of the published covariance [rad, rad/s]
    bias: np.ndarray            # (n, 3) the gyro-bias estimate [rad/s]


def status_dict(msg) -> dict:
    """A PlantStatus message (rosbags or rclpy) as a plain dict of its fields (the header left out)."""
    fields = getattr(msg, "__dataclass_fields__", None) or msg.get_fields_and_field_types()
    return {k: getattr(msg, k) for k in fields if k not in ("header", "__msgtype__")}


def run_namespaces(topics) -> list[str]:
    """The namespaces of a bag's topics that hold a run: those with a ``reference_trajectory`` recorded
    (``/gnc``, ``/sat1``, ...), sorted."""
    suffix = "/" + names.REFERENCE
    return sorted({t[:-len(suffix)] or "/" for t in topics if t.endswith(suffix)})


def pick_namespace(run_dir, topics, namespace: str | None) -> str:
    """``namespace`` checked against the bag's runs, or the bag's only run namespace when it is None.
    ValueError naming the namespaces there are (none, several, or not this one)."""
    found = run_namespaces(topics)
    if namespace is not None:
        ns = "/" + namespace.strip("/")
        if ns not in found:
            raise ValueError(f"{run_dir}: no {names.absolute(names.REFERENCE, ns)} message recorded; the runs "
                             f"recorded are under {', '.join(found) or 'no namespace'}")
        return ns
    if not found:
        raise ValueError(f"{run_dir}: no run recorded (no */{names.REFERENCE} topic among "
                         f"{len(list(topics))} topics)")
    if len(found) > 1:
        raise ValueError(f"{run_dir}: runs of {len(found)} namespaces recorded ({', '.join(found)}); "
                         f"pick one with --namespace")
    return found[0]


def load_recorded_run(run_dir, namespace: str | None = None, data=None) -> RecordedRun:
    """The last reference recorded under ``namespace`` (default: the bag's only run namespace) and the
    states and torques of the plant's last run on it (a bag may hold several satellites, references and
    runs). ``data``: the bag as :func:`~spacecraft_gnc.bag.reader.read_run` returns it, if already read."""
    from .reader import read_run
    data = read_run(run_dir) if data is None else data
    counts = {topic: len(msgs) for topic, msgs in data.items()}
    namespace = pick_namespace(run_dir, [t for t, msgs in data.items() if msgs], namespace)
    topic = {rel: names.absolute(rel, namespace) for rel in (names.REFERENCE, names.STATE, names.TORQUE,
                                                              names.PLANT_STATUS)}
    refs = data.get(topic[names.REFERENCE], [])
    if not refs:
        raise ValueError(f"{run_dir}: no {topic[names.REFERENCE]} message recorded")
    last = refs[-1][1]
    reference = reference_from_msg(last)
    states = [m for _, m in data.get(topic[names.STATE], []) if m.reference_id == last.reference_id]
    run_id = states[-1].run_id if states else ""
    by_step: dict[int, np.ndarray] = {}
    stamp_by_step: dict[int, int] = {}
    for m in states:
        if m.run_id == run_id and int(m.step) not in by_step:
            by_step[int(m.step)], stamp_by_step[int(m.step)] = state_array(m), stamp_ns(m.header)
    cmd_by_step: dict[int, np.ndarray] = {}
    for _, m in data.get(topic[names.TORQUE], []):
        if m.run_id == run_id:
            cmd_by_step.setdefault(int(m.step), np.asarray(m.torque, dtype=float))
    steps = np.array(sorted(by_step), dtype=int)
    tsteps = np.array(sorted(cmd_by_step), dtype=int)
    status = [m for _, m in data.get(topic[names.PLANT_STATUS], []) if m.run_id == run_id]
    return RecordedRun(reference=reference,
                       states=np.array([by_step[k] for k in steps]).reshape(-1, 11),
                       steps=steps,
                       torques=np.array([cmd_by_step[k] for k in tsteps]).reshape(-1, 4),
                       torque_steps=tsteps, counts=counts,
                       plant_status=status_dict(status[-1]) if status else None, namespace=namespace,
                       reference_id=last.reference_id,
                       stamps=np.array([stamp_by_step[k] for k in steps], dtype=np.int64), run_id=run_id)


def recorded_estimation(data, run: RecordedRun) -> RecordedEstimation | None:
    """The estimate the bag holds for ``run`` (its namespace and run id), or None when it holds none (a
    plain run: the tracker fed the truth, no estimator)."""
    from adcs_tracker.mekf import attitude_error
    est_topic, cov_topic = (names.absolute(rel, run.namespace) for rel in (names.STATE_ESTIMATE,
                                                                          names.ATTITUDE_ESTIMATE))
    x_hat, cov = {}, {}
    for _, m in data.get(est_topic, []):
        if m.run_id == run.run_id:
            x_hat.setdefault(int(m.step), state_array(m))
    for _, m in data.get(cov_topic, []):
        if m.run_id == run.run_id:
            b = m.gyro_bias
            cov.setdefault(int(m.step), (np.asarray(m.covariance, dtype=float).reshape(6, 6), [b.x, b.y, b.z]))
    steps = np.array([k for k in run.steps if int(k) in x_hat and int(k) in cov], dtype=int)
    if not len(steps):
        return None
    x = run.states[np.searchsorted(run.steps, steps)]
    q_hat = np.array([x_hat[int(k)][:4] for k in steps])
    P = np.array([cov[int(k)][0] for k in steps])
    return RecordedEstimation(steps=steps, attitude_error=attitude_error(q_hat, x[:, :4]),
                              sigma=np.sqrt(np.diagonal(P, axis1=-2, axis2=-1)),
                              bias=np.array([cov[int(k)][1] for k in steps], dtype=float))


@dataclass
class RunEvaluation:
    """A recorded run next to the in-process loops of the same reference (what summary and plots use)."""
    run: RecordedRun
    gains: object               # adcs_tracker.lqr.TrackerGains
    closed_loop: object         # adcs_tracker.simulate.SimResult, in process
    open_loop: object
    summary: dict


def analyze_run(run_dir, dt: float = 0.1, alpha: float | None = None, spacecraft=None,
                namespace: str | None = None) -> dict:
    return evaluate_run(run_dir, dt, alpha, spacecraft, namespace).summary


def evaluate_run(run_dir, dt: float = 0.1, alpha: float | None = None, spacecraft=None,
                 namespace: str | None = None, data=None, onboard_seed: int | None = None) -> RunEvaluation:
    """The run recorded under ``namespace`` (default: the bag's only one; :func:`load_recorded_run`)
    next to the in-process loops of its reference, flown with the designs the bag records
    (:func:`.designs.flown_designs`). ``dt`` and ``alpha`` are used only for a bag without designs, for
    the in-process loops alone (no transport comparison: ``designs.problem`` says why). ``onboard_seed``:
    the run had the estimate in the loop (plant sensors and estimator seeded so): the in-process closed
    loop is the estimate-fed chain of that seed, the truth-fed loop and the recorded estimation error are
    reported beside it."""
    from adcs_planner.spacecraft import default_spacecraft
    from adcs_tracker.lqr import ALPHA_DEFAULT, design_tracker
    from adcs_tracker.simulate import reference_metrics, simulate

    if data is None:                   # read once: the states, the designs and the estimates
        from .reader import read_run
        data = read_run(run_dir)
    run = load_recorded_run(run_dir, namespace, data)
    sc = spacecraft or default_spacecraft()
    flown = flown_designs(data, run, sc)
    gains = flown.controller
    if gains is None:
        gains = design_tracker(run.reference, sc, dt=dt, alpha=ALPHA_DEFAULT if alpha is None else alpha)
    N = gains.N
    complete = len(run.steps) == N + 1 and np.array_equal(run.steps, np.arange(N + 1))
    onboard = {} if onboard_seed is None else {"feedback": "estimate", "seed": int(onboard_seed)}
    closed = simulate(gains, closed_loop=True, plant_spacecraft=sc.perturbed(), **onboard)
    open_ = simulate(gains, closed_loop=False, plant_spacecraft=sc.perturbed())
    out = {
        "namespace": run.namespace, "schedule_id": run.reference.schedule_id,
        "reference": {"K": run.reference.K, "horizon_s": float(run.reference.t[-1] - run.reference.t[0]),
                      "converged": bool(run.reference.report.converged),
                      "iterations": int(run.reference.report.iterations),
                      "solve_time_s": float(run.reference.report.solve_time_s),
                      "J_vc": float(run.reference.report.J_vc), "J_tr": float(run.reference.report.J_tr)},
        "control_step_s": float(gains.dt), "steps": N, "designs": flown.summary(),
        "states_recorded": int(len(run.steps)), "torques_recorded": int(len(run.torque_steps)),
        "lockstep_complete": bool(complete),
        "message_counts": run.counts, "plant": run.plant_status,
        "in_process": {"closed_loop": _metrics(reference_metrics(closed, gains, run.reference)),
                       "open_loop": _metrics(reference_metrics(open_, gains, run.reference))},
    }
    if onboard:
        truth = simulate(gains, closed_loop=True, plant_spacecraft=sc.perturbed())
        out["in_process"]["truth_feedback"] = _metrics(reference_metrics(truth, gains, run.reference))
        out["estimation"] = _estimation(data, run, closed)
    _transport(out, run, gains, closed, complete, flown)
    return RunEvaluation(run=run, gains=gains, closed_loop=closed, open_loop=open_, summary=out)


def _transport(out: dict, run: RecordedRun, gains, closed, complete: bool, flown) -> None:
    """The recorded closed loop's metrics and, when the designs flown are known, its difference from the
    in-process loop (``transport_max_*``); otherwise ``problem`` says what is missing."""
    from adcs_tracker.simulate import SimResult, reference_metrics
    N = gains.N
    if not complete:
        out["closed_loop"] = None
        out["problem"] = f"{N + 1 - len(run.steps)} state(s) missing from the recording"
        return
    recorded = SimResult(mode="closed_loop", t=gains.t.copy(), x=run.states,
                         u_cmd=_pad(run.torques, N), u_applied=_pad(run.torques, N))
    out["closed_loop"] = _metrics(reference_metrics(recorded, gains, run.reference))
    if flown.controller is None:
        out["problem"] = f"not compared with the in-process loop: {flown.problem}"
        return
    out["transport_max_state_diff"] = float(np.max(np.abs(run.states - closed.x)))
    out["transport_max_metric_diff"] = float(max(
        abs(out["closed_loop"][k] - out["in_process"]["closed_loop"][k])
        for k in ("q_e_max", "q_e_avg", "w_e_max", "w_e_avg")))


def _estimation(data, run: RecordedRun, closed) -> dict:
    """The recorded estimate's attitude error w.r.t. the recorded state (max, RMS [arcsec]) and the
    in-process chain's (its log), for the summary."""
    from adcs_tracker.mekf import attitude_error
    from adcs_tracker.onboard import estimation_metrics
    topic = names.absolute(names.STATE_ESTIMATE, run.namespace)
    run_id = None
    by_step = {}
    for _, m in data.get(topic, []):
        run_id = m.run_id
        by_step.setdefault((m.run_id, int(m.step)), state_array(m))
    arcsec = np.degrees(1.0) * 3600.0
    out = {"estimates_recorded": int(sum(1 for k in by_step if k[0] == run_id))}
    steps = [k for k in run.steps if (run_id, int(k)) in by_step]
    if steps:
        x_hat = np.array([by_step[(run_id, int(k))] for k in steps])
        x = run.states[np.searchsorted(run.steps, steps)]
        a = np.linalg.norm(attitude_error(x_hat[:, :4], x[:, :4]), axis=1)
        out.update(attitude_error_max_arcsec=float(a.max() * arcsec),
                   attitude_error_rms_arcsec=float(np.sqrt(np.mean(a ** 2)) * arcsec))
    m = estimation_metrics(closed.estimation)
    out["in_process"] = {"attitude_error_max_arcsec": float(m["attitude_error_max"][0] * arcsec),
                         "attitude_error_rms_arcsec": float(m["attitude_error_rms"][0] * arcsec),
                         "nees_mean": float(m["nees_mean"][0]), "nis_mean": float(m["nis_mean"][0]),
                         "updates_used": int(m["used"][0]), "updates_rejected": int(m["rejected"][0])}
    return out


def _pad(u: np.ndarray, n: int) -> np.ndarray:
    return u if len(u) == n else np.vstack([u, np.zeros((n - len(u), 4))])[:n]


def _metrics(m: dict) -> dict:
    keep = ("q_e_max", "q_e_avg", "w_e_max", "w_e_avg", "max_abs_torque", "max_abs_rotor_momentum")
    out = {k: float(m[k]) for k in keep if k in m}
    if "observation_nodes" in m:
        out["observation_nodes"] = {k: float(v) for k, v in m["observation_nodes"].items() if k != "n"}
    return out
