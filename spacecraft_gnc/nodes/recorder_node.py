"""``recorder_node``: record topics to a rosbag2 bag (version 9, MCAP storage, ``ros2`` profile, CDR).

    recorder_node --ros-args -p output_dir:=runs/demo/bag [-p topics:="['/gnc/state', '/clock']"]
                  [--params-file config/recorder.yaml]

What it does (docs/recording.md has the why):

* The suite's own topics (known types: ``spacecraft_gnc.ros.names.TOPIC_TYPES``) are subscribed at
  start-up, before any publisher exists, so no stream loses its first messages to discovery
  (``spacecraft_gnc.ros.qos.recorder_qos``: latched ones RELIABLE + TRANSIENT_LOCAL, so a message latched
  before the recorder started is still delivered; streams RELIABLE + VOLATILE). Any other topic (and
  /clock) is found by polling the ROS graph every ``discovery_period`` s and subscribed once it has a
  publisher, with its type and a QoS matching what is offered (``ros.qos.matching_qos``). A subscription
  that a publisher reports incompatible is re-made the second way. Subscriptions are raw: the CDR bytes go
  to the bag as they arrived, never deserialized.
* The bag is written by ``rosbags`` (:class:`spacecraft_gnc.bag.BagWriter`) with each topic's offered QoS
  profiles, the message definitions (rosbag2's ``ros2msg`` concatenation) and the RIHS01 type hashes.
* Record time: the receive time on the system clock (rmw's ``received_timestamp``), or, with
  ``use_sim_time:=true``, the node's ROS clock (/clock) when the message is taken.
* Every ``flush_period`` s the pending MCAP chunk is closed and written: a SIGKILL loses at most the
  messages received since the last flush (``gnc bag-repair`` restores the index and metadata.yaml).
* SIGINT / SIGTERM: the bag is closed cleanly (summary, index, metadata.yaml) and the node exits 0.
* Bad parameters (wrong type, out of range, empty topic list, an existing ``output_dir``) end the node at
  start-up with exit code 2 and one line naming the parameter (``spacecraft_gnc.ros.runtime``).
"""
from __future__ import annotations

import time
from pathlib import Path

from rclpy.clock import Clock, ClockType
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node

from ..bag import DEFAULT_TOPICS, BagError, BagWriter, make_qos, new_bag_path
from ..ros import names
from ..ros.graph import message_class, publishers, type_hash
from ..ros.params import ParamError, ParamSpec, declare_params
from ..ros.processes import ros_args
from ..ros.qos import matching_qos, offered_fields, recorder_qos
from ..ros.runtime import run_node

NODE_NAME = "recorder"

#: Logged once the start-up subscriptions exist: a launcher (``gnc demo``) may wait for it before starting
#: the publishers, so that no stream message goes out before the recorder can take it.
READY_TEXT = "ready:"

PARAMS = (
    ParamSpec("topics", list(DEFAULT_TOPICS), "Topics to record (resolved with the node's namespace and "
              "remappings). Each is subscribed once it has a publisher."),
    ParamSpec("output_dir", "", "Bag directory to create (metadata.yaml + <name>.mcap). Must not exist. "
              "Empty: rosbag2_YYYY_MM_DD-HH_MM_SS in the working directory."),
    ParamSpec("flush_period", 1.0, "Seconds between chunk flushes: a SIGKILL loses at most this much of "
              "the recording.", low=0.05, high=60.0),
    ParamSpec("discovery_period", 0.5, "Seconds between polls of the ROS graph for topics not subscribed "
              "yet.", low=0.05, high=10.0),
    ParamSpec("log_period", 5.0, "Seconds between log lines with the message counts (0 = only at the end).",
              low=0.0, high=3600.0),
    ParamSpec("queue_depth", 1000, "Depth of each subscription's history (KEEP_LAST): messages that can "
              "wait to be written.", low=1, high=100000),
)


def recorder_ros_args(output_dir: str | Path, topics: list[str] | None = None,
                      params_file: str | Path | None = None, **params) -> list[str]:
    """The ``--ros-args`` part of a recorder command line: ``output_dir``, optional ``topics``, a parameter
    file and any other parameters (``flush_period=0.5``, ``use_sim_time=True``, ...)."""
    listed = {"topics": list(topics)} if topics is not None else {}
    return ros_args(params_file, output_dir=output_dir, **listed, **params)


def resolve_topics(node, topics) -> dict[str, str]:
    """``{resolved name: name as given}`` for the ``topics`` parameter, or ParamError naming it."""
    if not topics:
        raise ParamError("parameter topics: empty; give at least one topic to record")
    resolved: dict[str, str] = {}
    for topic in topics:
        if not isinstance(topic, str) or not topic.strip():
            raise ParamError(f"parameter topics: {topic!r} is not a topic name")
        try:
            name = node.resolve_topic_name(topic.strip())
        except Exception as exc:  # noqa: BLE001  (rclpy raises several kinds for invalid names)
            raise ParamError(f"parameter topics: {topic!r} is not a valid topic name ({exc})") from None
        if name in resolved:
            raise ParamError(f"parameter topics: {topic!r} is listed twice")
        resolved[name] = topic.strip()
    return resolved


