"""Monte Carlo campaigns of the closed loop (ROS-free): N dispersed runs of one reference.

- :func:`make_setup` designs the tracker once on the nominal spacecraft and packs what every run needs
  (:class:`CampaignSetup`, picklable: it is what a Dask or process worker receives).
- :func:`run_seeds` runs a list of seeds as one vectorized batch (``adcs_tracker.batch``; with
  ``backend="basilisk"`` one serial run per seed through ``basilisk_plant.BasiliskPlant``) and returns
  one row per run: ``seed``, ``sampled`` (the dispersed values) and the metrics of ``batch.METRICS``,
  plus the per-node error series for the envelopes.
- :func:`replay` runs one seed through the serial path (``simulate.simulate``, the per-step calls the
  nodes make); it equals the batch run to ~1e-12 (tests).
- :func:`run_campaign` maps chunks of seeds with a caller's ``map_unordered`` (builtin ``map``, a process
  pool or Dask: ``spacecraft_gnc.cli.parallel``), writes every finished chunk to a :class:`ResultsStore`
  (so a stopped campaign resumes where it was) and reports ``progress(n_runs)``.
- :func:`summarize`: mean, median, 95th / 99th percentiles and max of every metric, the worst seeds.
"""
from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from adcs_planner.reference import ReferenceTrajectory
from adcs_planner.spacecraft import Spacecraft

from .batch import METRICS, LoopTables, PlantBatch, loop_metrics, serial_result, simulate_batch
from .dispersions import ONBOARD_SENSORS, Dispersions
from .lqr import design_tracker
from .simulate import simulate

BACKENDS = ("builtin", "basilisk")


@dataclass
class CampaignSetup:
    tables: LoopTables
    nominal: Spacecraft
    dispersions: Dispersions
    orbit: object
    x0: np.ndarray
    fingerprint: str
    backend: str = "builtin"


def make_setup(reference: ReferenceTrajectory, nominal: Spacecraft, dispersions: Dispersions,
               dt: float | None = 0.1, backend: str = "builtin", **design_kw):
    """(setup, gains): the tracker designed on ``nominal`` (design_tracker's ``Q``, ``R``, ``alpha`` in
    ``design_kw``) and the campaign's identity (a hash of the reference, dt, spacecraft and dispersions)."""
    if backend not in BACKENDS:
        raise ValueError(f"backend: expected one of {BACKENDS}, got {backend!r}")
    gains = design_tracker(reference, nominal, dt=dt, **design_kw)
    h = hashlib.sha256()
    for a in (reference.t, reference.x, reference.u, gains.K):
        h.update(np.ascontiguousarray(a, dtype=float).tobytes())
    plain = {k: v for k, v in dispersions.config.items() if k != ONBOARD_SENSORS}    # not flown here
    h.update(json.dumps([plain, nominal.to_dict(), backend], sort_keys=True, default=str).encode())
    setup = CampaignSetup(tables=LoopTables.from_gains(gains), nominal=nominal, dispersions=dispersions,
                          orbit=dispersions.orbit(), x0=np.array(gains.x_ref[0]),
                          fingerprint=h.hexdigest()[:16], backend=backend)
    return setup, gains


def sample_runs(setup: CampaignSetup, seeds) -> list:
    return [setup.dispersions.sample(s, setup.nominal, setup.x0, setup.orbit) for s in seeds]


def replay(gains, setup: CampaignSetup, seed: int, plant_factory=None):
    """(SimResult, row) of one run through the serial path (``simulate.simulate``)."""
    run = sample_runs(setup, [seed])[0]
    sim = simulate(gains, plant_spacecraft=run.spacecraft, x0=run.x0, disturbance=run.disturbance(),
                   sensor=run.sensor(gains.N), actuator=run.actuator(), command_delay=run.delay,
                   plant_factory=plant_factory)
    res = serial_result(sim, gains)
    row = loop_metrics(res, setup.tables, setup.nominal.r_max)[0]
    return sim, {"seed": int(seed), "sampled": run.summary(), **row}


