"""``recorder_node``: record topics to a rosbag2 bag (version 9, MCAP storage, ``ros2`` profile, CDR).

    recorder_node --ros-args -p output_dir:=runs/demo/bag [-p topics:="['/gnc/state', '/clock']"]
                  [--params-file config/recorder.yaml]

What it does (docs/recording.md has the why):

* The suite's topics (``SUITE_TOPICS``: known type and QoS) are subscribed at start-up, before any
  publisher exists, so no stream loses its first messages to discovery: latched ones (schedule,
  reference) RELIABLE + TRANSIENT_LOCAL, so a message latched before the recorder started is still
  delivered, streams RELIABLE + VOLATILE. Any other topic is found by polling the ROS graph every
  ``discovery_period`` s and subscribed once it has a publisher, with its type and a QoS matching what is
  offered (TRANSIENT_LOCAL when every publisher is latched, RELIABLE when every one is reliable). A
  subscription that a publisher reports incompatible is re-made the second way. Subscriptions are raw:
  the CDR bytes go to the bag as they arrived, never deserialized.
* The bag is written by ``rosbags`` (:class:`spacecraft_gnc.bag.BagWriter`) with each topic's offered QoS
  profiles, the message definitions (rosbag2's ``ros2msg`` concatenation) and the RIHS01 type hashes.
* Record time: the receive time on the system clock (rmw's ``received_timestamp``), or, with
  ``use_sim_time:=true``, the node's ROS clock (/clock) when the message is taken.
* Every ``flush_period`` s the pending MCAP chunk is closed and written: a SIGKILL loses at most the
  messages received since the last flush (``gnc bag-repair`` restores the index and metadata.yaml).
* SIGINT / SIGTERM: the bag is closed cleanly (summary, index, metadata.yaml) and the node exits 0.
* Bad parameters (wrong type, out of range, empty topic list, an existing ``output_dir``) end the node at
  start-up with exit code 2 and one line naming the parameter.
"""
from __future__ import annotations

import importlib
import signal
import sys
import time
from datetime import datetime
from pathlib import Path

from ..ros import names
from ..bag import DEFAULT_TOPICS, BagError, BagWriter, make_qos
from ..ros.environment import check_ros_environment

NODE_NAME = "recorder"

#: Types and QoS of the suite's topics (ARCHITECTURE.md), by their default names: subscribed at start-up,
#: before a publisher exists. (type, latched): latched = RELIABLE + TRANSIENT_LOCAL, else RELIABLE.
#: /clock is not here: it is subscribed when discovered, with the QoS its publisher offers.
SUITE_TOPICS = {
    names.SCHEDULE: ("spacecraft_gnc_msgs/msg/PointingSchedule", True),
    names.REFERENCE: ("spacecraft_gnc_msgs/msg/ReferenceTrajectory", True),
    names.STATE: ("spacecraft_gnc_msgs/msg/GyrostatState", False),
    names.TORQUE: ("spacecraft_gnc_msgs/msg/RotorTorque", False),
    names.TRACKING_ERROR: ("spacecraft_gnc_msgs/msg/TrackingError", False),
    names.PLANNER_STATUS: ("spacecraft_gnc_msgs/msg/PlannerStatus", False),
    names.PLANT_STATUS: ("std_msgs/msg/String", True),
}
EXIT_CONFIG_ERROR = 2


#: Logged once the start-up subscriptions exist: a launcher (``gnc demo``) may wait for it before starting
#: the publishers, so that no stream message goes out before the recorder can take it.
READY_TEXT = "ready:"


def recorder_ros_args(output_dir: str | Path, topics: list[str] | None = None, params_file: str | Path | None = None,
                      **params) -> list[str]:
    """The ``--ros-args`` part of a recorder command line, for ``ProcessGroup.start("recorder_node",
    ros_args=...)``: ``output_dir``, optional ``topics``, a parameter file and any other parameters
    (``flush_period=0.5``, ``use_sim_time=True``, ...)."""
    args: list[str] = []
    if params_file is not None:
        args += ["--params-file", str(params_file)]
    args += ["-p", f"output_dir:={output_dir}"]
    if topics is not None:
        args += ["-p", "topics:=[" + ", ".join(f"'{t}'" for t in topics) + "]"]
    for name, value in params.items():
        text = str(value).lower() if isinstance(value, bool) else str(value)
        args += ["-p", f"{name}:={text}"]
    return args


class RecorderConfigError(ValueError):
    """A parameter of the recorder is invalid; the message names it."""


# ---------------------------------------------------------------------------------------------------
# Parameters
# ---------------------------------------------------------------------------------------------------

