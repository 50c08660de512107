# ros2 run spacecraft_gnc tracker_node --ros-args --params-file config/tracker_node.yaml
# A live controller, alpha, q_weights or r_weights redesigns the current reference at once (docs/parameters.md).
/**/tracker_node:
  ros__parameters:
    # rclpy's: the node's clock follows /clock (the plant's simulated time); false with the plant in realtime
    # mode
    use_sim_time: true
    # configure and activate at start-up; false: wait for the lifecycle services (<node>/change_state)
    autostart: true
    # the law flown: the TV-LQR about the reference, or a classical baseline flying its targets
    # (docs/comparison.md) [tvlqr | eigenaxis | bang_coast_bang] (live: ros2 param set)
    controller: tvlqr
    # control step [s] (snapped so reference nodes are steps); 0: the reference's node spacing [0…100]
    dt: 0.1
    # weight scale at observation nodes (eq. 82) [1…1e+06] (live: ros2 param set)
    alpha: 10.0
    # diagonal of Q (10 values: attitude phi, rate, rotor momentum errors); [0.0]: the default weights (live:
    # ros2 param set)
    q_weights: [0.0]
    # diagonal of R (4 values, rotor torque); [0.0]: the default weights (live: ros2 param set)
    r_weights: [0.0]
    # YAML spacecraft file of the design model; empty: Table 1
    spacecraft_file: ""
    # track references whose solve did not converge (live: ros2 param set)
    accept_unconverged: false
    # child frame of the reference attitude's transform eci -> it on /tf
    reference_frame: body_reference
    # simulated seconds between the reference's viewer messages (reference_sample, reference_pose, /tf) of a
    # run; 0: with every answered step [0…3600]
    viz_period: 0.0
    # payload line of sight in body axes (line_of_sight markers); default body z, the scenario's pointing axis
    boresight: [0.0, 0.0, 1.0]
    # the state the tracker answers: truth (the plant's state, the paper's loop), estimate (the estimator's
    # state_estimate, docs/onboard.md) or measured (a dispersed plant's measured_state, docs/montecarlo.md)
    # [truth | estimate | measured]
    feedback: truth
    # wall seconds the state at a wheel fault's hand-over node waits for the replan (docs/onboard.md; below
    # the plant's command_timeout); 0: no wait [0…600] (live: ros2 param set)
    replan_wait: 0.0
