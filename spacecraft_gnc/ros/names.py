"""The one table of the suite's topic and service names (defaults: every one is remappable with --ros-args -r).

Nodes, the recorder, the CLI and the tests take their names from here; nothing else spells ``/gnc/...``.
"""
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

#: What a run records by default (the recorder's ``topics``).
RUN_TOPICS = (SCHEDULE, REFERENCE, STATE, TORQUE, TRACKING_ERROR, PLANNER_STATUS, CLOCK)

#: The message type of each of the suite's own topics. /clock (rosgraph_msgs/msg/Clock) is not one of
#: them: whoever records it takes the type and QoS its publisher offers.
TOPIC_TYPES = {
    SCHEDULE: "spacecraft_gnc_msgs/msg/PointingSchedule",
    REFERENCE: "spacecraft_gnc_msgs/msg/ReferenceTrajectory",
    STATE: "spacecraft_gnc_msgs/msg/GyrostatState",
    TORQUE: "spacecraft_gnc_msgs/msg/RotorTorque",
    TRACKING_ERROR: "spacecraft_gnc_msgs/msg/TrackingError",
    PLANNER_STATUS: "spacecraft_gnc_msgs/msg/PlannerStatus",
    PLANT_STATUS: "std_msgs/msg/String",
}