def _declare_parameters(node) -> dict:
    """Declare every parameter with a description (and range) and return the validated values."""
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType

    def describe(text, ptype, float_range=None, int_range=None):
        d = ParameterDescriptor(description=text, type=ptype, read_only=True)
        if float_range:
            d.floating_point_range = [FloatingPointRange(from_value=float_range[0], to_value=float_range[1],
                                                         step=0.0)]
        if int_range:
            d.integer_range = [IntegerRange(from_value=int_range[0], to_value=int_range[1], step=1)]
        return d

    specs = {
        "topics": (list(DEFAULT_TOPICS), describe(
            "Topics to record (resolved with the node's namespace and remappings). Each is subscribed "
            "once it has a publisher.", ParameterType.PARAMETER_STRING_ARRAY)),
        "output_dir": ("", describe(
            "Bag directory to create (metadata.yaml + <name>.mcap). Must not exist. Empty: "
            "rosbag2_YYYY_MM_DD-HH_MM_SS in the working directory.", ParameterType.PARAMETER_STRING)),
        "flush_period": (1.0, describe(
            "Seconds between chunk flushes: a SIGKILL loses at most this much of the recording.",
            ParameterType.PARAMETER_DOUBLE, float_range=(0.05, 60.0))),
        "discovery_period": (0.5, describe(
            "Seconds between polls of the ROS graph for topics not subscribed yet.",
            ParameterType.PARAMETER_DOUBLE, float_range=(0.05, 10.0))),
        "log_period": (5.0, describe(
            "Seconds between log lines with the message counts (0 = only at the end).",
            ParameterType.PARAMETER_DOUBLE, float_range=(0.0, 3600.0))),
        "queue_depth": (1000, describe(
            "Depth of each subscription's history (KEEP_LAST): messages that can wait to be written.",
            ParameterType.PARAMETER_INTEGER, int_range=(1, 100000))),
    }
    values = {}
    for name, (default, descriptor) in specs.items():
        values[name] = _declare_one(node, name, default, descriptor)
    return _validate(node, values)


def _declare_one(node, name, default, descriptor):
    from rclpy.exceptions import (InvalidParameterTypeException, InvalidParameterValueException,
                                  ParameterException)
    try:
        return node.declare_parameter(name, default, descriptor).value
    except InvalidParameterTypeException as exc:
        raise RecorderConfigError(f"parameter {name}: wrong type ({exc})") from None
    except InvalidParameterValueException as exc:
        raise RecorderConfigError(f"parameter {name}: value out of range ({exc})") from None
    except (ParameterException, TypeError, ValueError) as exc:
        raise RecorderConfigError(f"parameter {name}: {exc}") from None


def _validate(node, values: dict) -> dict:
    topics = list(values["topics"] or [])
    if not topics:
        raise RecorderConfigError("parameter topics: empty; give at least one topic to record")
    resolved = []
    for topic in topics:
        if not isinstance(topic, str) or not topic.strip():
            raise RecorderConfigError(f"parameter topics: {topic!r} is not a topic name")
        try:
            name = node.resolve_topic_name(topic.strip())
        except Exception as exc:  # noqa: BLE001  (rclpy raises several kinds for invalid names)
            raise RecorderConfigError(f"parameter topics: {topic!r} is not a valid topic name ({exc})") \
                from None
        if name in resolved:
            raise RecorderConfigError(f"parameter topics: {topic!r} is listed twice")
        resolved.append(name)
    values["requested"] = [t.strip() for t in topics]
    values["topics"] = resolved
    out = str(values["output_dir"] or "").strip()
    if not out:
        out = datetime.now().strftime("rosbag2_%Y_%m_%d-%H_%M_%S")
    path = Path(out).expanduser()
    if path.exists():
        raise RecorderConfigError(f"parameter output_dir: {str(path)!r} already exists; refusing to "
                                  f"overwrite a bag (choose a new output_dir or remove the old one)")
    values["output_dir"] = path
    return values


# ---------------------------------------------------------------------------------------------------
# QoS
# ---------------------------------------------------------------------------------------------------

def _duration_ns(duration):
    """rclpy Duration -> ns, None when infinite (rmw's 'infinite' is the maximal value)."""
    from rclpy.duration import Infinite
    if duration == Infinite:
        return None
    ns = int(duration.nanoseconds)
    return None if ns >= (2**63 - 1) else ns


def offered_qos(info):
    """The rosbags Qos of one publisher (TopicEndpointInfo), as rosbag2 stores it in the bag."""
    q = info.qos_profile
    return make_qos(int(q.history), int(q.depth), int(q.reliability), int(q.durability), int(q.liveliness),
                    _duration_ns(q.deadline), _duration_ns(q.lifespan), _duration_ns(q.liveliness_lease_duration),
                    bool(q.avoid_ros_namespace_conventions))


