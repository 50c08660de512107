"""Default topic and service names of the suite (every one is remappable with --ros-args -r)."""
SCHEDULE = "/gnc/pointing_schedule"
REFERENCE = "/gnc/reference_trajectory"
STATE = "/gnc/state"
TORQUE = "/gnc/torque_command"
TRACKING_ERROR = "/gnc/tracking_error"
PLANNER_STATUS = "/gnc/planner_status"
PLANT_STATUS = "/gnc/plant_status"
CLOCK = "/clock"
SOLVE_TRANSFER = "/gnc/solve_transfer"
ESTIMATE_SLEW = "/gnc/estimate_slew"

RUN_TOPICS = (SCHEDULE, REFERENCE, STATE, TORQUE, TRACKING_ERROR, PLANNER_STATUS, CLOCK)
