"""Checking an MCAP file record by record: :func:`scan_mcap` reads it in file order, checks
every length and CRC, reports each chunk and hands the messages of the intact chunks on
(``vines bag check``, ``vines bag salvage`` and every reader of a bag build on it)."""

from __future__ import annotations

import os
import struct
import zlib
from collections.abc import Callable
from pathlib import Path
from typing import Any

from vines_ros.bag.errors import BagError
from vines_ros.bag.files import check_magic
from vines_ros.bag.mcap_records import (
    CHANNEL,
    CHUNK,
    CHUNK_INDEX,
    DATA_END,
    DATA_END_LENGTH,
    DATA_RECORDS,
    FOOTER,
    HEADER,
    MCAP_MAGIC,
    MESSAGE,
    MESSAGE_INDEX,
    METADATA,
    OPCODES,
    RECORD_HEAD,
    RECORD_HEAD_STRUCT,
    SCHEMA,
    STATISTICS,
    SUMMARY_RECORDS,
    ChunkRecords,
    DamageError,
    McapChannel,
    McapSchema,
    RecordFields,
    decompress_chunk,
    read_channel,
    read_schema,
)
from vines_ros.bag.reports import ChunkReport, McapScan

MessageSink = Callable[[McapChannel, int, bytes], None]
"""Receives each message of an intact chunk: its channel, log time [ns] and bytes."""


def seconds_text(ns: int) -> str:
    """A log time [ns] as seconds with 6 decimals, as every bag message shows it."""
    return f"{ns * 1e-9:.6f}"


class _StopScanError(Exception):
    """Ends a scan at its first problem."""


