"""Attitude tracking core (ROS-free): error-state model, finite-horizon time-varying LQR,
gyrostat plant simulator with perturbed inertia, open/closed-loop simulation and metrics.
"""
