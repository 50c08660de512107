# foxglove_node parameters (spacecraft_gnc/nodes/foxglove_node.py; docs/foxglove.md).
#   foxglove_node --ros-args --params-file config/foxglove_node.yaml [-p port:=8766] [-r __ns:=/sat1]
# then open ws://127.0.0.1:8765 in Foxglove with config/foxglove_layout.json.
# A misspelled key is refused at start-up (exit 2, the key named).
/**/foxglove_node:
  ros__parameters:
    # Address the WebSocket server binds. The default keeps it on loopback; 0.0.0.0 makes the run visible to
    # the network
    host: 127.0.0.1
    # TCP port of the WebSocket server (0: any free port; the URL is logged) [0…65535]
    port: 8765
    # Topics to forward: relative ones resolve in the node's namespace (default /gnc), absolute ones as given.
    # A topic of a type the suite knows is subscribed at start-up, any other once it has a publisher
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
      - tracker_design       # each gain design flown, latched history (tracker)
      - gyro                 # sensor_msgs/Imu (plant, sensors:=true)
      - star_tracker         # AttitudeMeasurement (plant, sensors:=true)
      - tachometers          # RotorTachometer (plant, sensors:=true)
      - state_estimate       # the MEKF's GyrostatState (estimator_node)
      - attitude_estimate    # covariance and gyro bias (estimator_node)
      - wheel_status         # failed wheels (estimator_node)
      - /tf_static           # body -> gyro, body -> star_tracker (plant)
    # Seconds between polls of the ROS graph for topics not subscribed yet [0.05…60]
    discovery_period: 1.0
    # Depth of each subscription's history (KEEP_LAST) [1…100000]
    queue_depth: 1000
    # Messages buffered per client (the server drops a slow client's oldest ones beyond it). A lock-step run
    # sends thousands a second [16…1e+06]
    client_backlog: 16384
