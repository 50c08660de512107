"""The suite's nodes, one module each: thin adapters over the cores (ros2 run spacecraft_gnc <name>)."""
