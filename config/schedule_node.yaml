# ros2 run spacecraft_gnc schedule_node --ros-args --params-file config/schedule_node.yaml
/**/schedule_node:
  ros__parameters:
    use_sim_time: true           # start_time on the plant's simulated time; false with the plant in realtime mode
    schedule_file: ""            # a schedule (YAML/JSON) to publish; empty: build from the scenario
    scenario_file: ""            # empty: config/scenario_default.yaml
    scheduler: heuristic         # heuristic (the paper's) | greedy (slew-estimator scheduler)
    republish_period: 0.0        # 0: publish once (latched)
    start_time: -1.0             # absolute start [s] on the node's clock; < 0: when the schedule is built
