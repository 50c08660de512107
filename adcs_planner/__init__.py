"""Attitude planning core (ROS-free): gyrostat model, PTR sequential convex programming,
minimum-time slews, slew tables, remote-sensing scenario, schedules and multi-target pointing.

Nothing in this package imports rclpy; the ROS adapters live in ``*_node`` modules.
"""
