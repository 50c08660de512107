# foxglove_node parameters (spacecraft_gnc/nodes/foxglove_node.py; docs/foxglove.md).
#   foxglove_node --ros-args --params-file config/foxglove_node.yaml [-p port:=8766] [-r __ns:=/sat1]
# then open ws://127.0.0.1:8765 in Foxglove with config/foxglove_layout.json.
# A misspelled key is refused at start-up (exit 2, the key named).
/**/foxglove_node:
  ros__parameters:
    host: 127.0.0.1          # loopback only; 0.0.0.0 shows the run to the network (logged as a warning)
    port: 8765               # 0-65535 (0: any free port, logged); a port in use ends the node with exit 2
    # The suite's run topics (spacecraft_gnc.ros.names.RUN_TOPICS, the default): known types, subscribed
    # at start-up. Relative names resolve in the node's namespace (/gnc by default); /clock, /diagnostics
    # and /tf are global. Any other topic added here is found in the ROS graph once it has a publisher.
    topics:
      - pointing_schedule
      - reference_trajectory
      - state
      - torque_command
      - tracking_error
      - planner_status
      - plant_status
      - /clock
      - /diagnostics
      - pose                 # geometry_msgs/PoseStamped: the flown attitude in eci (plant)
      - reference_sample     # the reference at each answered step (tracker)
      - reference_pose       # geometry_msgs/PoseStamped: the reference attitude (tracker)
      - line_of_sight        # visualization_msgs/MarkerArray: boresights and targets (tracker)
      - /tf                  # eci -> body (plant), eci -> body_reference (tracker)
    discovery_period: 1.0    # [s] 0.05-60: graph polling for topics of unknown type not subscribed yet
    queue_depth: 1000        # 1-100000: KEEP_LAST depth of each subscription
    client_backlog: 16384    # 16-1000000: messages buffered per client (a slow client loses its oldest beyond)
