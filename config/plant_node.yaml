# ros2 run spacecraft_gnc plant_node --ros-args --params-file config/plant_node.yaml
plant_node:
  ros__parameters:
    mode: lockstep               # lockstep (deterministic, faster than real time) | realtime
    dt: 0.1                      # real-time step and the step of a missing command [s]
    inertia: perturbed           # perturbed (J~, eq. 76) | nominal (J)
    spacecraft_file: ""
    missing_command: hold        # hold the last applied torque | zero
    command_timeout: 1.0         # lock-step: wall seconds to wait for a step's command
    disturbance_torque: [0.0, 0.0, 0.0]   # constant, body axes [N m]
    momentum_limit: true         # enforce |r_i| <= r_max
