"""The one table of the suite's node, topic and service names.

Topic and service names are **relative**: a node resolves them in its namespace, by default
:data:`NAMESPACE` (``/gnc``), so ``--ros-args -r __ns:=/sat1`` moves a whole satellite (``/sat1/state``,
``/sat1/plant_node/...``). ``/clock``, ``/diagnostics``, ``/rosout`` and ``/tf`` are global, as ROS defines
them; a satellite with its own simulated time in a shared domain also remaps ``-r /clock:=/sat1/clock``
(and its transforms ``-r /tf:=/sat1/tf``, or a distinct ``body_frame``).
Every name stays remappable with ``--ros-args -r``.

Nodes, the recorder, the CLI, the SROS2 policy generator and the tests take their names from here; nothing
else spells a topic. :func:`absolute` gives the name a node in ``namespace`` resolves.
"""
from __future__ import annotations

NAMESPACE = "/gnc"

# -- topics (relative) ----------------------------------------------------------------------------------
SCHEDULE = "pointing_schedule"
REFERENCE = "reference_trajectory"
STATE = "state"
TORQUE = "torque_command"
TRACKING_ERROR = "tracking_error"
PLANNER_STATUS = "planner_status"
PLANT_STATUS = "plant_status"
POSE = "pose"                          # the flown attitude (plant), geometry_msgs/PoseStamped
REFERENCE_SAMPLE = "reference_sample"  # the reference at each answered step (tracker)
REFERENCE_POSE = "reference_pose"      # the reference attitude (tracker), geometry_msgs/PoseStamped
LINE_OF_SIGHT = "line_of_sight"        # boresight arrows and target directions (tracker), MarkerArray
TRACKER_DESIGN = "tracker_design"      # TrackerDesign (latched history): each gain design flown (tracker)
# -- the onboard loop: sensors (plant), estimate and wheel status (estimator) --------------------------
GYRO = "gyro"                          # sensor_msgs/Imu, the rate gyro
STAR_TRACKER = "star_tracker"          # AttitudeMeasurement
TACHOMETERS = "tachometers"            # RotorTachometer
STATE_ESTIMATE = "state_estimate"      # GyrostatState, the estimated x_hat
ATTITUDE_ESTIMATE = "attitude_estimate"   # AttitudeEstimate: its covariance and the gyro bias
WHEEL_STATUS = "wheel_status"          # WheelStatus (latched): which wheels may be commanded
# -- a dispersed run (the plant's dispersion_seed): what the tracker sees through the run's sensor -------
MEASURED_STATE = "measured_state"      # GyrostatState, the measured state y_k (docs/montecarlo.md)
# -- global topics --------------------------------------------------------------------------------------
CLOCK = "/clock"
DIAGNOSTICS = "/diagnostics"
ROSOUT = "/rosout"
TF = "/tf"                             # eci -> body (plant), eci -> body_reference (tracker)
TF_STATIC = "/tf_static"               # body -> the sensor frames (plant), latched
PARAMETER_EVENTS = "/parameter_events"
# -- services (relative) --------------------------------------------------------------------------------
SOLVE_TRANSFER = "solve_transfer"
SOLVE_TRANSFER_EVENTS = SOLVE_TRANSFER + "/_service_event"     # rcl's service introspection topic
ESTIMATE_SLEW = "estimate_slew"
INJECT_WHEEL_FAULT = "inject_wheel_fault"   # the plant's wheel-fault service (InjectWheelFault)

# -- nodes (named as their executables) -----------------------------------------------------------------
PLANNER_NODE = "planner_node"
SCHEDULE_NODE = "schedule_node"
TRACKER_NODE = "tracker_node"
PLANT_NODE = "plant_node"
TRANSFER_NODE = "transfer_node"
RECORDER_NODE = "recorder_node"
FOXGLOVE_NODE = "foxglove_node"
ESTIMATOR_NODE = "estimator_node"