class RecorderNode(Node):
    """Records ``topics`` to ``output_dir``; see the module docstring."""

    stop_message = "closing the bag"

    def __init__(self):
        super().__init__(NODE_NAME)
        self.config = declare_params(self, PARAMS)
        self.requested = resolve_topics(self, self.config["topics"])
        try:
            self.writer = BagWriter(new_bag_path(self.config["output_dir"])).open()
        except BagError as exc:
            raise ParamError(f"parameter output_dir: {exc}") from None
        self.sim_time = bool(self.get_parameter("use_sim_time").value)
        self.writer.set_custom_data("recorder", "spacecraft_gnc recorder_node")
        self.writer.set_custom_data("record_time", f"ros_clock({names.CLOCK})" if self.sim_time
                                    else "receive_time(system)")
        self.pending = list(self.requested)
        self.subs: dict[str, object] = {}
        self.sub_types: dict[str, str] = {}
        self.unavailable: dict[str, str] = {}
        self.resubscribe: set[str] = set()
        self.started = time.monotonic()
        # Timers on the steady clock: with use_sim_time a stalled or absent /clock must not stop the
        # flushing, the discovery or the counts.
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(self.config["discovery_period"], self.discover, clock=steady)
        self.create_timer(self.config["flush_period"], self.writer.flush, clock=steady)
        if self.config["log_period"] > 0:
            self.create_timer(self.config["log_period"], self.log_counts, clock=steady)
        self.get_logger().info(
            f"recording {len(self.pending)} topics to {self.writer.path} (record time: "
            f"{names.CLOCK if self.sim_time else 'receive time'}; flush every "
            f"{self.config['flush_period']:g} s): {', '.join(self.pending)}")
        self.subscribe_known()
        self.discover()
        self.get_logger().info(f"{READY_TEXT} {len(self.subs)} of {len(self.requested)} topics "
                               f"subscribed at start-up")

    # -- subscriptions --
    def subscribe_known(self) -> None:
        """The suite's topics have known types and QoS: subscribe at once, before any publisher exists,
        so the first message of a stream is not lost while the graph is being discovered."""
        for topic in list(self.pending):
            given = self.requested[topic]
            if given in names.TOPIC_TYPES:
                self._subscribe(topic, names.TOPIC_TYPES[given],
                                recorder_qos(given, self.config["queue_depth"]), "known suite topic")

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
            offered = self.get_publishers_info_by_topic(topic) if types else []
            if not offered:
                continue  # not there yet, or known only through subscribers: no offered QoS yet
            msgtype = self.sub_types.get(topic, types[0])
            if len(types) > 1:
                self.get_logger().warning(f"{topic}: several types {types}; recording {msgtype}")
            infos = [i for i in offered if i.topic_type == msgtype]
            self._subscribe(topic, msgtype, matching_qos(infos, self.config["queue_depth"]),
                            f"{len(infos)} publisher(s)")

    def _subscribe(self, topic: str, msgtype: str, qos, why: str) -> None:
        try:
            cls = message_class(msgtype)
        except (ImportError, AttributeError) as exc:
            if self.unavailable.get(topic) != msgtype:
                self.get_logger().error(f"{topic}: type {msgtype} is not installed here ({exc}); not recorded")
                self.unavailable[topic] = msgtype
            return
        events = SubscriptionEventCallbacks(incompatible_qos=lambda event, t=topic: self._incompatible(t))
        self.subs[topic] = self.create_subscription(cls, topic, self._make_callback(topic, msgtype), qos,
                                                    raw=True, event_callbacks=events)
        self.sub_types[topic] = msgtype
        self.pending.remove(topic)
        self.get_logger().info(f"subscribed {topic} [{msgtype}] {qos.reliability.name.lower()}/"
                               f"{qos.durability.name.lower()} ({why})")

    def _incompatible(self, topic: str) -> None:
        self.get_logger().warning(f"{topic}: a publisher offers a QoS incompatible with the recorder's "
                                  f"subscription")
        if topic in self.subs:
            self.resubscribe.add(topic)

    def _add_connection(self, topic: str, msgtype: str) -> None:
        """At the first message: the bag's connection with the QoS profiles offered right now."""
        infos = publishers(self, topic, msgtype)
        if not infos:
            self.get_logger().warning(f"{topic}: no publisher in the graph at the first message; "
                                      f"offered_qos_profiles left empty")
        offered = [make_qos(**offered_fields(i.qos_profile)) for i in infos]
        self.writer.add_topic(topic, msgtype, offered, type_hash(infos))

    def _make_callback(self, topic: str, msgtype: str):
        writer, clock, sim = self.writer, self.get_clock(), self.sim_time

        def on_message(data: bytes, info) -> None:
            stamp = clock.now().nanoseconds if sim else (info.get("received_timestamp") or time.time_ns())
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

    # -- counts and the end --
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


def main(args: list[str] | None = None) -> int:
    return run_node(RecorderNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
