"""metadata.yaml read back: :func:`read_metadata`, the log-time clock it names, and
:func:`metadata_problems`, every place where it disagrees with the MCAP files."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from vines_ros.bag.errors import BrokenBagError
from vines_ros.bag.files import BagFiles, bag_files
from vines_ros.bag.layout import CUSTOM_DATA_RECORD, LOG_TIME_CLOCK_KEY, QOS_KEY, TYPE_HASH_KEY
from vines_ros.bag.reports import McapScan


def read_metadata(path: Path) -> dict[str, Any]:
    """``rosbag2_bagfile_information`` of a metadata.yaml; :class:`BrokenBagError` if it is
    not a rosbag2 metadata file."""
    import yaml

    try:
        document = yaml.load(
            path.read_bytes(), Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader)
        )
    except (OSError, yaml.YAMLError, ValueError) as exc:
        raise BrokenBagError(f"{path} is not valid YAML ({type(exc).__name__})") from None
    info = document.get("rosbag2_bagfile_information") if isinstance(document, dict) else None
    if not isinstance(info, dict):
        raise BrokenBagError(f"{path} has no rosbag2_bagfile_information mapping")
    return info


def _first_difference(stated: Any, found: Any, path: str) -> tuple[str, Any, Any] | None:
    """Where two YAML values first differ: (path, stated value, found value), or None."""
    if isinstance(stated, dict) and isinstance(found, dict):
        for key in sorted(set(stated) | set(found), key=str):
            difference = _first_difference(stated.get(key), found.get(key), f"{path}.{key}")
            if difference:
                return difference
        return None
    if isinstance(stated, list) and isinstance(found, list) and len(stated) == len(found):
        for i, (a, b) in enumerate(zip(stated, found, strict=True)):
            difference = _first_difference(a, b, f"{path}[{i}]")
            if difference:
                return difference
        return None
    return None if stated == found else (path, stated, found)


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _described_topics(scans: Sequence[McapScan]) -> dict[tuple[str, str], dict[str, Any]]:
    """metadata.yaml's topic entries as the MCAP channels describe them, per (name, type)."""
    import yaml

    entries: dict[tuple[str, str], dict[str, Any]] = {}
    for scan in scans:
        for channel in scan.channels.values():
            entry = entries.setdefault(
                (channel.topic, channel.msgtype),
                {
                    "serialization_format": channel.message_encoding,
                    "offered_qos_profiles": yaml.safe_load(channel.metadata.get(QOS_KEY) or "[]"),
                    "type_description_hash": channel.metadata.get(TYPE_HASH_KEY),
                    "message_count": 0,
                },
            )
            entry["message_count"] += scan.counts[channel.id]
    return entries


def metadata_problems(bag: BagFiles, scans: Sequence[McapScan]) -> list[str]:
    """Where metadata.yaml disagrees with the MCAP files: the file list, the storage, each
    topic (type, encoding, offered QoS, type hash, message count), the totals and times, the
    custom data and the distribution (where the MCAP files state them)."""
    if bag.metadata is None:
        return []
    import yaml

    try:
        info = read_metadata(bag.metadata)
        problems = []

        def differ(what: str, stated: Any, found: Any) -> None:
            difference = _first_difference(stated, found, what)
            if difference:
                where, a, b = difference
                problems.append(
                    f"metadata.yaml: {where} is {_short(a)}, the MCAP file says {_short(b)}"
                )

        differ("relative_file_paths", info.get("relative_file_paths"), [f.name for f in bag.files])
        differ("storage_identifier", info.get("storage_identifier"), "mcap")
        found = _described_topics(scans)
        stated: dict[tuple[str, str], dict[str, Any]] = {}
        for entry in info.get("topics_with_message_count") or []:
            topic = entry["topic_metadata"]
            qos = topic.get("offered_qos_profiles")
            stated[(str(topic["name"]), str(topic["type"]))] = {
                "serialization_format": topic.get("serialization_format"),
                "offered_qos_profiles": yaml.safe_load(qos) if isinstance(qos, str) else qos,
                "type_description_hash": topic.get("type_description_hash", ""),
                "message_count": entry["message_count"],
            }
        for name, msgtype in sorted(set(stated) | set(found)):
            if (name, msgtype) not in found or (name, msgtype) not in stated:
                where = "metadata.yaml" if (name, msgtype) in stated else "the MCAP file"
                problems.append(f"topic {name} ({msgtype}) is only in {where}")
                continue
            for key, value in stated[(name, msgtype)].items():
                if found[(name, msgtype)][key] is not None:  # not every writer has a type hash
                    differ(f"{name} {key}", value, found[(name, msgtype)][key])
        counts = [scan.message_count for scan in scans]
        times = [(scan.first_ns, scan.last_ns) for scan in scans if scan.first_ns is not None]
        start = min((t[0] for t in times), default=0)
        differ("message_count", info.get("message_count"), sum(counts))
        differ("starting_time", info.get("starting_time"), {"nanoseconds_since_epoch": start})
        duration = max((t[1] for t in times), default=start) - start
        differ("duration", info.get("duration"), {"nanoseconds": duration})
        files = {f.get("path"): f for f in info.get("files") or [] if isinstance(f, dict)}
        for scan in scans:
            first = scan.first_ns or 0
            differ(
                f"files: {scan.path.name}",
                files.get(scan.path.name),
                {
                    "path": scan.path.name,
                    "starting_time": {"nanoseconds_since_epoch": first},
                    "duration": {"nanoseconds": (scan.last_ns or first) - first},
                    "message_count": scan.message_count,
                },
            )
        differ("compression_format", info.get("compression_format"), "")  # chunks compress
        differ("compression_mode", info.get("compression_mode"), "")
        lists = any(isinstance(q["offered_qos_profiles"], list) for q in stated.values())
        if lists and not (isinstance(info.get("version"), int) and info["version"] >= 9):
            problems.append(
                f"metadata.yaml: version {info.get('version')!r} stores the offered QoS as "
                "text, this one has lists (version 9 and later)"
            )
        custom = {
            k: v for scan in scans for k, v in scan.metadata.get(CUSTOM_DATA_RECORD, {}).items()
        }
        if custom:
            differ("custom_data", info.get("custom_data"), custom)
        distro = next(
            (s.metadata["rosbag2"].get("ROS_DISTRO") for s in scans if "rosbag2" in s.metadata),
            None,
        )
        if distro:
            differ("ros_distro", info.get("ros_distro"), distro)
    except BrokenBagError as exc:
        return [str(exc)]
    except (KeyError, TypeError, ValueError, AttributeError, yaml.YAMLError) as exc:
        return [f"metadata.yaml does not follow rosbag2's layout ({type(exc).__name__}: {exc})"]
    return problems


def bag_log_time_clock(path: str | Path) -> str | None:
    """The clock of a bag's log times (``custom_data`` ``vines.log_time_clock``), if named."""
    bag = bag_files(path)
    if bag.metadata is not None:
        custom = read_metadata(bag.metadata).get("custom_data") or {}
        return custom.get(LOG_TIME_CLOCK_KEY) if isinstance(custom, Mapping) else None
    return None
