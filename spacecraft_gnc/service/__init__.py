"""The transfer service's machinery without ROS: jobs (queue, cache, sharing, pool, timeouts), the worker
side, and the response dicts. ``spacecraft_gnc.nodes.transfer_node`` puts it behind the ROS service."""
