"""``recorder_node``: record topics to a rosbag2 bag (version 9, MCAP storage, ``ros2`` profile, CDR).

    recorder_node --ros-args -p output_dir:=runs/demo/bag [-p topics:="['state', '/clock']"]
                  [--params-file config/recorder_node.yaml] [-r __ns:=/sat1]

What it does (docs/recording.md has the why):

* The node is ``recorder_node`` in ``/gnc`` (``names.RECORDER_NODE``, ``names.NAMESPACE``); a relative topic
  resolves in its namespace (``state`` -> ``/gnc/state``, or ``/sat1/state`` under ``-r __ns:=/sat1``), an
  absolute one is taken as given (one recorder can take ``/sat1/state`` and ``/sat2/state``).
* Every topic whose type the suite knows (``names.topic_type``: its own topics, /clock and /diagnostics,
  also in another namespace or remapped) is subscribed at start-up, before any publisher exists, so no
  stream loses its first messages to discovery (``ros.qos.recorder_qos``: latched ones RELIABLE +
  TRANSIENT_LOCAL, so a message latched before the recorder started is still delivered; the others
  RELIABLE + VOLATILE). Any other topic is found by polling the ROS graph every ``discovery_period`` s and
  subscribed once it has a publisher, with its type and a QoS matching what is offered
  (``ros.qos.matching_qos``). A subscription that a publisher reports incompatible is re-made the second
  way. Subscriptions are raw: the CDR bytes go to the bag as they arrived, never deserialized.
* One executor wake-up records a batch: a subscription's callback takes every message waiting on every
  subscription and writes them in receive order (rclpy's executor costs more per wake-up than a message
  costs to take and write). With ``batch_period`` > 0 the recorder then waits that long before the next
  wake-up, so that a fast stream (the lock-step loop: ~9 messages per step) is taken in batches rather
  than one wake-up per message; receive times are the rmw's, unchanged by the wait.
* Lost messages are counted per topic (``bag.RecordStats``): the subscription's message-lost event (rmw),
  gaps in the publishers' sequence numbers (what a full queue overwrote) and what the recorder received
  but could not write. Received, written and lost per topic, bytes and the receive -> write lag go to
  /diagnostics (``ros.diagnostics.Health``), the periodic log line and, at close, ``custom_data``
  ``recorder_stats`` (JSON) of metadata.yaml.
* The bag is written by ``rosbags`` (:class:`spacecraft_gnc.bag.BagWriter`) with each topic's offered QoS
  profiles, the message definitions (rosbag2's ``ros2msg`` concatenation) and the RIHS01 type hashes.
* Record time: the receive time on the system clock (rmw's ``received_timestamp``), or, with
  ``use_sim_time:=true``, the node's ROS clock (/clock) when the message is taken.
* Every ``flush_period`` s the pending MCAP chunk is closed, written and fsynced: a SIGKILL (or a machine
  crash) loses at most the messages received since the last flush (``gnc bag-repair`` restores the
  index and metadata.yaml).
* SIGINT / SIGTERM: the bag is closed cleanly (summary, index, metadata.yaml) and the node exits 0.
* A write the disk refuses (full, file too large, I/O error): one error line naming the bag file and the
  OS error, the recording stops (the node shuts its context down, so ``run_node``'s loop ends and the
  bag file is released as it was at the last flush), and the process exits 1 (:data:`EXIT_WRITE_ERROR`);
  ``gnc bag-repair`` recovers the flushed messages.
* Bad parameters (wrong type, out of range, a misspelled key, empty topic list, an existing or
  unwritable ``output_dir``) end the node at start-up with exit code 2 and one line naming the parameter
  (``spacecraft_gnc.ros.runtime``).
"""
from __future__ import annotations

import time
from pathlib import Path

from rclpy.clock import Clock, ClockType
from rclpy.exceptions import InvalidHandle
from rclpy.node import Node

