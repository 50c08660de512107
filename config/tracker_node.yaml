# ros2 run spacecraft_gnc tracker_node --ros-args --params-file config/tracker_node.yaml
tracker_node:
  ros__parameters:
    dt: 0.1                      # control step [s] (10 Hz); 0: the reference's node spacing (the paper's 1 s)
    alpha: 10.0                  # weight scale at observation nodes (eq. 82)
    spacecraft_file: ""          # design model; empty: Table 1 with the nominal inertia J
    accept_unconverged: false    # refuse references whose PTR solve did not converge
