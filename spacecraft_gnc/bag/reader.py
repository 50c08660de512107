"""Reading a bag back: :func:`read_run` (rosbags), :func:`bag_summary` (metadata.yaml), and an independent
second reader, :func:`read_run_mcap` / :func:`check_with_mcap` (``mcap`` + ``mcap_ros2.decoder``), which
:func:`verify_bag` sets against the first.

ROS-free (no rclpy). ``path`` is always a run folder (holding the bag directory) or the bag directory.
"""
from __future__ import annotations

from pathlib import Path

from .definitions import BagError, deserialize_cdr, make_typestore
from .qos_metadata import qos_to_dict
from .writer import STATS_KEY


def _is_bag_dir(path: Path) -> bool:
    return path.is_dir() and ((path / "metadata.yaml").is_file() or any(path.glob("*.mcap")))


def find_bag(run: str | Path) -> Path:
    """The bag directory of ``run``: ``run`` itself if it is one, else its one bag sub-folder (``bag``
    preferred when there are several)."""
    run = Path(run)
    if not run.exists():
        raise BagError(f"run {str(run)!r} does not exist")
    if run.is_file() and run.suffix == ".mcap":
        return run.parent
    if _is_bag_dir(run):
        return run
    candidates = sorted(p for p in run.iterdir() if _is_bag_dir(p)) if run.is_dir() else []
    if not candidates:
        raise BagError(f"run {str(run)!r} holds no bag (a folder with metadata.yaml or a .mcap file)")
    if len(candidates) > 1:
        named = [p for p in candidates if p.name == "bag"]
        if len(named) == 1:
            return named[0]
        raise BagError(f"run {str(run)!r} holds several bags ({', '.join(p.name for p in candidates)}); "
                       f"name one")
    return candidates[0]


def _require_metadata(bag: Path) -> None:
    if not (bag / "metadata.yaml").is_file():
        raise BagError(f"bag {str(bag)!r} has no metadata.yaml (was the recorder killed? "
                       f"`gnc bag-repair {bag}` restores it)")


def read_run(path: str | Path, topics: list[str] | None = None) -> dict[str, list[tuple[int, object]]]:
    """All messages of a recorded run: ``{topic: [(t_ns, msg), ...]}`` in record-time order.

    ``t_ns`` is the record time (ns; see docs/recording.md); ``msg`` the message deserialized by rosbags
    (a dataclass with the .msg field names; fixed and numeric arrays are numpy arrays, nested messages
    dataclasses). Types come from the definitions embedded in the bag, checked against its type hashes.
    """
    from rosbags.highlevel import AnyReader
    bag = find_bag(path)
    _require_metadata(bag)
    out: dict[str, list[tuple[int, object]]] = {}
    with AnyReader([bag], default_typestore=make_typestore()) as reader:
        conns = [c for c in reader.connections if topics is None or c.topic in topics]
        for conn in conns:
            out.setdefault(conn.topic, [])
        if not conns:       # rosbags reads every connection when given none
            return out
        for conn, t_ns, raw in reader.messages(connections=conns):
            out[conn.topic].append((t_ns, _deserialize(reader, raw, conn)))
    return out


def _deserialize(reader, raw, conn):
    """``raw`` of ``conn`` through the reader's type store (the bag's own definitions), rclpy's way
    (:func:`.definitions.deserialize_cdr`: trailing bytes after the fields are not an error)."""
    if conn.ext.serialization_format != "cdr":
        return reader.deserialize(raw, conn.msgtype)
    return deserialize_cdr(reader.typestore, raw, conn.msgtype)


def bag_summary(path: str | Path) -> dict:
    """What metadata.yaml (through the rosbags reader) says: topics, types, counts, QoS, time span, and
    ``recorder_stats``: what the recorder received, lost and wrote per topic (None when not recorded so,
    e.g. a repaired bag)."""
    from rosbags.rosbag2 import Reader
    bag = find_bag(path)
    _require_metadata(bag)
    with Reader(bag) as reader:
        topics = {}
        for conn in reader.connections:
            entry = topics.setdefault(conn.topic, {
                "type": conn.msgtype, "count": 0, "type_hash": conn.digest,
                "serialization_format": conn.ext.serialization_format,
                "offered_qos_profiles": [qos_to_dict(q) for q in conn.ext.offered_qos_profiles],
            })
            entry["count"] += conn.msgcount
        meta = _metadata_yaml(bag)
        custom = dict(meta.get("custom_data") or {})
        count = int(meta["message_count"])
        start = int(meta["starting_time"]["nanoseconds_since_epoch"]) if count else 0
        end = start + int(meta["duration"]["nanoseconds"]) if count else 0  # the latest message
        return {
            "path": str(bag),
            "version": meta["version"],
            "storage_identifier": meta["storage_identifier"],
            "files": list(meta["relative_file_paths"]),
            "message_count": count,
            "start_ns": start,
            "end_ns": end,
            "duration_s": (end - start) / 1e9 if count else 0.0,
            "custom_data": custom,
            "recorder_stats": _stats(custom.get(STATS_KEY)),
            "topics": dict(sorted(topics.items())),
        }


def _stats(text: str | None) -> dict | None:
    import json
    try:
        return json.loads(text) if text else None
    except ValueError:
        return None


