"""``vines bag salvage``: copy every intact chunk of a damaged or unfinished bag into a new one.

A SIGKILLed writer leaves an MCAP file without summary and footer (and no metadata.yaml), so
readers refuse it; a damaged disk can leave a chunk whose bytes no longer match its CRC.
:func:`~vines_ros.bag.scan_mcap` reads the file(s) in file order and hands over the
messages of every chunk that decodes and passes its CRC; they are rewritten, bytes and log
times unchanged and in file order, into a new, closed bag. The report names everything that
was not copied: each skipped chunk (offset, log times, the messages it appears to hold) and
the torn tail (its bytes, and the messages readable in it), never silently.
"""

from __future__ import annotations

import contextlib
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

from vines_ros.bag import (
    BagError,
    BagTopic,
    BagWriter,
    McapChannel,
    McapScan,
    bag_files,
    scan_mcap,
)
from vines_ros.bag.layout import CUSTOM_DATA_RECORD, QOS_KEY, TYPE_HASH_KEY
from vines_ros.bag.mcap_records import (
    CHUNK,
    MESSAGE_INDEX,
    OPCODES,
    RECORD_HEAD,
    ChunkRecords,
    DamageError,
    RecordFields,
)
from vines_ros.bag.scan import seconds_text


def _counts(counts: Counter[str]) -> str:
    return ", ".join(f"{topic} {n}" for topic, n in sorted(counts.items())) or "none"


@dataclass
class SalvageReport:
    """What :func:`salvage_bag` recovered, and everything it did not."""

    output: Path
    messages: Counter[str] = field(default_factory=Counter)
    """Recovered messages per topic."""
    dropped: list[str] = field(default_factory=list)
    """One line per part of the input that was not copied (a chunk, the torn tail)."""
    dropped_messages: Counter[str] = field(default_factory=Counter)
    """Messages per topic in what was dropped: by a skipped chunk's message index, else
    those readable in it (then a lower bound)."""
    notes: list[str] = field(default_factory=list)
    """Damage that cost no message (an index, the summary) and unverified copies."""
    unclosed_files: list[str] = field(default_factory=list)

    @property
    def total(self) -> int:
        return sum(self.messages.values())

    def summary(self) -> str:
        lines = [f"recovered {self.total} messages into {self.output}"]
        lines += [f"  {topic}: {count}" for topic, count in sorted(self.messages.items())]
        if self.dropped:
            held = sum(self.dropped_messages.values())
            what = f", holding at least {held} messages ({_counts(self.dropped_messages)})"
            lines.append(f"dropped {len(self.dropped)} part(s){what if held else ''}:")
            lines += [f"  {line}" for line in self.dropped]
        else:
            lines.append("dropped: nothing (every chunk was intact)")
        if self.unclosed_files:
            lines.append(
                f"  {', '.join(sorted(self.unclosed_files))} never closed: what the writer "
                "still held in memory (at most one chunk, docs/recording.md) was never written"
            )
        lines += [f"note: {note}" for note in self.notes]
        return "\n".join(lines)


def _partial_chunk(data: bytes, scan: McapScan) -> tuple[str, Counter[str]]:
    """What the start of a torn chunk record shows: its log times and the messages whose
    records are whole in the part that decompresses (nothing of it is verifiable)."""
    fields = RecordFields(data, RECORD_HEAD, len(data), "the torn chunk")
    try:
        start, end, _, _ = fields.unpack("QQQI")  # times, uncompressed size, CRC
    except DamageError:
        return "", Counter()
    times = f" (log times {seconds_text(start)}-{seconds_text(end)} s)"
    try:
        compression = fields.string()
        fields.u64()  # the records' length: more than the file holds
        body = data[fields.pos :]
        if compression == "zstd":
            import zstandard

            records = zstandard.ZstdDecompressor().decompressobj().decompress(body)
        elif compression == "":
            records = body
        else:
            return times, Counter()
    except Exception:  # DamageError, zstandard.ZstdError: the readable part ends in garbage
        return times, Counter()
    contents = ChunkRecords(scan.schemas, scan.channels)
    with contextlib.suppress(DamageError):  # the records end cut short
        contents.read(records, "the torn chunk", scan.intact_end)
    return times, Counter(channel.topic for channel, _, _ in contents.messages)