class _Scanner:
    """One pass over an MCAP file in file order (see :func:`scan_mcap`)."""

    def __init__(self, scan: McapScan, buffer: Any, sink: MessageSink | None, stop: bool) -> None:
        self.scan, self.buffer, self.sink, self.stop = scan, buffer, sink, stop
        self.size = scan.size
        self.last_chunk: tuple[ChunkReport, dict[int, list[tuple[int, int]]] | None] | None = None
        self.chunk_indexes: list[tuple[int, ...]] = []
        self.data_end: int | None = None

    def problem(self, text: str) -> None:
        self.scan.problems.append(text)
        if self.stop:
            raise _StopScanError

    def run(self) -> None:
        try:
            self._records()
            self._cross_checks()
        except _StopScanError:
            pass

    def _records(self) -> None:
        pos, first = len(MCAP_MAGIC), True
        while True:
            left = self.size - pos
            if left == 0:
                self.scan.intact_end = pos
                self.problem(
                    "no footer: the file ends after the last complete record (the "
                    "writer did not close it)"
                )
                return
            if left < RECORD_HEAD:
                self._torn(pos, f"the file ends {left} bytes into a record at offset {pos}")
                return
            opcode, length = RECORD_HEAD_STRUCT.unpack_from(self.buffer, pos)
            name = OPCODES.get(opcode, f"opcode 0x{opcode:02x}")
            end = pos + RECORD_HEAD + length
            if end > self.size:
                self._torn(
                    pos,
                    f"the {name} record at offset {pos} needs {length} bytes, the file ends "
                    f"after {left - RECORD_HEAD}",
                )
                return
            if first != (opcode == HEADER):
                self.problem(f"{name} record at offset {pos} where the header must be")
                return
            if not self._known(opcode, pos, name):
                return
            try:
                self._record(opcode, pos, pos + RECORD_HEAD, end)
            except DamageError as damage:
                at = "" if "offset" in damage.text else f" (offset {damage.offset})"
                self.problem(f"{damage.text}{at}")
            self.scan.intact_end = end
            first, pos = False, end
            if opcode == FOOTER:
                self._after_footer(pos)
                return

    def _known(self, opcode: int, pos: int, name: str) -> bool:
        """Whether the record may stand here; otherwise the file's structure is lost."""
        if opcode in (HEADER, FOOTER, DATA_END) or opcode >= 0x80:  # private records: skipped
            allowed = True
        else:
            section = DATA_RECORDS if self.data_end is None else SUMMARY_RECORDS
            allowed = opcode in section
        if not allowed:
            where = "data" if self.data_end is None else "summary"
            self.problem(
                f"{name} record at offset {pos} cannot stand in the {where} section: "
                f"the file is damaged from there on"
            )
        return allowed

    def _torn(self, pos: int, text: str) -> None:
        """A record that runs past the end: the file is torn (its writer died while writing)
        or, if it ends with the closing magic, a length field is damaged."""
        self.scan.intact_end = pos
        if self.buffer[self.size - len(MCAP_MAGIC) :] == MCAP_MAGIC:
            self.problem(f"a damaged length: {text}")
        else:
            self.scan.torn = True
            self.problem(f"torn: {text}")

    def _record(self, opcode: int, pos: int, body: int, end: int) -> None:
        name = OPCODES.get(opcode, "private record")
        fields = RecordFields(self.buffer, body, end, f"the {name} record at offset {pos}", pos)
        if opcode not in (CHUNK, MESSAGE_INDEX):
            self.last_chunk = None  # message indexes follow their chunk directly
        if opcode == HEADER:
            self.scan.profile, self.scan.library = fields.string(), fields.string()
        elif opcode == CHUNK:
            self._chunk(pos, end, fields)
        elif opcode in (SCHEMA, CHANNEL, MESSAGE):
            self._inner(opcode, fields, pos)
        elif opcode == MESSAGE_INDEX:
            self._message_index(pos, fields)
        elif opcode == METADATA:
            record = fields.string()
            self.scan.metadata[record] = fields.string_map()
        elif opcode == DATA_END:
            self._data_end(pos, fields)
        elif opcode == STATISTICS:
            self._statistics(fields)
        elif opcode == CHUNK_INDEX:
            start, stop, offset, length = fields.unpack("QQQQ")
            self.chunk_indexes.append((offset, length, start, stop))
        elif opcode == FOOTER:
            self._footer(pos, fields)

    def _chunk(self, pos: int, end: int, fields: RecordFields) -> None:
        chunk = ChunkReport(index=len(self.scan.chunks), offset=pos, length=end - pos)
        self.scan.chunks.append(chunk)
        self.last_chunk = None
        where = f"chunk {chunk.index} at offset {pos}"
        fields.what = "its header"
        try:
            chunk.start_ns, chunk.end_ns, size, crc = fields.unpack("QQQI")
            chunk.compression = fields.string()
            raw = decompress_chunk(chunk.compression, fields.raw(fields.u64()), size, pos)
        except DamageError as damage:
            chunk.problem = damage.text
            self.problem(f"{where}: {damage.text}")
            return
        chunk.crc = "none" if crc == 0 else "ok" if zlib.crc32(raw) == crc else "bad"
        contents = ChunkRecords(self.scan.schemas, self.scan.channels)
        try:
            contents.read(raw, where, pos)
            broken = ""
        except DamageError as damage:
            broken = damage.text
        for channel, _, _ in contents.messages:  # what it holds, or appears to
            chunk.messages[channel.topic] += 1
        times = f"log times {seconds_text(chunk.start_ns)}-{seconds_text(chunk.end_ns)} s"
        log_times = [log_time for _, log_time, _ in contents.messages]
        inside = not log_times or chunk.start_ns <= min(log_times) <= max(log_times) <= chunk.end_ns
        outside = (
            [] if inside else [t for t in log_times if not chunk.start_ns <= t <= chunk.end_ns]
        )
        if chunk.crc == "bad":
            chunk.problem = "its contents do not match its CRC"
            self.problem(f"{where} ({times}) does not match its CRC")
        elif broken:
            chunk.problem = broken
            self.problem(f"{where}: {broken}")
        elif outside:
            chunk.problem = "its header's time range does not cover its messages"
            self.problem(
                f"{where}: a message at log time {seconds_text(outside[0])} s lies outside the "
                f"chunk's {times}"
            )
        if chunk.problem:
            self.last_chunk = (chunk, None)  # its message indexes still say what it held
            return
        for table, value in contents.defined:
            self._define(table, value, pos)
        self.last_chunk = (chunk, contents.offsets)
        if contents.messages:
            self.scan.log_time(chunk.start_ns, chunk.end_ns)
        for channel, log_time, data in contents.messages:
            self.scan.counts[channel.id] += 1
            if self.sink is not None:
                self.sink(channel, log_time, data)

    def _inner(self, opcode: int, fields: RecordFields, pos: int) -> None:
        """A schema, channel or message record outside any chunk (such a message is covered
        by the data CRC only)."""
        if opcode == SCHEMA:
            self._define(self.scan.schemas, read_schema(fields), pos)
        elif opcode == CHANNEL:
            self._define(self.scan.channels, read_channel(fields, self.scan.schemas, pos), pos)
        else:
            channel_id, _, log_time, _ = fields.unpack("HIQQ")
            channel = self.scan.channels.get(channel_id)
            if channel is None:
                raise DamageError(pos, f"a message refers to the unknown channel {channel_id}")
            data = fields.raw(fields.end - fields.pos)
            self.scan.counts[channel_id] += 1
            self.scan.log_time(log_time, log_time)
            if self.sink is not None:
                self.sink(channel, log_time, data)

    def _define(self, table: dict[int, Any], value: Any, pos: int) -> None:
        previous = table.setdefault(value.id, value)
        if previous != value:
            what = "schema" if isinstance(value, McapSchema) else "channel"
            where = "the summary's copy of" if self.data_end is not None else "a second"
            self.problem(f"{where} {what} {value.id} differs from the first (offset {pos})")

    def _message_index(self, pos: int, fields: RecordFields) -> None:
        channel_id = fields.u16()
        size = fields.u32()
        if size % 16:
            raise DamageError(pos, "message index entries are not 16 bytes each")
        entries = sorted(struct.iter_unpack("<QQ", fields.raw(size)))  # (log time, offset)
        if self.last_chunk is None:
            return
        chunk, offsets = self.last_chunk
        channel = self.scan.channels.get(channel_id)
        chunk.indexed[channel.topic if channel else f"channel {channel_id}"] += len(entries)
        if offsets is not None and entries != sorted(offsets.get(channel_id, [])):
            raise DamageError(
                pos,
                f"the message index of chunk {chunk.index} (channel "
                f"{channel_id}) disagrees with the chunk",
            )

    def _data_end(self, pos: int, fields: RecordFields) -> None:
        self.data_end = pos
        crc = fields.u32()
        if crc == 0:
            self.scan.data_crc = "none"
            return
        actual = 0
        for start in range(0, pos, 1 << 20):
            actual = zlib.crc32(self.buffer[start : min(pos, start + (1 << 20))], actual)
        self.scan.data_crc = "ok" if actual == crc else "bad"
        if actual != crc:
            damaged = [c.index for c in self.scan.chunks if c.problem]
            where = (
                f"in chunk(s) {', '.join(map(str, damaged))} above"
                if damaged
                else "outside the chunks' contents: a chunk header, a message index or a "
                "metadata record"
            )
            self.problem(f"the data section does not match its CRC (damage {where})")

    def _statistics(self, fields: RecordFields) -> None:
        fields.unpack("QHIIIIQQ")
        size = fields.u32()
        if size % 10:
            raise DamageError(fields.base, "the statistics' channel counts are not 10 bytes each")
        counts = {}
        for _ in range(size // 10):
            channel_id, count = fields.unpack("HQ")
            counts[channel_id] = count
        self.scan.statistics = counts

    def _footer(self, pos: int, fields: RecordFields) -> None:
        summary_start, _, crc = fields.unpack("QQI")
        self.scan.footer = True
        if self.data_end is None:
            self.problem(f"footer at offset {pos} without a data end record before it")
            return
        expected_start = self.data_end + DATA_END_LENGTH
        if summary_start not in (0, expected_start) or (
            summary_start == 0 and pos != expected_start
        ):
            self.problem(
                f"the footer's summary offset {summary_start} is not where the "
                f"summary starts ({expected_start})"
            )
            return
        if crc == 0:
            self.scan.summary_crc = "none"
            return
        covered = self.buffer[expected_start : pos + RECORD_HEAD + 16]
        self.scan.summary_crc = "ok" if zlib.crc32(covered) == crc else "bad"
        if self.scan.summary_crc == "bad":
            self.problem("the summary section (indexes, statistics) does not match its CRC")

    def _after_footer(self, pos: int) -> None:
        if self.buffer[pos : pos + len(MCAP_MAGIC)] != MCAP_MAGIC or pos + 8 != self.size:
            self.problem(
                f"the file does not end with the MCAP magic right after its footer (offset {pos})"
            )

    def _cross_checks(self) -> None:
        """The summary against the data: statistics counts and chunk indexes (they matter
        for a file without data CRC, whose summary a seeking reader trusts)."""
        if not self.scan.footer:
            return
        scan = self.scan
        if scan.statistics is not None:
            for channel_id in sorted(set(scan.statistics) | set(scan.counts)):
                stated, found = scan.statistics.get(channel_id, 0), scan.counts[channel_id]
                if stated != found:
                    topic = scan.channels[channel_id].topic if channel_id in scan.channels else "?"
                    self.problem(
                        f"the statistics count {stated} messages on channel "
                        f"{channel_id} ({topic}), the chunks hold {found}"
                    )
        found_chunks = {(c.offset, c.length, c.start_ns, c.end_ns) for c in scan.chunks}
        if self.chunk_indexes and set(self.chunk_indexes) != found_chunks:
            self.problem("the summary's chunk index disagrees with the chunks in the file")


def scan_mcap(
    path: str | Path, sink: MessageSink | None = None, *, stop_at_problem: bool = False
) -> McapScan:
    """Read the MCAP file ``path`` in file order, checking every record: lengths, chunk
    decompression, chunk, data and summary CRCs, the footer and the magic at both ends.

    The messages of every intact chunk go to ``sink`` (a chunk whose CRC fails, or that does
    not decode, is reported and skipped). Damage is reported in ``McapScan.problems`` (one
    line each) and never raised; ``stop_at_problem`` ends the scan at the first one. Raises
    :class:`BagError` only when ``path`` cannot be read or is no MCAP file at all.
    """
    import mmap

    path = Path(path)
    scan = McapScan(path)
    try:
        with path.open("rb") as stream:
            scan.size = os.fstat(stream.fileno()).st_size
            check_magic(stream, path)
            with mmap.mmap(stream.fileno(), 0, access=mmap.ACCESS_READ) as buffer:
                _Scanner(scan, buffer, sink, stop_at_problem).run()
    except OSError as exc:
        raise BagError(f"cannot read {path}: {exc.strerror or exc}") from None
    return scan
