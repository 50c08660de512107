# ros2 run spacecraft_gnc planner_node --ros-args --params-file config/planner_node.yaml
# Live (ros2 param set): max_iterations, publish_unconverged (the next solve). The others: start-up only.
/**/planner_node:
  ros__parameters:
    use_sim_time: true           # stamps on the plant's simulated time; false with the plant in realtime mode
    autostart: true
    spacecraft_file: ""          # empty: config/spacecraft_table1.yaml (Table 1)
    max_iterations: 0            # PTR iteration limit; 0: Table 2's
    publish_unconverged: false   # a failed solve is reported on planner_status, not published
    slew_table_file: ""          # EstimateSlew table; empty: config/slew_table.csv
