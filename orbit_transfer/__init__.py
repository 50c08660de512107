"""Minimum-time continuous-thrust orbit transfers by indirect shooting (Thorne & Hall), ROS-free.

Canonical units throughout this package: mu = 1, r0 = 1 DU (initial orbit radius), m0 = 1.

Entry point: ``solve_transfer(TransferRequest(radius=..., thrust=..., mdot=...)) -> TransferSolution``.

Modules: ``transfer`` (request/solution types, input rules), ``solve`` (the staged driver), ``cases`` and
``lowering`` (the problem in each coordinate set), ``stages`` (one method run with its history), the
solution methods on plain arrays ``shooting`` (single), ``multiple_shooting`` and ``continuation``,
``dynamics``, ``problems``, ``models`` (costate models), ``trajectory``, ``sweeps`` (Figs. 4 and 6),
``plots``, ``request`` (the SolveTransfer service edge).
"""
from .solve import solve_transfer
from .trajectory import Trajectory
from .transfer import TransferRequest, TransferSolution, validate

__all__ = ["TransferRequest", "TransferSolution", "Trajectory", "solve_transfer", "validate"]
