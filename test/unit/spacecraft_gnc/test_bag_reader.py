"""Every message type of spacecraft_gnc_msgs, serialized by rclpy (``serialize_message``) and written into a
bag, comes back from the bag's reader (``read_run``, rosbags) field by field equal to what was serialized,
and from the second reader (mcap + mcap_ros2) the same: rclpy's bytes carry more than their fields (the rmw's
estimated size, docs/recording.md) and the reader reads them as rclpy does. No ROS process."""
from __future__ import annotations

import random
from pathlib import Path

import pytest

from spacecraft_gnc import bag as B
from support.ros_helpers import assert_same_fields, random_message

MSG_DIR = Path(__file__).resolve().parents[3] / "msg_defs" / "msg"
MESSAGES = sorted(p.stem for p in MSG_DIR.glob("*.msg"))


def _messages(cls, seed: int):
    """The default message (empty strings and sequences) and three with every field set at random."""
    rng = random.Random(seed)
    return [cls()] + [random_message(cls, rng) for _ in range(3)]


def test_the_message_list_is_the_packages():
    assert "TrackerDesign" in MESSAGES and "ReferenceTrajectory" in MESSAGES and len(MESSAGES) >= 14


@pytest.mark.parametrize("name", MESSAGES)
def test_rclpy_serialized_messages_read_back_from_a_bag(name, tmp_path):
    import zlib

    import spacecraft_gnc_msgs.msg as msgs
    from rclpy.serialization import deserialize_message, serialize_message
    cls = getattr(msgs, name)
    msgtype = f"spacecraft_gnc_msgs/msg/{name}"
    sent = _messages(cls, zlib.crc32(name.encode()))
    with B.BagWriter(tmp_path / "bag") as writer:
        writer.add_topic("/m", msgtype)
        for i, msg in enumerate(sent):
            writer.write("/m", 1 + i, serialize_message(msg))
    first = [m for _, m in B.read_run(tmp_path / "bag")["/m"]]
    second = [m for _, m in B.read_run_mcap(tmp_path / "bag")["/m"]]
    assert len(first) == len(second) == len(sent)
    for i, msg in enumerate(sent):
        assert_same_fields(msg, deserialize_message(serialize_message(msg), cls), f"rclpy[{i}]", same_type=True)
        assert_same_fields(msg, first[i], f"bag, rosbags[{i}]")
        assert_same_fields(msg, second[i], f"bag, mcap[{i}]")


def test_the_bytes_rclpy_adds_are_what_rosbags_alone_refuses():
    """The case the reader exists for: TrackerDesign() from rclpy is 100 bytes, its fields 92 (re-serialized
    by rosbags, an independent CDR writer); rosbags' own deserializer refuses it, the reader's does not."""
    from rclpy.serialization import serialize_message
    from rosbags.serde import SerdeError
    from spacecraft_gnc_msgs.msg import TrackerDesign
    from spacecraft_gnc.bag.definitions import deserialize_cdr
    store = B.make_typestore()
    msgtype = "spacecraft_gnc_msgs/msg/TrackerDesign"
    raw = serialize_message(TrackerDesign(alpha=50.0, reference_id="r1"))
    msg = deserialize_cdr(store, raw, msgtype)
    exact = bytes(store.serialize_cdr(msg, msgtype))
    assert len(raw) > len(exact) + 3 and bytes(raw[:len(exact)])[:4] == exact[:4]
    assert msg.alpha == 50.0 and msg.reference_id == "r1"
    with pytest.raises(SerdeError, match="size mismatch"):
        store.deserialize_cdr(raw, msgtype)
    with pytest.raises(B.BagError, match="TrackerDesign: the CDR bytes do not deserialize"):
        deserialize_cdr(store, raw[:40], msgtype)


def test_a_topic_filter_reads_only_those_topics_even_when_none_is_recorded(tmp_path):
    from rclpy.serialization import serialize_message
    from spacecraft_gnc_msgs.msg import RotorTorque, TrackerDesign
    with B.BagWriter(tmp_path / "bag") as writer:
        writer.add_topic("/a", "spacecraft_gnc_msgs/msg/RotorTorque")
        writer.add_topic("/b", "spacecraft_gnc_msgs/msg/TrackerDesign")
        writer.write("/a", 1, serialize_message(RotorTorque(step=3)))
        writer.write("/b", 2, serialize_message(TrackerDesign()))
    assert list(B.read_run(tmp_path / "bag", topics=["/a"])) == ["/a"]
    assert [m.step for _, m in B.read_run(tmp_path / "bag", topics=["/a"])["/a"]] == [3]
    # a filter none of whose topics is in the bag reads nothing (rosbags reads all for no connections)
    assert B.read_run(tmp_path / "bag", topics=["/gnc/state_estimate"]) == {}