def subscription_qos(infos, depth: int):
    """A QoS compatible with every offered one: latched when all publishers are (TRANSIENT_LOCAL),
    reliable when all are."""
    from rclpy.qos import QoSDurabilityPolicy, QoSHistoryPolicy, QoSProfile, QoSReliabilityPolicy
    latched = bool(infos) and all(i.qos_profile.durability == QoSDurabilityPolicy.TRANSIENT_LOCAL
                                  for i in infos)
    reliable = bool(infos) and all(i.qos_profile.reliability == QoSReliabilityPolicy.RELIABLE for i in infos)
    return QoSProfile(
        history=QoSHistoryPolicy.KEEP_LAST, depth=depth,
        reliability=QoSReliabilityPolicy.RELIABLE if reliable else QoSReliabilityPolicy.BEST_EFFORT,
        durability=QoSDurabilityPolicy.TRANSIENT_LOCAL if latched else QoSDurabilityPolicy.VOLATILE)


def _type_hash(infos) -> str | None:
    for info in infos:
        h = info.topic_type_hash
        if getattr(h, "version", -1) == 1:
            return str(h)
    return None


def message_class(msgtype: str):
    """``pkg/msg/Name`` -> the generated Python class (needed for the type support even when raw)."""
    parts = msgtype.split("/")
    if len(parts) != 3:
        raise ImportError(f"type {msgtype!r} is not pkg/msg/Name")
    module = importlib.import_module(f"{parts[0]}.{parts[1]}")
    return getattr(module, parts[2])


# ---------------------------------------------------------------------------------------------------
# The node
# ---------------------------------------------------------------------------------------------------