def run_seeds(setup: CampaignSetup, seeds) -> dict:
    """The runs ``seeds`` (a batch, or serial Basilisk runs): {"seeds", "rows", "q_e", "w_e"} with the
    errors at the reference nodes (B, K)."""
    seeds = [int(s) for s in seeds]
    runs = sample_runs(setup, seeds)
    tab = setup.tables
    if setup.backend == "basilisk":
        from .basilisk_plant import BasiliskPlant
        results = [_serial(setup, run, BasiliskPlant) for run in runs]
        q_e = np.concatenate([r.q_e for r in results])
        w_e = np.concatenate([r.w_e for r in results])
        rows = [loop_metrics(r, tab, setup.nominal.r_max)[0] for r in results]
    else:
        r0 = runs[0]
        res = simulate_batch(tab, PlantBatch.from_runs(runs), np.stack([r.x0 for r in runs]),
                             noise=[r.noise_stream() for r in runs], rate_lsb=r0.rate_lsb,
                             torque_lsb=r0.torque_lsb, command_delay=r0.delay)
        rows = loop_metrics(res, tab, setup.nominal.r_max)
        q_e, w_e = res.q_e, res.w_e
    rows = [{"seed": s, "sampled": run.summary(), **row} for s, run, row in zip(seeds, runs, rows)]
    return {"seeds": seeds, "rows": rows, "q_e": q_e[:, tab.node_steps], "w_e": w_e[:, tab.node_steps]}


def _serial(setup, run, plant_factory):
    g = setup.tables
    gains = _GainsView(g)
    sim = simulate(gains, plant_spacecraft=run.spacecraft, x0=run.x0, disturbance=run.disturbance(),
                   sensor=run.sensor(g.N), actuator=run.actuator(), command_delay=run.delay,
                   plant_factory=plant_factory)
    return serial_result(sim, SimpleNamespace(x_ref=g.x_ref, dt_steps=g.dt_steps, u_max=g.u_max))


class _GainsView:
    """TrackerGains' command interface over LoopTables (the steps inside the horizon only)."""

    def __init__(self, tables: LoopTables):
        self.tables, self.t, self.dt_steps, self.u_max = tables, tables.t, tables.dt_steps, tables.u_max
        self.x_ref, self.u_ff, self.N, self.dt = tables.x_ref, tables.u_ff, tables.N, float(tables.dt_steps[0])

    def command(self, k, x):
        from .error_model import error_state
        return np.clip(self.u_ff[k] - self.tables.K[k] @ error_state(x, self.x_ref[k]), -self.u_max, self.u_max)


