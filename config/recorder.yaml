# recorder_node parameters (spacecraft_gnc/nodes/recorder_node.py; docs/recording.md).
#   recorder_node --ros-args --params-file config/recorder.yaml -p output_dir:=runs/<name>/bag
# output_dir is per run and has no default here: it must name a bag directory that does not exist yet.
/**:
  ros__parameters:
    # The suite's topics (ARCHITECTURE.md). Schedule and reference are latched (RELIABLE + TRANSIENT_LOCAL,
    # depth 1 at the publisher): recorded even when published before the recorder started.
    topics:
      - /gnc/pointing_schedule
      - /gnc/reference_trajectory
      - /gnc/state
      - /gnc/torque_command
      - /gnc/tracking_error
      - /gnc/planner_status
      - /clock
    flush_period: 1.0        # [s] 0.05-60: a SIGKILL loses at most the messages of the last period
    discovery_period: 0.5    # [s] 0.05-10: graph polling for topics not subscribed yet
    log_period: 5.0          # [s] 0-3600: counts in the log (0 = only when the bag is closed)
    queue_depth: 1000        # 1-100000: KEEP_LAST depth of each subscription
    use_sim_time: false      # true: record time = /clock time when taken; false: receive time (system clock)