#: Managed (lifecycle) nodes: configure, activate, deactivate through ``<node>/change_state``.
LIFECYCLE_NODES = (PLANT_NODE, TRACKER_NODE, PLANNER_NODE, TRANSFER_NODE, ESTIMATOR_NODE)
#: Every suite node offers ``~/alive`` (std_msgs/Empty, never published: its DDS liveliness is the
#: message, ``ros.peers.offer_alive``). The nodes the loop does not exchange messages with are watched there,
#: by each node of this table (``ros.peers.watch_alive``); the loop's own peers on the topics they exchange.
ALIVE = "~/alive"
ALIVE_WATCHED = (SCHEDULE_NODE, TRANSFER_NODE, RECORDER_NODE, ESTIMATOR_NODE)
ALIVE_WATCHERS = {PLANT_NODE: ALIVE_WATCHED, TRACKER_NODE: ALIVE_WATCHED}


def alive_topic(node: str) -> str:
    """The ``~/alive`` of ``node`` as its watchers name it (relative: ``schedule_node/alive``)."""
    return f"{node}/{ALIVE[2:]}"

#: The onboard loop's topics (sensors, the estimate, the wheel status): published only with the plant's
#: sensors on and an estimator running.
ONBOARD_TOPICS = (GYRO, STAR_TRACKER, TACHOMETERS, STATE_ESTIMATE, ATTITUDE_ESTIMATE, WHEEL_STATUS,
                  TF_STATIC)

#: A dispersed run's topics: published only by a plant with a dispersion_seed.
DISPERSED_TOPICS = (MEASURED_STATE,)

#: What a run records by default (the recorder's ``topics``).
RUN_TOPICS = (SCHEDULE, REFERENCE, STATE, TORQUE, TRACKING_ERROR, PLANNER_STATUS, PLANT_STATUS, CLOCK,
              DIAGNOSTICS, POSE, REFERENCE_SAMPLE, REFERENCE_POSE, LINE_OF_SIGHT, TF,
              TRACKER_DESIGN) + ONBOARD_TOPICS + DISPERSED_TOPICS

#: The message type of every topic the suite publishes (keys as above: relative or global).
TOPIC_TYPES = {
    SCHEDULE: "spacecraft_gnc_msgs/msg/PointingSchedule",
    REFERENCE: "spacecraft_gnc_msgs/msg/ReferenceTrajectory",
    STATE: "spacecraft_gnc_msgs/msg/GyrostatState",
    TORQUE: "spacecraft_gnc_msgs/msg/RotorTorque",
    TRACKING_ERROR: "spacecraft_gnc_msgs/msg/TrackingError",
    PLANNER_STATUS: "spacecraft_gnc_msgs/msg/PlannerStatus",
    PLANT_STATUS: "spacecraft_gnc_msgs/msg/PlantStatus",
    CLOCK: "rosgraph_msgs/msg/Clock",
    DIAGNOSTICS: "diagnostic_msgs/msg/DiagnosticArray",
    POSE: "geometry_msgs/msg/PoseStamped",
    REFERENCE_SAMPLE: "spacecraft_gnc_msgs/msg/ReferenceSample",
    REFERENCE_POSE: "geometry_msgs/msg/PoseStamped",
    LINE_OF_SIGHT: "visualization_msgs/msg/MarkerArray",
    TRACKER_DESIGN: "spacecraft_gnc_msgs/msg/TrackerDesign",
    TF: "tf2_msgs/msg/TFMessage",
    TF_STATIC: "tf2_msgs/msg/TFMessage",
    GYRO: "sensor_msgs/msg/Imu",
    STAR_TRACKER: "spacecraft_gnc_msgs/msg/AttitudeMeasurement",
    TACHOMETERS: "spacecraft_gnc_msgs/msg/RotorTachometer",
    STATE_ESTIMATE: "spacecraft_gnc_msgs/msg/GyrostatState",
    MEASURED_STATE: "spacecraft_gnc_msgs/msg/GyrostatState",
    ATTITUDE_ESTIMATE: "spacecraft_gnc_msgs/msg/AttitudeEstimate",
    WHEEL_STATUS: "spacecraft_gnc_msgs/msg/WheelStatus",
    SOLVE_TRANSFER_EVENTS: "spacecraft_gnc_msgs/srv/SolveTransfer_Event",
}
ACTION_TYPES = {
    SOLVE_TRANSFER: "spacecraft_gnc_msgs/action/SolveTransfer",     # beside the service of the same name
}
SERVICE_TYPES = {
    SOLVE_TRANSFER: "spacecraft_gnc_msgs/srv/SolveTransfer",
    ESTIMATE_SLEW: "spacecraft_gnc_msgs/srv/EstimateSlew",
    INJECT_WHEEL_FAULT: "spacecraft_gnc_msgs/srv/InjectWheelFault",
}

