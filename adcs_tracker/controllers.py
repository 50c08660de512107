"""The controllers a tracker can fly against one reference, by name (ROS-free; docs/comparison.md).

``tvlqr``: the paper's finite-horizon TV-LQR about the reference (``adcs_tracker.lqr.design_tracker``, eqs.
80-84); ``eigenaxis`` and ``bang_coast_bang``: the classical baselines flying the reference's targets
(``adcs_tracker.baselines.baseline_for_reference``). Each has TrackerGains' interface (``N``, ``t``,
``dt_steps``, ``x_ref``, ``feedforward(k)``, ``command(k, x)``, ``command_info(k, x)``), so the same loop
(``adcs_tracker.simulate.simulate``, the tracker node) flies any of them.
"""
from __future__ import annotations

from adcs_planner.spacecraft import Spacecraft, default_spacecraft

from .baselines import BASELINES, baseline_for_reference
from .lqr import ALPHA_DEFAULT, design_tracker

CONTROLLERS = ("tvlqr",) + BASELINES


def design_controller(reference, spacecraft: Spacecraft | None = None, controller: str = "tvlqr",
                      dt: float | None = None, alpha: float = ALPHA_DEFAULT, Q=None, R=None, **options):
    """The controller ``controller`` (one of CONTROLLERS) for ``reference`` on the design model
    ``spacecraft`` (default Table 1, nominal J) at the control step ``dt``. ``alpha``, ``Q``, ``R`` and
    ``options`` go to the TV-LQR's design; a baseline takes only ``options`` (its law's: omega_n, zeta,
    rate_limit, ...) and ignores the LQR weights. ValueError naming ``controller`` for another name."""
    sc = spacecraft if spacecraft is not None else default_spacecraft()
    if controller == "tvlqr":
        return design_tracker(reference, sc, dt=dt, Q=Q, R=R, alpha=alpha, **options)
    if controller in BASELINES:
        return baseline_for_reference(controller, reference, sc, dt, **options)
    raise ValueError(f"controller: expected one of {', '.join(CONTROLLERS)}, got {controller!r}")


class SwitchedController:
    """Several designs for one reference flown one after the other, as a tracker whose parameters are
    changed during a run flies them: ``laws[i]`` commands steps ``first_steps[i]`` up to the next one's.

    It has the designs' common interface (``command``, ``command_info``, ``feedforward`` by step; the step
    grid and the reference, ``t``, ``dt_steps``, ``x_ref``, ... of the first, which all share), so
    :func:`adcs_tracker.simulate.simulate` flies it as one controller. ValueError when the designs are not
    on one step grid or ``first_steps`` does not start at 0 and increase."""

    def __init__(self, laws, first_steps):
        import numpy as np
        self.laws, self.first_steps = list(laws), [int(k) for k in first_steps]
        if not self.laws or len(self.laws) != len(self.first_steps):
            raise ValueError("laws: one first step per design, at least one design")
        if self.first_steps[0] != 0 or any(b <= a for a, b in zip(self.first_steps, self.first_steps[1:])):
            raise ValueError(f"first_steps: must start at 0 and increase, got {self.first_steps}")
        base = self.laws[0]
        for law in self.laws[1:]:
            if law.N != base.N or not np.array_equal(law.t, base.t):
                raise ValueError(f"laws: not on one step grid ({base.N} and {law.N} steps)")

    def __getattr__(self, name):
        if name in ("laws", "first_steps"):     # not set yet (a copy being built): no recursion
            raise AttributeError(name)
        return getattr(self.laws[0], name)      # the grid and the reference: shared by every law

    def law(self, k: int):
        """The design commanding step ``k``."""
        from bisect import bisect_right
        return self.laws[bisect_right(self.first_steps, int(k)) - 1]

    def command(self, k: int, x):
        return self.law(k).command(k, x)

    def command_info(self, k: int, x) -> dict:
        return self.law(k).command_info(k, x)

    def feedforward(self, k: int):
        return self.law(k).feedforward(k)
