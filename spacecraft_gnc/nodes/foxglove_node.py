"""``foxglove_node``: a live run in Foxglove. ROS topics are forwarded, CDR bytes unchanged, through the
foxglove-sdk WebSocket server.

    foxglove_node [--ros-args --params-file config/foxglove_node.yaml] [-p port:=8765] [-p host:=127.0.0.1]
                  [-p topics:="['state', '/tf']"] [-r __ns:=/sat1]

then open ``ws://127.0.0.1:8765`` in Foxglove with ``config/foxglove_layout.json`` (docs/foxglove.md).

* The node is ``foxglove_node`` in ``/gnc`` (``names.FOXGLOVE_NODE``, ``names.NAMESPACE``). ``topics``
  resolve as the recorder's do (``ros.graph.resolve_topics``): relative names in the node's namespace,
  absolute ones as given.
* Every topic whose type the suite knows (``names.topic_type``) is subscribed at start-up with the
  recorder's QoS (``ros.qos.recorder_qos``: latched topics RELIABLE + TRANSIENT_LOCAL, so a client that
  connects later still gets the schedule and the reference; streams RELIABLE + VOLATILE). Any other topic
  (``/tf``, ``pose``, markers, ...) is found in the ROS graph every ``discovery_period`` s and subscribed
  once it has a publisher, with its type and a QoS matching what is offered (``ros.qos.matching_qos``;
  both ways in ``ros.discovery.TopicDiscovery``, shared with the recorder).
* Subscriptions are raw: the CDR bytes go out as they arrived, never deserialized. Each topic is one
  Foxglove channel: message encoding ``cdr``, schema encoding ``ros2msg``, schema name the ROS type
  (``spacecraft_gnc_msgs/msg/GyrostatState``), schema data the concatenated definition a bag embeds
  (``bag.message_definition``; else the one rosbags generates, as ``bag.BagWriter`` does). A message's log
  time is its receive time (rmw's ``received_timestamp``, system clock, ns).
* The server binds ``host`` (loopback by default) on ``port`` (0: any free port; the URL is logged).
  There clients meet ``service.subprotocol_proxy``, which relays each connection to the SDK's server on a
  free loopback port and lets a client offer the protocol as ``foxglove.websocket.v1`` (older Lichtblick,
  ``@foxglove/ws-protocol`` 0.8) as well as the SDK's own ``foxglove.sdk.v1``.
  A port in use, an unknown host or any other bad parameter ends the node at start-up with exit 2 and one
  line naming the parameter (``ros.runtime``). SIGINT / SIGTERM stop the server and exit 0.
* ``/diagnostics``: subscribed clients, channels, and per topic the publishers matched, the messages
  received, those forwarded (a message is forwarded when at least one client is subscribed to its
  channel) and those dropped before the bridge took them (its subscription's history of ``queue_depth``
  overwritten while it was behind: gaps in the writers' sequence numbers,
  ``service.sequence_gaps.SequenceGaps``). New drops are logged once per report period, every count at
  shutdown. The SDK's own per-client backlog (``client_backlog``) drops a slow client's oldest messages
  and says so only in a log record without a count: each such record is counted
  (``client_backlog_overflows``) and logged (docs/foxglove.md, "What the bridge drops").
* The bridge is a viewer: its ``/diagnostics`` follow the time base of the run it shows, stamped with the
  newest ``/clock`` value it forwarded (the plant's simulated time in lock-step), and with the wall clock
  only while no ``/clock`` has come (a real-time run, or before the plant's first tick).
"""
from __future__ import annotations

import errno
import logging
import struct
import threading
import time

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.time import Time

from ..bag.definitions import BagError, make_typestore, message_definition, normalize_type
from ..ros import names
from ..ros.diagnostics import OK, WARN, Health
from ..ros.discovery import TopicDiscovery
from ..ros.graph import message_class, resolve_topics
from ..ros.params import ParamError, ParamSpec, declare_params, reject_unknown_overrides
from ..ros.runtime import run_node
from ..ros.time_base import announce, node_time_base
from ..service.sequence_gaps import SequenceGaps
from ..service.subprotocol_proxy import SubprotocolProxy

REPORT_PERIOD = 1.0   # [s] the diagnostics' key-values are refreshed this often (steady clock)
SDK_BACKLOG_LOGGER = "foxglove.websocket.connected_client.send_lossy"   # the SDK's "outbox ... full" record
#: Logged once the server listens and the start-up subscriptions exist (a launcher or a test waits for it).
READY_TEXT = "ready: ws://"
LOOPBACK = ("127.0.0.1", "localhost", "::1")
UPSTREAM_HOST = "127.0.0.1"        # the SDK server, behind the proxy: never beyond loopback

