# ros2 run spacecraft_gnc schedule_node --ros-args --params-file config/schedule_node.yaml
schedule_node:
  ros__parameters:
    schedule_file: ""            # a schedule (YAML/JSON) to publish; empty: build from the scenario
    scenario_file: ""            # empty: config/scenario_default.yaml
    scheduler: heuristic         # heuristic (the paper's) | greedy (slew-estimator scheduler)
    republish_period: 0.0        # 0: publish once (latched)