class ResultsStore:
    """A campaign's results on disk: ``meta.json`` (the campaign's fingerprint and settings),
    ``runs.jsonl`` (one row per run, appended and fsynced per chunk) and ``series/<first>_<last>.npz``
    (q_e, w_e at the reference nodes of those seeds). A store of another campaign is refused."""

    def __init__(self, directory, fingerprint: str, meta: dict | None = None):
        self.dir = Path(directory)
        self.dir.mkdir(parents=True, exist_ok=True)
        (self.dir / "series").mkdir(exist_ok=True)
        meta_path = self.dir / "meta.json"
        if meta_path.exists():
            old = json.loads(meta_path.read_text())
            if old.get("fingerprint") != fingerprint:
                raise ValueError(f"{self.dir}: holds another campaign (fingerprint {old.get('fingerprint')}, "
                                 f"this one {fingerprint}): use another --out or delete it")
        else:
            meta_path.write_text(json.dumps({"fingerprint": fingerprint, **(meta or {})}, indent=1, default=str))
        self.runs_path = self.dir / "runs.jsonl"

    def rows(self) -> list[dict]:
        """Every complete row (a line cut short by a crash is skipped; its run is done again)."""
        if not self.runs_path.exists():
            return []
        out = []
        for line in self.runs_path.read_text().splitlines():
            try:
                out.append(json.loads(line))
            except json.JSONDecodeError:
                continue
        return out

    def done(self) -> set:
        return {r["seed"] for r in self.rows()}

    def append(self, chunk: dict) -> None:
        """Store a chunk: its rows, and every array of it (q_e, w_e; an onboard chunk's NEES and NIS too)."""
        s = chunk["seeds"]
        arrays = {k: v for k, v in chunk.items() if isinstance(v, np.ndarray)}
        np.savez(self.dir / "series" / f"{min(s):07d}_{max(s):07d}.npz", seeds=np.array(s), **arrays)
        with open(self.runs_path, "a") as f:
            for row in chunk["rows"]:
                f.write(json.dumps(row) + "\n")
            f.flush()
            os.fsync(f.fileno())

    def series(self, seeds=None, names=("q_e", "w_e")) -> tuple[np.ndarray, ...]:
        """(seeds, q_e (n, K), w_e (n, K)) of the stored runs (each seed once); ``names``: other per-run
        arrays of the chunks instead (an onboard campaign's "nees", "nis")."""
        got = {}
        for path in sorted((self.dir / "series").glob("*.npz")):
            with np.load(path) as z:
                for i, s in enumerate(z["seeds"].tolist()):
                    got[s] = tuple(z[name][i] for name in names)
        keys = sorted(got if seeds is None else set(seeds) & set(got))
        if not keys:
            return (np.array([], dtype=int),) + tuple(np.empty((0, 0)) for _ in names)
        return (np.array(keys),) + tuple(np.stack([got[k][j] for k in keys]) for j in range(len(names)))


def chunks(seeds, size: int) -> list[list[int]]:
    seeds = list(seeds)
    return [seeds[i:i + size] for i in range(0, len(seeds), max(1, int(size)))]


def run_campaign(setup: CampaignSetup, seeds, store: ResultsStore | None = None, map_unordered=map,
                 progress=None, chunk: int = 250, runner=None) -> list[dict]:
    """Run the seeds not yet in ``store`` in chunks through ``map_unordered``; every finished chunk is
    stored before the next is taken. Returns the rows of all ``seeds`` (stored and new), by seed.
    ``runner``: what runs a chunk, runner(setup, seeds) (default :func:`run_seeds`; the onboard
    campaign's ``onboard_campaign.run_onboard_seeds``)."""
    seeds = [int(s) for s in seeds]
    done = store.done() if store is not None else set()
    todo = [s for s in seeds if s not in done]
    new = []
    for out in map_unordered(partial(runner or run_seeds, setup), chunks(todo, chunk)):
        if store is not None:
            store.append(out)
        new.extend(out["rows"])
        if progress is not None:
            progress(len(out["rows"]))
    rows = {r["seed"]: r for r in (store.rows() if store is not None else [])}
    rows.update({r["seed"]: r for r in new})
    return [rows[s] for s in seeds if s in rows]


def summarize(rows: list[dict], worst: int = 5, by: str = "q_e_max", metrics=METRICS) -> dict:
    """Per metric: mean, median, p95, p99, max over the runs; ``worst``: the seeds of the largest ``by``."""
    out = {"runs": len(rows), "metrics": {}}
    if not rows:
        return out
    for name in metrics:
        v = np.array([r[name] for r in rows], dtype=float)
        out["metrics"][name] = {"mean": float(v.mean()), "median": float(np.median(v)),
                                "p95": float(np.percentile(v, 95)), "p99": float(np.percentile(v, 99)),
                                "max": float(v.max())}
    order = sorted(rows, key=lambda r: r[by], reverse=True)[:worst]
    out["worst_by"] = by
    out["worst"] = [{"seed": r["seed"], **{k: r[k] for k in ("q_e_max", "q_e_max_obs", "q_e_avg",
                                                            "peak_rotor_momentum")}} for r in order]
    return out