PARAMS = (
    ParamSpec("host", "127.0.0.1", "Address the WebSocket server binds. The default keeps it on loopback; "
              "0.0.0.0 makes the run visible to the network."),
    ParamSpec("port", 8765, "TCP port of the WebSocket server (0: any free port; the URL is logged).",
              low=0, high=65535),
    ParamSpec("topics", list(names.RUN_TOPICS), "Topics to forward: relative ones resolve in the node's "
              "namespace (default /gnc), absolute ones as given. A topic of a type the suite knows is "
              "subscribed at start-up, any other once it has a publisher."),
    ParamSpec("discovery_period", 1.0, "Seconds between polls of the ROS graph for topics not subscribed "
              "yet.", low=0.05, high=60.0),
    ParamSpec("queue_depth", 1000, "Depth of each subscription's history (KEEP_LAST).", low=1, high=100000),
    ParamSpec("client_backlog", 16384, "Messages buffered per client (the server drops a slow client's oldest "
              "ones beyond it). A lock-step run sends thousands a second.", low=16, high=1000000),
)


def schema_text(msgtype: str) -> str:
    """The ``ros2msg`` schema of ``msgtype``: the definition a bag embeds (the ``.msg`` files of the ament
    index), else the one the rosbags type store generates; BagError when neither knows the type."""
    text = message_definition(msgtype)
    if text is not None:
        return text
    store = make_typestore()
    try:
        text, _ = store.generate_msgdef(normalize_type(msgtype), ros_version=2)
    except Exception as exc:   # noqa: BLE001  (rosbags raises its own kinds for an unknown type)
        raise BagError(f"message type {msgtype}: no definition ({exc})") from None
    return text


class _Listener:
    """foxglove-sdk server callbacks (called on the server's threads): who is subscribed to what."""

    def __init__(self):
        self.lock = threading.Lock()
        self.subscriptions: set[tuple[int, int]] = set()     # (client id, channel id)

    def on_subscribe(self, client, channel) -> None:
        with self.lock:
            self.subscriptions.add((client.id, channel.id))

    def on_unsubscribe(self, client, channel) -> None:
        with self.lock:
            self.subscriptions.discard((client.id, channel.id))

    def clients(self) -> int:
        with self.lock:
            return len({c for c, _ in self.subscriptions})