def _torn_tail(source: Path, scan: McapScan, report: SalvageReport) -> None:
    """Describe the bytes after the last whole record of a file that has no footer."""
    size = scan.size - scan.intact_end
    if size == 0:
        return
    with source.open("rb") as stream:
        stream.seek(scan.intact_end)
        tail = stream.read()
    what, found = "unreadable bytes", Counter[str]()
    if scan.torn and tail and tail[0] in OPCODES:
        what = f"an incomplete {OPCODES[tail[0]]} record"
        if tail[0] == MESSAGE_INDEX:
            what += " (its chunk was recovered: no message lost)"
        elif tail[0] == CHUNK:
            times, found = _partial_chunk(tail, scan)
            unread = "" if found else "; its messages cannot be read (a cut compressed block)"
            what = f"the chunk being written{times}{unread}"
    elif scan.problems:
        what += f" ({scan.problems[-1]})"
    readable = (
        f", {sum(found.values())} messages readable in it ({_counts(found)})" if found else ""
    )
    report.dropped.append(
        f"{source.name}: torn tail of {size} bytes from offset {scan.intact_end}: {what}{readable}"
    )
    report.dropped_messages.update(found)


def _copy_file(source: Path, writer: BagWriter, report: SalvageReport) -> McapScan:
    """Copy the intact chunks of one MCAP file (what was left behind: the scan says)."""
    from rosbags.rosbag2.errors import ReaderError
    from rosbags.rosbag2.metadata import parse_qos

    outputs: dict[int, BagTopic] = {}

    def copy(channel: McapChannel, log_time: int, data: bytes) -> None:
        topic = outputs.get(channel.id)
        if topic is None:
            try:
                qos = parse_qos(channel.metadata.get(QOS_KEY, ""))
            except ReaderError:
                qos = []
                report.notes.append(f"{channel.topic}: unreadable offered QoS, not copied")
            schema = channel.schema
            topic = writer.add_topic(
                channel.topic,
                channel.msgtype,
                qos=qos,
                msgdef=schema.data.decode("utf-8", "replace") if schema is not None else "",
                type_hash=channel.metadata.get(TYPE_HASH_KEY, ""),
            )
            outputs[channel.id] = topic
        writer.write(topic, log_time, data)
        report.messages[channel.topic] += 1

    return scan_mcap(source, copy)


def _report_scan(source: Path, scan: McapScan, report: SalvageReport) -> None:
    """Name every chunk the scan skipped, the torn tail and damage that cost nothing."""
    for chunk in scan.chunks:
        if chunk.problem:
            if chunk.indexed:
                held = f"; it held {_counts(chunk.indexed)} (its message index)"
            elif chunk.messages:
                held = f"; readable in it: {_counts(chunk.messages)}"
            else:
                held = ""
            report.dropped.append(
                f"{source.name}: chunk {chunk.index} at offset {chunk.offset} ({chunk.length} "
                f"bytes, log times {seconds_text(chunk.start_ns)}-{seconds_text(chunk.end_ns)} s) "
                f"skipped: {chunk.problem}{held}"
            )
            report.dropped_messages.update(chunk.indexed or chunk.messages)
    unverified = sum(1 for c in scan.chunks if c.crc == "none")
    if unverified:
        report.notes.append(f"{source.name}: {unverified} chunk(s) have no CRC: copied unverified")
    if not scan.footer:
        report.unclosed_files.append(source.name)
        _torn_tail(source, scan, report)
        return
    skipped = [f"chunk {c.index} at offset {c.offset}" for c in scan.chunks if c.problem]
    consequence = "" if skipped else " (no message lost)"  # else: the skipped chunks explain it
    for problem in scan.problems:
        if not any(problem.startswith(prefix) for prefix in skipped):
            report.notes.append(f"{source.name}: {problem}{consequence}")


def salvage_bag(broken: str | Path, output: str | Path) -> SalvageReport:
    """Rewrite the intact chunks of ``broken`` (bag directory or ``.mcap``) into ``output``.

    ``output`` must not exist. Raises :class:`BagError` if there is nothing to salvage.
    """
    bag = bag_files(broken)
    output = Path(output)
    if output.exists():
        raise BagError(f"output {output} exists already; choose a new directory")
    report = SalvageReport(output=output)
    with BagWriter(output) as writer:
        for source in bag.files:
            scan = _copy_file(source, writer, report)
            _report_scan(source, scan, report)
            writer.custom_data.update(scan.metadata.get(CUSTOM_DATA_RECORD, {}))
    if report.total == 0:
        lost = f" ({report.dropped[0]})" if report.dropped else ""
        raise BagError(
            f"no intact message in {broken}{lost}: the recorder died before its first chunk "
            f"was written, or every chunk is damaged; an empty bag was left in {output}"
        )
    return report
