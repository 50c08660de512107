"""Minimum-time continuous-thrust orbit transfers by indirect shooting (Thorne & Hall), ROS-free.

Canonical units throughout this package: mu = 1, r0 = 1 DU (initial orbit radius), m0 = 1.

Entry point: ``solve_transfer(TransferRequest(radius=..., thrust=..., mdot=...)) -> TransferSolution``.
"""
from .transfer import TransferRequest, TransferSolution, Trajectory, solve_transfer, validate

__all__ = ["TransferRequest", "TransferSolution", "Trajectory", "solve_transfer", "validate"]