class FoxgloveNode(Node):
    """Forwards ``topics`` to Foxglove clients of a WebSocket server; see the module docstring."""
    PARAMS = PARAMS

    stop_message = "stopping the Foxglove server"

    def __init__(self, **node_kwargs):
        import foxglove
        super().__init__(names.FOXGLOVE_NODE, namespace=names.NAMESPACE, **node_kwargs)
        self.config = declare_params(self, PARAMS)
        reject_unknown_overrides(self)
        self.requested = resolve_topics(self, self.config["topics"])
        self.discovery = TopicDiscovery(self, self.requested, self.config["queue_depth"],
                                        lambda topic, msgtype, qos, why: self._forward(topic, msgtype, qos),
                                        self._choose_type)
        self.subs: dict[str, object] = {}
        self.channels: dict[str, object] = {}
        self.unavailable: dict[str, str] = {}             # topic -> why it cannot be forwarded
        self.received = {t: 0 for t in self.requested}
        self.forwarded = {t: 0 for t in self.requested}
        self.lost = {t: 0 for t in self.requested}
        self.gaps = {t: SequenceGaps() for t in self.requested}
        self.dropped_reported = 0
        self.listener = _Listener()
        self.backlog_watch = BacklogWatch(foxglove)
        self.context_fg = foxglove.Context()
        self.server = self._start_server(foxglove)
        self.url = f"ws://{self._url_host()}:{self.proxy.port}"
        if self.config["host"] not in LOOPBACK:
            self.get_logger().warning(f"{self.url}: the server listens on {self.config['host']}, beyond "
                                      f"loopback: anyone who reaches it sees the run")
        self.clock_topic = self.resolve_topic_name(names.CLOCK)
        self.run_clock_ns: int | None = None      # the newest /clock value forwarded [ns]
        self.health = Health(self, stamp=self._health_stamp)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(self.config["discovery_period"], self.discovery.discover, clock=steady)
        self.create_timer(REPORT_PERIOD, self.report, clock=steady)
        self.discovery.subscribe_known()
        self.discovery.discover()
        self.report()
        later = " (the others once they have a publisher)" if self.discovery.pending else ""
        self.get_logger().info(f"{READY_TEXT}{self._url_host()}:{self.proxy.port} forwarding "
                               f"{len(self.subs)} of {len(self.requested)} topics{later}: "
                               f"{', '.join(self.requested)}")
        announce(self, node_time_base(self), f"viewers on {self.url} and messages on {len(self.requested)} topics")

    def _start_server(self, foxglove):
        """The SDK's server on a free loopback port, and in front of it, where clients connect, the proxy
        that lets them offer either name of the protocol (``service.subprotocol_proxy``)."""
        host, port = self.config["host"], self.config["port"]
        try:
            self.proxy = SubprotocolProxy(host, port)          # binds now: a bad host or port
        except OSError as exc:                                            # ends the start-up, exit 2
            name = "port" if isinstance(exc, PermissionError) or exc.errno == errno.EADDRINUSE else "host"
            raise ParamError(f"parameter {name}: cannot listen on {host}:{port}: {exc.strerror or exc}") from None
        try:
            server = foxglove.start_server(name=self.get_fully_qualified_name(), host=UPSTREAM_HOST, port=0,
                                           context=self.context_fg, server_listener=self.listener,
                                           message_backlog_size=self.config["client_backlog"])
        except RuntimeError as exc:
            self.proxy.stop()
            raise ParamError(f"cannot start the Foxglove server on {UPSTREAM_HOST}: {exc}") from None
        self.proxy.start(UPSTREAM_HOST, server.port)
        return server

    def _url_host(self) -> str:
        host = self.config["host"]
        return f"[{host}]" if ":" in host else host

    # -- subscriptions and channels --
    def _choose_type(self, topic: str, types: list, offered: list) -> str | None:
        msgtype = offered[0].topic_type
        if self.unavailable.get(topic, "").startswith(msgtype + ":"):
            return None                                   # said once; wait for another type
        return msgtype

    def _forward(self, topic: str, msgtype: str, qos) -> bool:
        """Subscribe ``topic`` raw and advertise its channel; a type that is not installed here or has
        no definition is logged once and left out."""
        import foxglove
        try:
            cls = message_class(msgtype)
            schema = foxglove.Schema(name=normalize_type(msgtype), encoding="ros2msg",
                                     data=schema_text(msgtype).encode())
        except (ImportError, AttributeError, BagError) as exc:
            self.unavailable[topic] = f"{msgtype}: {exc}"
            self.get_logger().error(f"{topic}: type {msgtype} cannot be forwarded ({exc})")
            return False
        self.unavailable.pop(topic, None)
        channel = foxglove.Channel(topic, schema=schema, message_encoding="cdr", context=self.context_fg,
                                   metadata={"ros_type": msgtype})
        self.channels[topic] = channel
        self.subs[topic] = self._subscription(cls, topic, channel, qos)
        self.get_logger().info(f"forwarding {topic} [{msgtype}] {qos.reliability.name.lower()}/"
                               f"{qos.durability.name.lower()} as channel {channel.id()}")
        return True

    def _subscription(self, cls, topic: str, channel, qos):
        """A raw subscription; the rmw's message-lost event (when it has one) counts ``lost:<topic>``."""
        def lost(info):
            # the change counts since the last read of the status, which may not be this event's (the
            # pitfall spacecraft_gnc/ros/peers.py describes): the total too
            self.lost[topic] = max(self.lost[topic] + info.total_count_change, info.total_count)
        return self.discovery.raw_subscription(cls, topic, self._callback(topic, channel), qos, message_lost=lost)

    def _callback(self, topic: str, channel):
        received, forwarded, gaps = self.received, self.forwarded, self.gaps[topic]
        writers = (lambda: self.subs[topic].get_publisher_count() if topic in self.subs else 1)

        def on_message(data: bytes, info) -> None:
            received[topic] += 1
            gaps.take(info.get("publication_sequence_number"), info.get("source_timestamp"), writers)
            if topic == self.clock_topic and (ns := clock_ns(data)) is not None:
                self.run_clock_ns = ns
            if channel.has_sinks():
                channel.log(data, log_time=info.get("received_timestamp") or time.time_ns())
                forwarded[topic] += 1
        return on_message

    # -- diagnostics and the end --
    def _health_stamp(self):
        """The run's time: the newest /clock forwarded, else the wall clock (module docstring)."""
        if self.run_clock_ns is None:
            return self.get_clock().now().to_msg()
        return Time(nanoseconds=self.run_clock_ns).to_msg()

    def report(self) -> None:
        clients = self.listener.clients()
        values = {"url": self.url, "clients": clients, "channels": len(self.channels),
                  "received": sum(self.received.values()), "forwarded": sum(self.forwarded.values()),
                  "dropped": self.dropped_total(), "client_backlog_overflows": self.backlog_watch.overflows,
                  "lost": sum(self.lost.values()) if self.discovery.lost_event else "unsupported"}
        for topic in self.requested:
            sub = self.subs.get(topic)
            values.update({f"received:{topic}": self.received[topic],
                           f"forwarded:{topic}": self.forwarded[topic], f"lost:{topic}": self.lost[topic],
                           f"dropped:{topic}": self.gaps[topic].dropped,
                           f"publishers:{topic}": sub.get_publisher_count() if sub is not None else 0})
        if self.discovery.pending:
            values["waiting_for"] = ", ".join(self.discovery.pending)
        self._log_new_drops()
        if self.unavailable:
            self.health.set(WARN, f"{len(self.unavailable)} topics cannot be forwarded: "
                                  f"{', '.join(sorted(self.unavailable))}", **values)
        else:
            self.health.set(OK, f"{self.url}: {len(self.channels)} channels, {clients} clients", **values)

    def dropped_total(self) -> int:
        return sum(g.dropped for g in self.gaps.values())

    def _log_new_drops(self) -> None:
        """One warning per report period with drops: what was dropped since the last, per topic."""
        total = self.dropped_total()
        if total > self.dropped_reported:
            self.dropped_reported = total
            per = ", ".join(f"{t} {g.dropped}" for t, g in self.gaps.items() if g.dropped)
            self.get_logger().warning(f"dropped {total} messages so far before forwarding them (the history of "
                                      f"queue_depth {self.config['queue_depth']} overwritten): {per}")
        self.backlog_watch.log_new(self.get_logger(), self.config["client_backlog"])

    def close(self) -> None:
        """Stop the server (run_node calls this after the spin loop): clients are disconnected."""
        self.server.stop()
        self.proxy.stop()
        counts = ", ".join(f"{t}: {n}" + (f" (dropped {self.gaps[t].dropped})" if self.gaps[t].dropped else "")
                           + (f" (lost {self.lost[t]})" if self.lost[t] else "")
                           for t, n in self.forwarded.items() if n or self.lost[t] or self.gaps[t].dropped)
        self.get_logger().info(f"server stopped ({self.url}); forwarded {sum(self.forwarded.values())} "
                               f"messages, dropped {self.dropped_total()}, client backlog overflows "
                               f"{self.backlog_watch.overflows} [{counts}]")


