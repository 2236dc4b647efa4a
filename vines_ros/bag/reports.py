"""What a scan of an MCAP file found: :class:`McapScan` for the file, :class:`ChunkReport`
for each chunk (``vines bag check`` prints them, ``vines bag salvage`` acts on them)."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

from vines_ros.bag.mcap_records import MCAP_MAGIC, McapChannel, McapSchema


@dataclass
class ChunkReport:
    """One chunk record of an MCAP file: where it is, what it holds, whether it is intact.

    ``crc`` is ``ok``, ``bad`` (contents differ from the CRC), ``none`` (no CRC written) or
    ``unreadable`` (the record does not decode: lengths, compression)."""

    index: int
    offset: int
    length: int
    compression: str = ""
    start_ns: int = 0
    end_ns: int = 0
    messages: Counter[str] = field(default_factory=Counter)
    """Messages per topic it holds (for a damaged chunk: those readable in it)."""
    indexed: Counter[str] = field(default_factory=Counter)
    """Messages per topic by the message index records that follow it (outside the chunk,
    so they count a damaged chunk's messages too)."""
    crc: str = "unreadable"
    problem: str = ""

    @property
    def message_count(self) -> int:
        return sum(self.messages.values())


@dataclass
class McapScan:
    """What :func:`scan_mcap` found in one MCAP file. ``problems`` is empty for an intact
    file; ``data_crc``/``summary_crc`` are ``ok``, ``bad``, ``none`` or ``missing``."""

    path: Path
    size: int = 0
    profile: str = ""
    library: str = ""
    chunks: list[ChunkReport] = field(default_factory=list)
    schemas: dict[int, McapSchema] = field(default_factory=dict)
    channels: dict[int, McapChannel] = field(default_factory=dict)
    counts: Counter[int] = field(default_factory=Counter)
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    statistics: dict[int, int] | None = None
    first_ns: int | None = None
    last_ns: int | None = None
    """Earliest and latest log time of the messages in intact chunks [ns]."""
    data_crc: str = "missing"
    summary_crc: str = "missing"
    footer: bool = False
    intact_end: int = len(MCAP_MAGIC)
    """Offset up to which every record was read and found whole (the torn tail starts here
    in a file that was never closed)."""
    torn: bool = False
    """The file ends inside a record: its writer was killed while writing."""
    problems: list[str] = field(default_factory=list)

    @property
    def intact(self) -> bool:
        return not self.problems

    @property
    def message_count(self) -> int:
        return sum(self.counts.values())

    def log_time(self, first_ns: int, last_ns: int) -> None:
        """Widen the log-time range of the file by messages from ``first_ns`` to ``last_ns``."""
        self.first_ns = first_ns if self.first_ns is None else min(self.first_ns, first_ns)
        self.last_ns = last_ns if self.last_ns is None else max(self.last_ns, last_ns)

    def topic_counts(self) -> Counter[str]:
        counts: Counter[str] = Counter()
        for channel_id, n in self.counts.items():
            counts[self.channels[channel_id].topic] += n
        return counts
