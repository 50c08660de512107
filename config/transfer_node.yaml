# transfer_node --ros-args --params-file config/transfer_node.yaml
# "/**/transfer_node" matches the node in any namespace (default /gnc; -r __ns:=/sat1 moves it and its
# service to /sat1/solve_transfer). The defaults in spacecraft_gnc/nodes/transfer_node.py are the same.
# Live: ros2 param set /gnc/transfer_node solve_timeout 30.0 (new requests use it; docs/parameters.md).
# The service edge is in canonical units (mu = 1, r0 = 1 DU, m0 = 1), radians.
/**/transfer_node:
  ros__parameters:
    # rclpy's: the node's clock follows /clock (the plant's simulated time); false with the plant in realtime
    # mode
    use_sim_time: true
    # configure and activate at start-up; false: wait for the lifecycle services (<node>/change_state)
    autostart: true
    # solves run in parallel (pool size) [1…64]
    workers: 2
    # worker pool kind: process (CPU-bound solves, no GIL; a stuck solve's worker is killed) or thread
    # (trusted solvers only: a thread cannot be killed) [process | thread]
    pool: process
    # solutions kept in the LRU cache (0 = no cache) [0…100000]
    cache_size: 128
    # requests solving or queued before new ones are refused as busy [1…100000]
    max_pending: 1000
    # service request/response history depth (a burst beyond the DDS default of 10 must not be dropped)
    # [10…100000]
    qos_depth: 1000
    # seconds a request may wait for a worker, and seconds a solve may run before its worker is killed (live:
    # applies to new requests) [0.1…86400] (live: ros2 param set)
    solve_timeout: 120.0
    # Newton iteration limit used when a request says 0 (0 = the core's default) [0…10000]
    default_max_iterations: 0
    # largest max_iterations a request may ask for [1…10000]
    max_iterations_limit: 500
    # largest trajectory_samples a request may ask for [2…1e+06]
    max_trajectory_samples: 2000
    # largest final_radius accepted [DU] [1…1e+06]
    max_radius: 1000.0
    # auto: multiple shooting for coplanar raising, single otherwise; single: the paper's single shooting with
    # the limiter (18) [auto | single | multiple]
    shooting_method: auto
    # seconds of the direct method (CasADi + IPOPT) for a 3D request the homotopy leaves without an extremal
    # or with a longer one; 0 (default): never (keep below solve_timeout) [0…86400]
    direct_budget: 0.0
    # module:function solving one validated request (tests plug doubles)
    solver: "spacecraft_gnc.service.transfer_request:solve_request"
