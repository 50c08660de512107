"""PeerWatch from liveliness events as rmw delivers them: the ``*_change`` fields count since the status was
last read, so an event may carry the new absolute counts with a change of 0 (seen under load on the first
event of a live publisher); the watch must report the peer alive and lost from the counts as well."""
from types import SimpleNamespace

from spacecraft_gnc.ros.peers import ERROR, OK, PeerWatch


class _Health:
    def __init__(self):
        self.level, self.message, self.values = OK, "active", {}

    def set(self, level, message, **values):
        self.level, self.message = level, message
        self.values.update(values)

    def update(self, **values):
        self.values.update(values)


class _Logger:
    def __init__(self):
        self.errors = []

    def error(self, text):
        self.errors.append(text)


class _Node:
    def __init__(self):
        self.health, self.logger = _Health(), _Logger()

    def get_logger(self):
        return self.logger

    def get_name(self):
        return "plant_node"

    def resolve_topic_name(self, topic):
        return "/gnc/" + topic

    publishers = [SimpleNamespace(node_namespace="/gnc", node_name="tracker_node")]

    def get_publishers_info_by_topic(self, topic):
        return list(self.publishers)


def _event(alive, not_alive, d_alive, d_not_alive):
    return SimpleNamespace(alive_count=alive, not_alive_count=not_alive,
                           alive_count_change=d_alive, not_alive_count_change=d_not_alive)


def _watch():
    node = _Node()
    return node, PeerWatch(node, "torque_command", "tracker")


def test_a_first_event_with_zero_change_still_reports_the_peer_alive():
    node, watch = _watch()
    watch._on_liveliness(_event(1, 0, 0, 0))
    assert node.health.values["peer_tracker"] == "alive"
    assert watch.publishers == {"/gnc/tracker_node"}


def test_a_loss_read_with_zero_change_is_still_reported():
    node, watch = _watch()
    watch._on_liveliness(_event(1, 0, 1, 0))
    watch._on_liveliness(_event(0, 1, 0, 0))          # the lease ran out; the change was read elsewhere
    assert node.health.level == ERROR and node.health.message.startswith("lost tracker /gnc/tracker_node")
    assert node.health.values["peer_tracker"] == "lost" and watch.lost == 1
    assert node.logger.errors and "/gnc/tracker_node" in node.logger.errors[0]


def test_the_reported_changes_alone_are_enough_too():
    node, watch = _watch()
    watch._on_liveliness(_event(1, 0, 1, 0))
    watch._on_liveliness(_event(0, 1, -1, 1))
    assert node.health.values["peer_tracker"] == "lost"
    # the dead writer's entry leaves at its participant lease (not_alive 1 -> 0), then a new one comes
    watch._on_liveliness(_event(0, 0, 0, -1))
    assert node.health.values["peer_tracker"] == "lost" and watch.lost == 1
    watch._on_liveliness(_event(1, 0, 1, 0))
    assert node.health.level == OK and node.health.message == "tracker back on torque_command"
    assert node.health.values["peer_tracker"] == "alive" and watch.lost_at is None


def test_a_clean_stop_is_reported_as_stopped_at_once():
    """SIGTERM / Ctrl-C: the writer is deleted, so the alive count falls with no lease running out (the
    chaos campaign's SIGTERMs went unreported before)."""
    node, watch = _watch()
    watch._on_liveliness(_event(1, 0, 1, 0))
    node.publishers = []                              # the graph no longer lists it
    watch._on_liveliness(_event(0, 0, -1, 0))
    assert node.health.level == ERROR and watch.lost == 1
    assert node.health.message == "lost tracker /gnc/tracker_node: stopped, left torque_command"
    assert node.health.values["peer_tracker"] == "stopped"
    assert float(node.health.values["peer_tracker_lost_at"]) > 0
    assert "deleted" in node.logger.errors[0]
    node.publishers = [SimpleNamespace(node_namespace="/gnc", node_name="tracker_node")]
    watch._on_liveliness(_event(1, 0, 1, 0))          # restarted
    assert node.health.level == OK and node.health.values["peer_tracker"] == "alive"


def test_a_loss_names_the_publisher_the_graph_lost_not_every_one_seen():
    node, watch = _watch()
    node.publishers = [SimpleNamespace(node_namespace="/gnc", node_name="tracker_node"),
                       SimpleNamespace(node_namespace="/gnc", node_name="spare_tracker"),
                       SimpleNamespace(node_namespace="", node_name="_NODE_NAME_UNKNOWN_")]
    watch._on_liveliness(_event(2, 0, 2, 0))
    assert watch.publishers == {"/gnc/tracker_node", "/gnc/spare_tracker"}     # the unnamed one left out
    node.publishers = node.publishers[1:]
    watch._on_liveliness(_event(1, 0, -1, 0))
    assert node.health.values["peer_tracker_nodes"] == "/gnc/tracker_node"
    assert watch.publishers == {"/gnc/spare_tracker"}