from ..bag import (DEFAULT_TOPICS, STATS_KEY, BagError, BagWriteError, BagWriter, RecordStats, make_qos,
                   new_bag_path)
from ..ros import names
from ..ros.diagnostics import ERROR, OK, WARN, Health
from ..ros.discovery import TopicDiscovery
from ..ros.graph import resolve_topics, message_class, publishers, type_hash
from ..ros.params import ParamError, ParamSpec, declare_params, reject_unknown_overrides
from ..ros.processes import ros_args
from ..ros.qos import offered_fields
from ..ros.runtime import run_node
from ..ros.time_base import announce

#: Exit code after a write the disk refused (a bad parameter at start-up is 2, ros.runtime).
EXIT_WRITE_ERROR = 1
REPORT_PERIOD = 1.0   # [s] the diagnostics' key-values are refreshed this often (steady clock)

#: Logged once the start-up subscriptions exist: a launcher (``gnc demo``) may wait for it before starting
#: the publishers, so that no stream message goes out before the recorder can take it.
READY_TEXT = "ready:"

PARAMS = (
    ParamSpec("topics", list(DEFAULT_TOPICS), "Topics to record: relative ones resolve in the node's "
              "namespace (default /gnc), absolute ones as given; remappings apply. A topic of a type the suite "
              "knows is subscribed at start-up, any other once it has a publisher."),
    ParamSpec("output_dir", "", "Bag directory to create (metadata.yaml + <name>.mcap). Must not exist. "
              "Empty: rosbag2_YYYY_MM_DD-HH_MM_SS in the working directory."),
    ParamSpec("flush_period", 1.0, "Seconds between chunk flushes (written and fsynced): a SIGKILL loses at "
              "most this much of the recording.", low=0.05, high=60.0),
    ParamSpec("discovery_period", 0.5, "Seconds between polls of the ROS graph for topics not subscribed "
              "yet.", low=0.05, high=10.0),
    ParamSpec("log_period", 5.0, "Seconds between log lines with the message counts (0 = only at the end).",
              low=0.0, high=3600.0),
    ParamSpec("queue_depth", 1000, "Depth of each subscription's history (KEEP_LAST): messages that can "
              "wait to be written (more are lost, and counted).", low=1, high=100000),
    ParamSpec("batch_period", 0.0, "Seconds the recorder waits after a wake-up that recorded messages, so the "
              "next one takes everything that arrived meanwhile (0: no wait). Receive record times are the "
              "rmw's either way; with record_time clock a message is stamped when taken.", low=0.0, high=1.0),
    ParamSpec("record_time", "auto", "what a message's record time is: receive (the rmw receive time, system "
              "clock), clock (the node's ROS clock when taken: /clock under use_sim_time), or auto (clock with "
              "use_sim_time, else receive). gnc demo runs use_sim_time with receive: diagnostics on simulated "
              "time, record times that do not lag", choices=("auto", "receive", "clock")),
)


def recorder_ros_args(output_dir: str | Path, topics: list[str] | None = None,
                      params_file: str | Path | None = None, **params) -> list[str]:
    """The ``--ros-args`` part of a recorder command line: ``output_dir``, optional ``topics``, a parameter
    file and any other parameters (``flush_period=0.5``, ``use_sim_time=True``, ...)."""
    listed = {"topics": list(topics)} if topics is not None else {}
    return ros_args(params_file, output_dir=output_dir, **listed, **params)


