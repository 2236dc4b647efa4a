"""Reading a bag once it is verified: :func:`scan_bag` checks every file of a closed bag
(every record, every CRC, metadata.yaml against the data) while it hands on the messages;
:func:`verify_bag`, :func:`open_bag` (a rosbags ``AnyReader``) and
:func:`read_raw_messages` build on it. Damage is a :class:`BrokenBagError`."""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from vines_ros.bag.errors import DAMAGE_HINT, BagError, BrokenBagError
from vines_ros.bag.files import BagFiles, bag_files, require_closed
from vines_ros.bag.layout import jazzy_typestore
from vines_ros.bag.mcap_records import McapChannel
from vines_ros.bag.metadata import metadata_problems
from vines_ros.bag.reports import McapScan
from vines_ros.bag.scan import MessageSink, scan_mcap

if TYPE_CHECKING:
    from rosbags.highlevel import AnyReader


def scan_bag(path: str | Path, sink: MessageSink | None = None) -> tuple[BagFiles, list[McapScan]]:
    """Scan every file of a closed bag, messages to ``sink``, stopping at the first damage
    (a :class:`BrokenBagError`)."""
    bag = bag_files(path)
    require_closed(bag)
    scans = []
    for file in bag.files:
        scan = scan_mcap(file, sink, stop_at_problem=True)
        if scan.problems:
            raise BrokenBagError(
                f"bag {bag.shown} is damaged: {file.name}: {scan.problems[0]}; "
                f"{DAMAGE_HINT.format(path=bag.shown)}"
            )
        scans.append(scan)
    problems = metadata_problems(bag, scans)
    if problems:
        raise BrokenBagError(
            f"bag {bag.shown} is damaged: {problems[0]}; {DAMAGE_HINT.format(path=bag.shown)}"
        )
    return bag, scans


def verify_bag(path: str | Path) -> list[McapScan]:
    """Check a bag completely (every record, every CRC, metadata.yaml against the data).

    :class:`BagError` for a path that is no bag, :class:`BrokenBagError` for damage."""
    return scan_bag(path)[1]


def open_bag(path: str | Path) -> AnyReader:
    """An opened rosbags ``AnyReader`` on a bag directory or bare ``.mcap`` (close it after),
    once :func:`verify_bag` found the bag intact."""
    from rosbags.highlevel import AnyReader, AnyReaderError

    bag, _ = scan_bag(path)
    storage = bag.files[0].parent if bag.directory else bag.files[0]
    reader = AnyReader([storage], default_typestore=jazzy_typestore())
    try:
        reader.open()
    except (AnyReaderError, OSError, ValueError) as exc:
        raise BagError(f"cannot read bag {path}: {exc}") from None
    return reader


@dataclass(frozen=True)
class RawMessage:
    """One recorded message: its topic, ROS type, log time [ns] and CDR bytes."""

    topic: str
    msgtype: str
    log_time_ns: int
    data: bytes


def read_raw_messages(
    path: str | Path, topic_names: Sequence[str] | None = None
) -> Iterator[RawMessage]:
    """Every message of the bag (or of ``topic_names``) in log-time order (file order among
    equal log times), undecoded, once the whole bag was verified."""
    found: list[RawMessage] = []

    def keep(channel: McapChannel, log_time: int, data: bytes) -> None:
        if topic_names is None or channel.topic in topic_names:
            found.append(RawMessage(channel.topic, channel.msgtype, log_time, data))

    scan_bag(path, keep)
    found.sort(key=lambda m: m.log_time_ns)
    yield from found
