"""Per-iterate progress of a solve, for whoever watches it (the transfer action's feedback). ROS-free.

The Newton loops (:func:`.shooting.limited_newton`, eq. 18; multiple shooting's two damped searches,
rejected trials included) report each iterate as they evaluate it through :func:`iterate`; the stages
(:mod:`.stages`, the driver's fallbacks) label what they run with :func:`stage`. With no observer installed
(:func:`observing`), reporting costs one ``ContextVar`` lookup.

An observer gets one :class:`Progress` per iterate the solve counts, numbered 1, 2, ... as the solution's
``history`` rows are, so the last one reported is the solution's ``iterations``: stages that start on the
point the previous one ended on (the single-shooting polish after multiple shooting) skip that first
iterate, and checks that the solution does not count (the 3D h-vector form check) report nothing.

Stages (the SolveTransfer action's feedback constants): the first iterate of a solve is the initial point,
``model guess`` (the costate models, eqs. 9-17, or the request's guess); then ``single shooting``,
``multiple shooting``, ``polish``, or ``fallback`` for everything the driver runs after a failed first try
(``detail`` says which). Times in TU (the case's ``tf_scale`` applied).
"""
from __future__ import annotations

import math
import time
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass, field
from typing import Callable, Iterator

MODEL_GUESS = "model guess"
SINGLE_SHOOTING = "single shooting"
MULTIPLE_SHOOTING = "multiple shooting"
POLISH = "polish"
FALLBACK = "fallback"
STAGES = (MODEL_GUESS, SINGLE_SHOOTING, MULTIPLE_SHOOTING, POLISH, FALLBACK)


@dataclass(frozen=True)
class Progress:
    """One iterate. ``limiter_factor``: the scale of the step that led to it (eq. 18; 1 = a full Newton
    step; 0 for the initial point); ``elapsed``: seconds since :func:`observing` started."""
    iteration: int
    stage: str
    detail: str
    residual_norm: float
    limiter_factor: float
    time_of_flight: float        # [TU]
    rejected: bool
    elapsed: float


@dataclass
class _Frame:
    name: str
    detail: str
    tf_scale: float
    skip_first: bool = False
    mute: bool = False


@dataclass
class _Watch:
    callback: Callable[[Progress], None]
    started: float = field(default_factory=time.monotonic)
    count: int = 0
    frames: list = field(default_factory=list)


_watch: ContextVar[_Watch | None] = ContextVar("orbit_transfer_progress", default=None)


@contextmanager
def observing(callback: Callable[[Progress], None]) -> Iterator[None]:
    """Report every iterate of the solves run inside to ``callback`` (in the solving thread). A callback
    that raises is dropped (the solve goes on unobserved)."""
    token = _watch.set(_Watch(callback))
    try:
        yield
    finally:
        _watch.reset(token)


@contextmanager
def stage(name: str, detail: str = "", tf_scale: float = 1.0, skip_first: bool = False,
          mute: bool = False) -> Iterator[None]:
    """Label the iterates reported inside (``name``: one of STAGES). ``skip_first``: the first one is the
    previous stage's last (not counted again); ``mute``: none is counted."""
    watch = _watch.get()
    if watch is None:
        yield
        return
    watch.frames.append(_Frame(name, detail or name, float(tf_scale), skip_first, mute))
    try:
        yield
    finally:
        watch.frames.pop()


def iterate(residual_norm: float, tf: float, limiter_factor: float | None = None, rejected: bool = False) -> None:
    """One iterate evaluated: |F|, tf in the case's time unit (scaled to TU here), the factor of the step
    that led to it (None: the first point of a search)."""
    watch = _watch.get()
    if watch is None:
        return
    frame = watch.frames[-1] if watch.frames else _Frame(SINGLE_SHOOTING, SINGLE_SHOOTING, 1.0)
    if frame.mute or any(f.mute for f in watch.frames):
        return
    if frame.skip_first:
        frame.skip_first = False
        return
    watch.count += 1
    if watch.count == 1:
        name = MODEL_GUESS
    elif any(f.name == FALLBACK for f in watch.frames):
        name = FALLBACK
    else:
        name = frame.name
    report = Progress(iteration=watch.count, stage=name, detail=frame.detail, residual_norm=float(residual_norm),
                      limiter_factor=0.0 if limiter_factor is None else float(limiter_factor),
                      time_of_flight=float(tf) * frame.tf_scale if math.isfinite(tf) else math.nan,
                      rejected=bool(rejected), elapsed=time.monotonic() - watch.started)
    try:
        watch.callback(report)
    except Exception:  # noqa: BLE001 - a broken watcher must not break the solve
        _watch.set(None)
