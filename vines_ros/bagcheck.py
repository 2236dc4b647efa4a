"""``vines bag check BAG``: the integrity of a bag, chunk by chunk.

Every MCAP file of the bag is read record by record (:func:`~vines_ros.bag.scan_mcap`):
each chunk's offset, message count, log-time range and CRC; the data-section and summary
CRCs, the footer and the closing magic; and metadata.yaml against what the MCAP files hold
(file list, message counts per topic). A bag is *intact* when nothing disagrees.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vines_ros.bag import (
    LOG_TIME_CLOCK_KEY,
    BagFiles,
    McapScan,
    bag_files,
    metadata_problems,
    scan_mcap,
)
from vines_ros.bag.layout import CUSTOM_DATA_RECORD


@dataclass
class BagCheck:
    """What :func:`check_bag` found; ``problems`` is empty for an intact bag."""

    bag: BagFiles
    scans: list[McapScan]
    metadata_problems: list[str] = field(default_factory=list)
    run_complete: bool | None = None
    """Whether the plant's ``end`` record is in an intact bag (None: damaged, or not a vines
    run): a bag closed cleanly by a recorder stopped early is intact but incomplete."""

    @property
    def problems(self) -> list[str]:
        found = [f"{scan.path.name}: {p}" for scan in self.scans for p in scan.problems]
        return found + self.metadata_problems

    @property
    def intact(self) -> bool:
        return not self.problems

    @property
    def good(self) -> bool:
        """Intact, and not a vines run cut short."""
        return self.intact and self.run_complete is not False

    @property
    def verified(self) -> bool:
        """Whether every chunk's contents were checked against a CRC (its own or the data
        section's)."""
        return all(
            scan.data_crc == "ok" or all(c.crc == "ok" for c in scan.chunks) for scan in self.scans
        )

    @property
    def log_time_clock(self) -> str | None:
        for scan in self.scans:
            clock = scan.metadata.get(CUSTOM_DATA_RECORD, {}).get(LOG_TIME_CLOCK_KEY)
            if clock:
                return clock
        return None


def check_bag(path: str | Path) -> BagCheck:
    """Check every file of the bag at ``path`` completely (nothing stops at the first damage).

    Raises :class:`~vines_ros.bag.BagError` only for a path that is no bag at all."""
    bag = bag_files(path)
    scans = [scan_mcap(file) for file in bag.files]
    if bag.directory and bag.metadata is None:
        missing = ["no metadata.yaml (the recorder was killed before closing the bag)"]
        return BagCheck(bag, scans, missing)
    check = BagCheck(bag, scans, metadata_problems(bag, scans))
    if check.intact:
        check.run_complete = _run_complete(path)
    return check


def _run_complete(path: str | Path) -> bool | None:
    """Whether the recorded run holds the plant's end record (None: not a vines run)."""
    from vines_ros.bag import BagError, read_run

    try:
        run = read_run(path)
    except BagError:
        return None
    return run.plant_ended if run.plant_events else None


def _seconds(ns: int) -> float:
    return ns * 1e-9


def check_json(check: BagCheck) -> dict[str, Any]:
    """The check as one JSON-ready mapping (times in s, offsets and sizes in bytes)."""
    return {
        "bag": str(check.bag.shown),
        "intact": check.intact,
        "run_complete": check.run_complete,
        "verified": check.verified,
        "log_time_clock": check.log_time_clock,
        "files": [
            {
                "file": scan.path.name,
                "size": scan.size,
                "profile": scan.profile,
                "library": scan.library,
                "footer": scan.footer,
                "torn": scan.torn,
                "data_crc": scan.data_crc,
                "summary_crc": scan.summary_crc,
                "messages": dict(sorted(scan.topic_counts().items())),
                "chunks": [
                    {
                        "index": chunk.index,
                        "offset": chunk.offset,
                        "length": chunk.length,
                        "compression": chunk.compression,
                        "messages": chunk.message_count,
                        "log_time_start": _seconds(chunk.start_ns),
                        "log_time_end": _seconds(chunk.end_ns),
                        "crc": chunk.crc,
                        "problem": chunk.problem or None,
                    }
                    for chunk in scan.chunks
                ],
                "problems": scan.problems,
            }
            for scan in check.scans
        ],
        "metadata": {
            "file": None if check.bag.metadata is None else str(check.bag.metadata),
            "problems": check.metadata_problems,
        },
        "problems": check.problems,
    }


def format_check(check: BagCheck) -> str:
    """The text report of ``vines bag check``."""
    state = "intact" if check.intact else f"DAMAGED ({len(check.problems)} problem(s))"
    if check.run_complete is False:
        state += ", but the recorded run is INCOMPLETE"
    lines = [f"bag {check.bag.shown}: {state}"]
    for scan in check.scans:
        lines.append(
            f"{scan.path.name}: {scan.size} bytes, profile {scan.profile or '?'}, "
            f"written by {scan.library or '?'}"
        )
        lines.append(
            f"  {'chunk':>5} {'offset':>10} {'bytes':>8} {'messages':>8}  {'log times [s]':<27} crc"
        )
        for chunk in scan.chunks:
            times = f"{_seconds(chunk.start_ns):.6f} - {_seconds(chunk.end_ns):.6f}"
            note = f"  {chunk.problem}" if chunk.problem else ""
            lines.append(
                f"  {chunk.index:>5} {chunk.offset:>10} {chunk.length:>8} "
                f"{chunk.message_count:>8}  {times:<27} {chunk.crc}{note}"
            )
        counts: Counter[str] = scan.topic_counts()
        listed = ", ".join(f"{topic} {n}" for topic, n in sorted(counts.items())) or "none"
        lines.append(f"  messages in intact chunks: {sum(counts.values())} ({listed})")
        footer = "ok" if scan.footer else "missing"
        lines.append(
            f"  data section CRC {scan.data_crc}, summary CRC {scan.summary_crc}, "
            f"footer {footer}{', torn at the end' if scan.torn else ''}"
        )
        unverified = sum(1 for c in scan.chunks if c.crc == "none")
        if unverified and scan.data_crc != "ok":
            lines.append(
                f"  {unverified} chunk(s) have no CRC and the data section none either: their "
                "contents cannot be verified (a writer without CRCs: older vines, rosbags, "
                "`ros2 bag record` defaults)"
            )
    if check.bag.metadata is not None:
        agrees = "agrees with the MCAP file(s)" if not check.metadata_problems else "DISAGREES"
        lines.append(f"metadata.yaml: {agrees}")
    if check.log_time_clock:
        lines.append(f"log times: {check.log_time_clock} clock")
    if check.run_complete is not None:
        lines.append(
            "run: complete (the plant's end record is in the bag)"
            if check.run_complete
            else "run: INCOMPLETE: the recording stops before the run's end (no end record of "
            "the plant; the recorder was stopped early or the bag was salvaged)"
        )
    if not check.intact:
        lines.append("problems:")
        lines += [f"  {problem}" for problem in check.problems]
        lines.append(
            f"damaged: `vines bag salvage {check.bag.shown} OUTDIR` copies the intact chunks "
            "into a new bag and names what it leaves behind"
        )
    return "\n".join(lines)