class BacklogWatch(logging.Handler):
    """Counts the SDK's records of a client's backlog overflowing (``SDK_BACKLOG_LOGGER``: foxglove-sdk
    drops that client's oldest messages and logs that, with no count); the SDK's logging goes to this
    handler only (not propagated)."""

    def __init__(self, foxglove):
        super().__init__(logging.INFO)
        self.overflows, self.reported, self.last = 0, 0, ""
        sdk = logging.getLogger("foxglove")
        sdk.propagate = False
        sdk.addHandler(self)
        foxglove.set_log_level("INFO")        # routes the SDK's records to Python logging (first call only)

    def emit(self, record) -> None:
        if record.name == SDK_BACKLOG_LOGGER:
            self.overflows += 1
            self.last = record.getMessage()

    def log_new(self, logger, backlog: int) -> None:
        if self.overflows > self.reported:
            self.reported = self.overflows
            logger.warning(f"a client's backlog of {backlog} messages overflowed ({self.overflows} times so far: "
                           f"'{self.last}'): the SDK dropped its oldest messages without counting them")


def clock_ns(data: bytes) -> int | None:
    """The time [ns] of a raw ``rosgraph_msgs/Clock`` (CDR: a 4-byte encapsulation header, then
    ``int32 sec``, ``uint32 nanosec`` in the byte order it names); None for bytes too short."""
    if len(data) < 12:
        return None
    order = "<" if data[1] & 1 else ">"
    sec, nanosec = struct.unpack_from(order + "iI", data, 4)
    return sec * 1_000_000_000 + nanosec


def main(args: list[str] | None = None) -> int:
    return run_node(FoxgloveNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