def _metadata_yaml(bag: Path) -> dict:
    import yaml
    try:
        return yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    except (OSError, KeyError, TypeError, yaml.YAMLError) as exc:
        raise BagError(f"bag {str(bag)!r}: metadata.yaml is unreadable: {exc}") from exc


def _mcap_files(bag: Path) -> list[Path]:
    if (bag / "metadata.yaml").is_file():
        return [bag / p for p in _metadata_yaml(bag)["relative_file_paths"]]
    return sorted(bag.glob("*.mcap"))


def _iter_mcap_decoded(bag: Path):
    """(channel, message, decoded or exception) for every message, through mcap + mcap_ros2 only."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    factory = DecoderFactory()
    decoders: dict[int, object] = {}
    for file in _mcap_files(bag):
        with open(file, "rb") as f:
            reader = make_reader(f)
            for schema, channel, message in reader.iter_messages(log_time_order=True):
                if channel.id not in decoders:
                    decoders[channel.id] = factory.decoder_for(channel.message_encoding, schema)
                decoder = decoders[channel.id]
                try:
                    if decoder is None:
                        raise BagError(f"no decoder for {channel.message_encoding}/{schema.encoding}")
                    decoded = decoder(message.data)
                except Exception as exc:  # noqa: BLE001  (counted and reported, never hidden)
                    decoded = exc
                yield schema, channel, message, decoded


def read_run_mcap(path: str | Path) -> dict[str, list[tuple[int, object]]]:
    """The second, independent reader (mcap + mcap-ros2-support): ``{topic: [(log_time_ns, msg)]}``.

    Messages are mcap_ros2's dynamic objects (attribute access by field name, arrays as lists)."""
    bag = find_bag(path)
    out: dict[str, list[tuple[int, object]]] = {}
    for _schema, channel, message, decoded in _iter_mcap_decoded(bag):
        if isinstance(decoded, Exception):
            raise BagError(f"{channel.topic}: message at {message.log_time} does not decode: {decoded}")
        out.setdefault(channel.topic, []).append((message.log_time, decoded))
    return out


def check_with_mcap(path: str | Path) -> dict:
    """Decode every message with mcap + mcap_ros2 and describe the file: profile, schemas, channels."""
    from mcap.reader import make_reader
    bag = find_bag(path)
    counts: dict[str, int] = {}
    errors: list[str] = []
    for _schema, channel, message, decoded in _iter_mcap_decoded(bag):
        counts[channel.topic] = counts.get(channel.topic, 0) + 1
        if isinstance(decoded, Exception):
            errors.append(f"{channel.topic} @ {message.log_time}: {decoded}")
    schemas, channels, profile, summary_counts = {}, {}, None, {}
    for file in _mcap_files(bag):
        with open(file, "rb") as f:
            reader = make_reader(f)
            profile = reader.get_header().profile
            summary = reader.get_summary()
        if summary is None:
            errors.append(f"{file.name}: no summary section")
            continue
        for s in summary.schemas.values():
            text = s.data.decode("utf-8", errors="replace")
            schemas[s.name] = {"encoding": s.encoding, "bytes": len(s.data),
                               "dependencies": [line[5:] for line in text.splitlines()
                                                if line.startswith("MSG: ")],
                               "text": text}
        for c in summary.channels.values():
            channels[c.topic] = {"message_encoding": c.message_encoding,
                                 "schema": summary.schemas[c.schema_id].name if c.schema_id else None,
                                 "metadata": dict(c.metadata)}
            if summary.statistics:
                summary_counts[c.topic] = summary_counts.get(c.topic, 0) + \
                    summary.statistics.channel_message_counts.get(c.id, 0)
    return {"profile": profile, "topics": dict(sorted(counts.items())), "message_count": sum(counts.values()),
            "decode_errors": errors, "schemas": schemas, "channels": channels,
            "summary_counts": summary_counts}


def verify_bag(path: str | Path) -> dict:
    """Both readers over the whole bag: metadata counts, rosbags-deserialized counts and mcap-decoded
    counts must agree per topic, and every message must deserialize in both."""
    summary = bag_summary(path)
    problems: list[str] = []
    try:
        run = read_run(path)
        rosbags_counts = {t: len(v) for t, v in run.items()}
    except Exception as exc:  # noqa: BLE001
        rosbags_counts = {}
        problems.append(f"rosbags reader failed: {exc}")
    try:
        second = check_with_mcap(path)
    except Exception as exc:  # noqa: BLE001
        second = {"topics": {}, "decode_errors": [], "profile": None, "message_count": 0}
        problems.append(f"mcap reader failed: {exc}")
    problems += second["decode_errors"]
    if second.get("profile") not in (None, "ros2"):
        problems.append(f"MCAP profile is {second['profile']!r}, not 'ros2'")
    meta_counts = {t: e["count"] for t, e in summary["topics"].items()}
    for topic in sorted(set(meta_counts) | set(rosbags_counts) | set(second["topics"])):
        m, r, c = meta_counts.get(topic, 0), rosbags_counts.get(topic, 0), second["topics"].get(topic, 0)
        if not m == r == c:
            problems.append(f"{topic}: metadata.yaml {m}, rosbags {r}, mcap {c}")
    return {"agree": not problems, "problems": problems, "metadata_counts": meta_counts,
            "rosbags_counts": rosbags_counts, "mcap_counts": second["topics"],
            "mcap_message_count": second["message_count"], "profile": second.get("profile")}