#: Each node's own endpoints (besides what every rclpy node has: /rosout, /parameter_events, its parameter
#: and lifecycle services): the SROS2 policy is generated from this table and a test checks it against
#: the running nodes.
ENDPOINTS = {
    SCHEDULE_NODE: {"publishes": (SCHEDULE, DIAGNOSTICS), "subscribes": (CLOCK,)},
    PLANNER_NODE: {"publishes": (REFERENCE, PLANNER_STATUS, DIAGNOSTICS),
                   "subscribes": (SCHEDULE, WHEEL_STATUS, STATE, STATE_ESTIMATE, CLOCK),
                   "serves": (ESTIMATE_SLEW,)},
    TRACKER_NODE: {"publishes": (TORQUE, TRACKING_ERROR, DIAGNOSTICS, REFERENCE_SAMPLE, REFERENCE_POSE,
                                 LINE_OF_SIGHT, TF, TRACKER_DESIGN),
                   "subscribes": (REFERENCE, STATE, STATE_ESTIMATE, MEASURED_STATE, WHEEL_STATUS, CLOCK)},
    PLANT_NODE: {"publishes": (STATE, CLOCK, PLANT_STATUS, DIAGNOSTICS, POSE, TF, TF_STATIC, GYRO, STAR_TRACKER,
                               TACHOMETERS, MEASURED_STATE),
                 "subscribes": (REFERENCE, TORQUE, WHEEL_STATUS), "serves": (INJECT_WHEEL_FAULT,)},
    # the plant's state only as the control step's marker (its stamp, ids and step; docs/onboard.md)
    ESTIMATOR_NODE: {"publishes": (STATE_ESTIMATE, ATTITUDE_ESTIMATE, WHEEL_STATUS, DIAGNOSTICS),
                     "subscribes": (GYRO, STAR_TRACKER, TACHOMETERS, STATE, REFERENCE, TORQUE, TF_STATIC, CLOCK)},
    # the service's request events (introspection, metadata only): the node watches which clients left
    TRANSFER_NODE: {"publishes": (DIAGNOSTICS, SOLVE_TRANSFER_EVENTS), "subscribes": (SOLVE_TRANSFER_EVENTS,),
                    "serves": (SOLVE_TRANSFER,), "executes": (SOLVE_TRANSFER,)},
    RECORDER_NODE: {"publishes": (DIAGNOSTICS,), "subscribes": RUN_TOPICS},
    FOXGLOVE_NODE: {"publishes": (DIAGNOSTICS,), "subscribes": RUN_TOPICS},
}


def absolute(name: str, namespace: str = NAMESPACE) -> str:
    """The fully qualified name a node in ``namespace`` resolves ``name`` to (global names unchanged)."""
    if name.startswith("/"):
        return name
    namespace = "/" + namespace.strip("/")
    return f"{namespace.rstrip('/')}/{name}"


def relative(name: str) -> str:
    """The table's key of a fully qualified suite name (``/sat1/state`` -> ``state``; ``/clock`` stays)."""
    if name in TOPIC_TYPES or name in SERVICE_TYPES:
        return name
    base = name.rsplit("/", 1)[-1]
    if base in TOPIC_TYPES or base in SERVICE_TYPES:
        return base
    # a remapped /sat1/clock
    return {CLOCK[1:]: CLOCK, DIAGNOSTICS[1:]: DIAGNOSTICS, TF[1:]: TF, TF_STATIC[1:]: TF_STATIC}.get(base, name)


def topic_type(name: str) -> str | None:
    """The suite's message type of topic ``name`` (relative or fully qualified), or None."""
    return TOPIC_TYPES.get(relative(name))
