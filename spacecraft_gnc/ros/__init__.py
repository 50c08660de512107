"""The ROS 2 layer: runtime, parameters, QoS, names, message conversions, node processes."""