class RecorderNode(Node):
    """Records ``topics`` to ``output_dir``; see the module docstring."""
    PARAMS = PARAMS

    stop_message = "closing the bag"

    def __init__(self, **node_kwargs):
        super().__init__(names.RECORDER_NODE, namespace=names.NAMESPACE, **node_kwargs)
        self.config = declare_params(self, PARAMS)
        reject_unknown_overrides(self)
        self.requested = resolve_topics(self, self.config["topics"])
        try:
            self.writer = BagWriter(new_bag_path(self.config["output_dir"])).open()
        except BagError as exc:
            raise ParamError(f"parameter output_dir: {exc}") from None
        use_clock = {"auto": bool(self.get_parameter("use_sim_time").value), "clock": True, "receive": False}
        self.sim_time = use_clock[self.config["record_time"]]
        self.writer.set_custom_data("recorder", f"spacecraft_gnc {self.get_fully_qualified_name()}")
        self.writer.set_custom_data("record_time", f"ros_clock({names.CLOCK})" if self.sim_time
                                    else "receive_time(system)")
        self.stats = RecordStats()
        self.failure: BagWriteError | None = None
        self.discovery = TopicDiscovery(
            self, self.requested, self.config["queue_depth"], self._subscribe, self._choose_type,
            without_lost_event="lost messages are counted from the publishers' sequence numbers only")
        self.subs: dict[str, object] = {}
        self.handlers: dict[str, object] = {}   # topic -> on_message(data, info) (_make_callback)
        self._took = False                      # a batch was recorded since the last spin_pause
        self.sub_types: dict[str, str] = {}
        self.unavailable: dict[str, str] = {}
        self.resubscribe: set[str] = set()
        self.started = time.monotonic()
        self.health = Health(self)
        # Timers on the steady clock: with use_sim_time a stalled or absent /clock must not stop the
        # flushing, the discovery or the counts.
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(self.config["discovery_period"], self.discover, clock=steady)
        self.create_timer(self.config["flush_period"], self.flush, clock=steady)
        self.create_timer(REPORT_PERIOD, self.report, clock=steady)
        if self.config["log_period"] > 0:
            self.create_timer(self.config["log_period"], self.log_counts, clock=steady)
        self.get_logger().info(
            f"recording {len(self.requested)} topics to {self.writer.path} (record time: "
            f"{names.CLOCK if self.sim_time else 'receive time'}; flush every "
            f"{self.config['flush_period']:g} s): {', '.join(self.requested)}")
        self.discovery.subscribe_known()
        self.discover()
        self.report()
        self.get_logger().info(f"{READY_TEXT} {len(self.subs)} of {len(self.requested)} topics "
                               f"subscribed at start-up")
        announce(self, f"{names.CLOCK} (record time)" if self.sim_time else "wall (receive time)",
                 f"messages on {len(self.requested)} topics ({len(self.discovery.pending)} without a publisher yet)")

    # -- subscriptions --
    def discover(self) -> None:
        """Re-subscribe the topics whose publishers' QoS did not match, then poll the graph (ros.discovery)."""
        for topic in sorted(self.resubscribe):
            self.get_logger().warning(f"{topic}: re-subscribing with the QoS its publishers offer")
            self.destroy_subscription(self.subs.pop(topic))
            self.discovery.pending.append(topic)
        self.resubscribe.clear()
        if self.failure is None:
            self.discovery.discover()

    def _choose_type(self, topic: str, types: list, offered: list) -> str:
        msgtype = self.sub_types.get(topic, types[0])
        if len(types) > 1:
            self.get_logger().warning(f"{topic}: several types {types}; recording {msgtype}")
        return msgtype

    def _subscribe(self, topic: str, msgtype: str, qos, why: str) -> bool:
        try:
            cls = message_class(msgtype)
        except (ImportError, AttributeError) as exc:
            if self.unavailable.get(topic) != msgtype:
                self.get_logger().error(f"{topic}: type {msgtype} is not installed here ({exc}); not recorded")
                self.unavailable[topic] = msgtype
            return False
        self.handlers[topic] = self._make_callback(topic, msgtype)

        def callback(data: bytes, info, t=topic) -> None:
            self._record_batch(t, data, info)

        self.subs[topic] = self.discovery.raw_subscription(
            cls, topic, callback, qos, incompatible_qos=lambda event, t=topic: self._incompatible(t),
            message_lost=lambda info, t=topic: self.stats.lost(t, info.total_count_change, info.total_count))
        self.sub_types[topic] = msgtype
        self.get_logger().info(f"subscribed {topic} [{msgtype}] {qos.reliability.name.lower()}/"
                               f"{qos.durability.name.lower()} ({why})")
        return True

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

    def _record_batch(self, topic: str, data: bytes, info) -> None:
        """A subscription's callback: record its message and every message waiting on every subscription,
        in receive order (the rmw's receive time; a topic's own order is kept)."""
        batch = [(info.get("received_timestamp") or 0, topic, data, info)]
        cap = 2 * self.config["queue_depth"]
        for name, sub in list(self.subs.items()):
            for _ in range(cap):
                try:
                    with sub.handle:
                        taken = sub.handle.take_message(sub.msg_type, True)
                except InvalidHandle:           # destroyed meanwhile (re-subscribed)
                    break
                if taken is None:
                    break
                batch.append((taken[1].get("received_timestamp") or 0, name, *taken))
        if len(batch) > 1:
            batch.sort(key=lambda item: item[0])      # stable: equal times keep the take order
        handlers = self.handlers
        for _, name, payload, meta in batch:
            handler = handlers.get(name)
            if handler is not None:
                handler(payload, meta)
        self._took = True

    def spin_pause(self) -> None:
        """Called by run_node after each executor step: after a recorded batch, wait ``batch_period``."""
        if self._took:
            self._took = False
            if self.config["batch_period"] > 0:
                time.sleep(self.config["batch_period"])

    def _make_callback(self, topic: str, msgtype: str):
        writer, clock, sim, stats = self.writer, self.get_clock(), self.sim_time, self.stats

        def single_publisher() -> bool:
            return self.count_publishers(topic) == 1

        def on_message(data: bytes, info) -> None:
            if self.failure is not None:      # received, never written: counted as lost
                stats.received(topic, None, single_publisher)
                return
            stats.received(topic, info.get("publication_sequence_number"), single_publisher)
            stamp = clock.now().nanoseconds if sim else (info.get("received_timestamp") or time.time_ns())
            if topic not in writer.connections:
                try:
                    self._add_connection(topic, msgtype)
                except BagError as exc:      # e.g. a type with no definition to embed: skip the topic
                    self.get_logger().error(f"{topic}: cannot be recorded: {exc}")
                    self.resubscribe.discard(topic)
                    sub = self.subs.pop(topic, None)
                    self.handlers.pop(topic, None)
                    if sub is not None:
                        self.destroy_subscription(sub)
                    return
            try:
                writer.write(topic, stamp, data)
            except BagWriteError as exc:
                self.write_failed(exc)
                return
            received = info.get("received_timestamp")
            if received:
                stats.lag((time.time_ns() - received) * 1e-9)
        return on_message

    # -- flushing, a refused write --
    def flush(self) -> None:
        if self.failure is None:
            try:
                self.writer.flush()
            except BagWriteError as exc:
                self.write_failed(exc)

    def write_failed(self, exc: BagWriteError) -> None:
        """The disk refused a write: say so once, stop recording and end the node (exit code 1 from main).

        Shutting the node's context down ends ``run_node``'s spin loop (it checks ``rclpy.ok()``) the way
        a signal does; run_node then calls :meth:`close`, which releases the file as the last flush left it.
        """
        if self.failure is not None:
            return
        self.failure = exc
        self.get_logger().error(f"{exc}; recording stopped after {self.writer.total} messages, "
                                f"{self.writer.flushed_count} on disk: `gnc bag-repair {self.writer.path}` "
                                f"recovers them")
        self.health.set(ERROR, f"write failed: {exc.os_error}")
        self.context.try_shutdown()

    # -- counts, diagnostics and the end --
    def topic_counts(self) -> dict[str, tuple[int, int, int, int]]:
        """``{topic: (received, written, lost, before_first)}`` of every requested topic."""
        out = {}
        for topic in self.requested:
            written, s = self.writer.counts.get(topic, 0), self.stats.topic(topic)
            out[topic] = (s.received, written, self.stats.lost_count(topic, written), s.before_first)
        return out

    def report(self) -> None:
        """Refresh the diagnostics (published by Health once a second and when the level changes)."""
        counts = self.topic_counts()
        lost = sum(c[2] for c in counts.values())
        values = {"messages": self.writer.total, "flushed": self.writer.flushed_count, "lost": lost,
                  "bytes": sum(self.writer.bytes.values()), "file_bytes": self.writer.file_bytes,
                  "lag_s": self.stats.take_lag(), "lag_max_s": self.stats.lag_max_s,
                  "lost_event": "rmw" if self.discovery.lost_event else "unsupported"}
        for topic, (received, written, lost_here, before) in counts.items():
            values.update({f"received:{topic}": received, f"messages:{topic}": written,
                           f"lost:{topic}": lost_here, f"before_first:{topic}": before,
                           f"publishers:{topic}": self._matched(topic)})
        if self.failure is not None:
            self.health.update(**values)
        elif lost:
            self.health.set(WARN, f"{lost} messages lost", **values)
        else:
            self.health.set(OK, f"recording {len(self.subs)} of {len(self.requested)} topics", **values)

    def _matched(self, topic: str) -> int:
        """Publishers the subscription of ``topic`` has matched (0 before it exists): a launcher waits for
        them before the publishers start sending (``gnc demo``)."""
        sub = self.subs.get(topic)
        try:
            return sub.get_publisher_count() if sub is not None else 0
        except InvalidHandle:
            return 0

    def counts_text(self) -> str:
        def one(topic, written, lost, before):
            notes = [f"lost {lost}"] * bool(lost) + [f"{before} before the first"] * bool(before)
            return f"{topic}: {written}" + (f" ({', '.join(notes)})" if notes else "")
        counts = self.topic_counts()
        per_topic = ", ".join(one(t, w, lost, before) for t, (_, w, lost, before) in counts.items()
                              if t in self.subs or w or lost)
        text = f"{self.writer.total} messages ({self.writer.flushed_count} flushed)"
        if per_topic:
            text += f" [{per_topic}]"
        text += (f"; {sum(c[2] for c in counts.values())} lost, {sum(self.writer.bytes.values())} bytes, "
                 f"lag max {self.stats.lag_max_s * 1e3:.1f} ms")
        if self.discovery.pending:
            text += f"; waiting for {', '.join(self.discovery.pending)}"
        return text

    def log_counts(self) -> None:
        self.get_logger().info(f"recorded {self.counts_text()}")

    def close(self) -> None:
        """Close the bag (run_node calls this after the spin loop): metadata.yaml with ``recorder_stats``,
        or, after a refused write, only release the file (the first error stands)."""
        if self.failure is None:
            self.writer.set_custom_data(STATS_KEY, self.stats.to_json(self.writer.counts, self.writer.bytes))
        try:
            self.writer.close()
        except BagWriteError as exc:
            self.write_failed(exc)
        if self.failure is None:
            self.get_logger().info(f"bag closed: {self.writer.path}: {self.counts_text()} in "
                                   f"{time.monotonic() - self.started:.1f} s")


def main(args: list[str] | None = None) -> int:
    """run_node's exit code (0, or 2 for a bad parameter), or EXIT_WRITE_ERROR after a refused write."""
    built: list[RecorderNode] = []

    def factory() -> RecorderNode:
        built.append(RecorderNode())
        return built[-1]

    code = run_node(factory, args, params=PARAMS)
    if code == 0 and built and built[-1].failure is not None:
        return EXIT_WRITE_ERROR
    return code


if __name__ == "__main__":
    raise SystemExit(main())
