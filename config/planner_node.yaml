# ros2 run spacecraft_gnc planner_node --ros-args --params-file config/planner_node.yaml
planner_node:
  ros__parameters:
    spacecraft_file: ""          # empty: config/spacecraft_table1.yaml (Table 1)
    max_iterations: 0            # PTR iteration limit; 0: Table 2's
    publish_unconverged: false   # a failed solve is reported on /gnc/planner_status, not published
    slew_table_file: ""          # EstimateSlew table; empty: config/slew_table.csv
