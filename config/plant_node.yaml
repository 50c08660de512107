# ros2 run spacecraft_gnc plant_node --ros-args --params-file config/plant_node.yaml
# "/**/plant_node" matches the node in any namespace (default /gnc; -r __ns:=/sat1 moves it).
/**/plant_node:
  ros__parameters:
    # configure and activate at start-up; false: wait for the lifecycle services (<node>/change_state)
    autostart: true
    # lockstep (advance when the step's command arrives; publishes /clock) or realtime (fixed-rate wall-clock
    # timer) [lockstep | realtime]
    mode: lockstep
    # real-time step, and the step used when a command is missing [s] [0.0001…10]
    dt: 0.1
    # plant inertia: perturbed (J~, eq. 76) or nominal (J) [perturbed | nominal]
    inertia: perturbed
    # YAML spacecraft file; empty: Table 1
    spacecraft_file: ""
    # the body frame's name (GyrostatState.child_frame_id)
    body_frame: body
    # rule for a missing command: hold the last applied torque, or zero [hold | zero] (live: ros2 param set)
    missing_command: hold
    # lock-step: wall seconds to wait for a step's command before applying the missing-command rule
    # [0.001…600] (live: ros2 param set)
    command_timeout: 1.0
    # constant disturbance torque in body axes [N m] (live: ros2 param set)
    disturbance_torque: [0.0, 0.0, 0.0]
    # enforce |r_i| <= r_max
    momentum_limit: true
    # run references whose PTR solve did not converge
    accept_unconverged: false
    # simulated seconds between the viewer messages (pose, /tf) of a run; 0: with every state. A state is
    # always published [0…3600]
    viz_period: 0.0
    # names of rotors 0..3 (the columns of A_r): the labels of every rotor array (rotor_momentum, torque,
    # feedforward); on /diagnostics
    wheel_names: [rw1, rw2, rw3, rw4]
    # the simulation: builtin (adcs_tracker.plant, RK4) or basilisk (Basilisk's spacecraft hub and reaction
    # wheels; `make setup-basilisk`; needs a physical inertia) [builtin | basilisk]
    backend: builtin
    # publish the gyro, star tracker and tachometers (the plant steps by the gyro's period inside each
    # command); false: the paper's loop, the state only
    sensors: false
    # sensor models (YAML); empty: config/sensors.yaml
    sensors_file: ""
    # star-tracker outages as a YAML list of [t_start, t_end] [s] on the reference's clock, e.g. '[[270,
    # 330]]'; empty: the sensors file's
    star_tracker_outages: ""
    # seed of the sensors' noise (each run starts its sensors from it) [0…2.14748e+09]
    sensor_seed: 0
    # the gyro's frame (sensor_msgs/Imu header; body -> it on /tf_static)
    gyro_frame: gyro
    # the star tracker's sensor frame (body -> it on /tf_static)
    star_tracker_frame: star_tracker
    # fly Monte Carlo run S of dispersions_file (its inertia, rotor axes, initial errors, disturbances,
    # actuators, command delay; its sensor on measured_state, for the tracker's feedback:=measured) instead of
    # the inertia case; -1: off [-1…2.14748e+09]
    dispersion_seed: -1
    # the dispersions of dispersion_seed (YAML); empty: config/dispersions.yaml
    dispersions_file: ""