def _make_node_class():
    from rclpy.node import Node

    class RecorderNode(Node):
        """Records ``topics`` to ``output_dir``; see the module docstring."""

        def __init__(self, **kwargs):
            super().__init__(NODE_NAME, **kwargs)
            self.config = _declare_parameters(self)
            self.sim_time = bool(self.get_parameter("use_sim_time").value)
            self.writer = BagWriter(self.config["output_dir"])
            try:
                self.writer.open()
            except BagError as exc:
                raise RecorderConfigError(f"parameter output_dir: {exc}") from None
            self.writer.set_custom_data("recorder", "spacecraft_gnc recorder_node")
            self.writer.set_custom_data("record_time", "ros_clock(/clock)" if self.sim_time
                                        else "receive_time(system)")
            self.requested = dict(zip(self.config["topics"], self.config["requested"]))
            self.pending = list(self.config["topics"])
            self.subs: dict[str, object] = {}
            self.sub_types: dict[str, str] = {}
            self.unavailable: dict[str, str] = {}
            self.resubscribe: set[str] = set()
            self.started = time.monotonic()
            # Timers on the steady clock: with use_sim_time a stalled or absent /clock must not stop
            # the flushing, the discovery or the counts.
            from rclpy.clock import Clock, ClockType
            steady = Clock(clock_type=ClockType.STEADY_TIME)
            self.create_timer(self.config["discovery_period"], self.discover, clock=steady)
            self.create_timer(self.config["flush_period"], self.flush, clock=steady)
            if self.config["log_period"] > 0:
                self.create_timer(self.config["log_period"], self.log_counts, clock=steady)
            self.get_logger().info(
                f"recording {len(self.pending)} topics to {self.writer.path} (record time: "
                f"{'/clock' if self.sim_time else 'receive time'}; flush every "
                f"{self.config['flush_period']:g} s): {', '.join(self.pending)}")
            self.subscribe_known()
            self.discover()
            self.get_logger().info(f"{READY_TEXT} {len(self.subs)} of {len(self.config['topics'])} topics "
                                   f"subscribed at start-up")

        # -- subscriptions --
        def subscribe_known(self) -> None:
            """The suite's topics have known types and QoS: subscribe at once, before any publisher exists,
            so the first message of a stream is not lost while the graph is being discovered."""
            from rclpy.qos import QoSDurabilityPolicy, QoSProfile, QoSReliabilityPolicy
            for topic in list(self.pending):
                known = SUITE_TOPICS.get(self.requested[topic])
                if known is None:
                    continue
                msgtype, latched = known
                qos = QoSProfile(depth=self.config["queue_depth"], reliability=QoSReliabilityPolicy.RELIABLE,
                                 durability=QoSDurabilityPolicy.TRANSIENT_LOCAL if latched
                                 else QoSDurabilityPolicy.VOLATILE)
                self._subscribe(topic, msgtype, qos, "known suite topic")

        def discover(self) -> None:
            for topic in sorted(self.resubscribe):
                self.get_logger().warning(f"{topic}: re-subscribing with the QoS its publishers offer")
                self.destroy_subscription(self.subs.pop(topic))
                self.pending.append(topic)
            self.resubscribe.clear()
            if not self.pending:
                return
            graph = dict(self.get_topic_names_and_types())
            for topic in list(self.pending):
                types = graph.get(topic)
                if not types:
                    continue
                infos = self.get_publishers_info_by_topic(topic)
                if not infos:
                    continue  # known only through subscribers: no offered QoS yet
                msgtype = self.sub_types.get(topic, types[0])
                if len(types) > 1:
                    self.get_logger().warning(f"{topic}: several types {types}; recording {msgtype}")
                infos = [i for i in infos if i.topic_type == msgtype]
                self._subscribe(topic, msgtype, subscription_qos(infos, self.config["queue_depth"]),
                                f"{len(infos)} publisher(s)")

        def _subscribe(self, topic: str, msgtype: str, qos, why: str) -> None:
            try:
                cls = message_class(msgtype)
            except (ImportError, AttributeError) as exc:
                if self.unavailable.get(topic) != msgtype:
                    self.get_logger().error(f"{topic}: type {msgtype} is not installed here ({exc}); "
                                            f"not recorded")
                    self.unavailable[topic] = msgtype
                return
            from rclpy.event_handler import SubscriptionEventCallbacks
            events = SubscriptionEventCallbacks(incompatible_qos=lambda event, t=topic: self._incompatible(t))
            self.subs[topic] = self.create_subscription(cls, topic, self._make_callback(topic, msgtype), qos,
                                                        raw=True, event_callbacks=events)
            self.sub_types[topic] = msgtype
            self.pending.remove(topic)
            self.get_logger().info(f"subscribed {topic} [{msgtype}] {qos.reliability.name.lower()}/"
                                   f"{qos.durability.name.lower()} ({why})")

        def _incompatible(self, topic: str) -> None:
            self.get_logger().warning(f"{topic}: a publisher offers a QoS incompatible with the "
                                      f"recorder's subscription")
            if topic in self.subs:
                self.resubscribe.add(topic)

        def _add_connection(self, topic: str, msgtype: str) -> None:
            """At the first message: the bag's connection with the QoS profiles offered right now."""
            infos = [i for i in self.get_publishers_info_by_topic(topic) if i.topic_type == msgtype]
            if not infos:
                self.get_logger().warning(f"{topic}: no publisher in the graph at the first message; "
                                          f"offered_qos_profiles left empty")
            self.writer.add_topic(topic, msgtype, [offered_qos(i) for i in infos], _type_hash(infos))

        def _make_callback(self, topic: str, msgtype: str):
            writer, clock, sim = self.writer, self.get_clock(), self.sim_time

            def on_message(data: bytes, info) -> None:
                if sim:
                    stamp = clock.now().nanoseconds
                else:
                    stamp = info.get("received_timestamp") or time.time_ns()
                if topic not in writer.connections:
                    try:
                        self._add_connection(topic, msgtype)
                    except BagError as exc:      # e.g. a type with no definition to embed: skip the topic
                        self.get_logger().error(f"{topic}: cannot be recorded: {exc}")
                        self.resubscribe.discard(topic)
                        sub = self.subs.pop(topic, None)
                        if sub is not None:
                            self.destroy_subscription(sub)
                        return
                writer.write(topic, stamp, data)
            return on_message

        # -- periodic work --
        def flush(self) -> None:
            self.writer.flush()

        def counts_text(self) -> str:
            counts = ", ".join(f"{t}: {self.writer.counts.get(t, 0)}" for t in self.subs)
            text = f"{self.writer.total} messages ({self.writer.flushed_count} flushed)"
            if counts:
                text += f" [{counts}]"
            if self.pending:
                text += f"; waiting for {', '.join(self.pending)}"
            return text

        def log_counts(self) -> None:
            self.get_logger().info(f"recorded {self.counts_text()}")

        def close(self) -> None:
            self.writer.close()
            self.get_logger().info(f"bag closed: {self.writer.path}: {self.counts_text()} in "
                                   f"{time.monotonic() - self.started:.1f} s")

    return RecorderNode


# ---------------------------------------------------------------------------------------------------
# Entry point
# ---------------------------------------------------------------------------------------------------

def main(args: list[str] | None = None) -> int:
    check_ros_environment()
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    # Our own handlers: SIGINT and SIGTERM only set a flag, the loop below then closes the bag.
    stop = {"signal": None}

    def request_stop(signum, _frame):
        stop["signal"] = signum

    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    signal.signal(signal.SIGINT, request_stop)
    signal.signal(signal.SIGTERM, request_stop)
    node = None
    try:
        try:
            node = _make_node_class()()
        except RecorderConfigError as exc:
            print(f"recorder_node: {exc}", file=sys.stderr)
            return EXIT_CONFIG_ERROR
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        while stop["signal"] is None and rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
        executor.remove_node(node)
        return 0
    finally:
        if node is not None:
            if stop["signal"] is not None:
                node.get_logger().info(f"{signal.Signals(stop['signal']).name}: closing the bag")
            node.close()
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
