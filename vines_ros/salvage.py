"""``vines bag salvage``: recover every complete record of a bag whose writer was killed.

A SIGKILLed writer leaves an MCAP file without summary and footer (and no metadata.yaml), so
seeking readers refuse it. mcap's non-seeking ``StreamReader`` reads the records in file
order; every complete chunk yields its schemas, channels and messages, and reading stops at
the first truncated record (the chunk being written when the process died). The recovered
messages are rewritten, bytes unchanged and in stream order, into a new valid bag.
"""

from __future__ import annotations

import struct
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from vines_ros.bagio import MCAP_MAGIC, BagError, BagWriter, mcap_files

if TYPE_CHECKING:
    from rosbags.interfaces import Connection

QOS_METADATA_KEY = "offered_qos_profiles"


@dataclass
class SalvageReport:
    """What :func:`salvage_bag` recovered."""

    output: Path
    messages: Counter[str] = field(default_factory=Counter)
    unclosed_files: list[str] = field(default_factory=list)

    @property
    def total(self) -> int:
        return sum(self.messages.values())

    def summary(self) -> str:
        lines = [f"recovered {self.total} messages into {self.output}"]
        lines += [f"  {topic}: {count}" for topic, count in sorted(self.messages.items())]
        if self.unclosed_files:
            unclosed = ", ".join(sorted(self.unclosed_files))
            lines.append(f"  no footer (the unwritten tail is lost): {unclosed}")
        return "\n".join(lines)


def _input_files(broken: Path) -> list[Path]:
    if not broken.exists():
        raise BagError(f"no such bag: {broken}")
    files = mcap_files(broken) if broken.is_dir() else [broken]
    if not files:
        raise BagError(f"{broken} holds no .mcap file to salvage")
    for file in files:
        with file.open("rb") as stream:
            if stream.read(len(MCAP_MAGIC)) != MCAP_MAGIC:
                raise BagError(f"{file} is not an MCAP file (no MCAP magic at its start)")
    return files


def _copy_stream(
    source: Path,
    writer: BagWriter,
    topics: dict[tuple[str, str], Connection],
    report: SalvageReport,
) -> None:
    """Copy the complete records of one MCAP file; stop at the first incomplete one."""
    from mcap.exceptions import McapError
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader
    from rosbags.rosbag2.metadata import parse_qos
    from zstandard import ZstdError

    # A torn record: mcap's short reads surface as EndOfFile (McapError), struct.error on a
    # cut length field, or ZstdError on a cut compressed chunk. A chunk's records are yielded
    # only once the whole chunk decoded, so what was copied before the error is complete.
    torn = (McapError, EOFError, ValueError, struct.error, ZstdError)

    schemas: dict[int, Schema] = {}
    connections: dict[int, Connection] = {}
    with source.open("rb") as stream:
        try:
            for record in StreamReader(stream).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel) and record.id not in connections:
                    schema = schemas[record.schema_id]
                    key = (record.topic, schema.name)
                    if key not in topics:
                        qos_text = record.metadata.get(QOS_METADATA_KEY, "")
                        topics[key] = writer.add_topic(
                            record.topic,
                            schema.name,
                            qos=parse_qos(qos_text) if qos_text else (),
                            msgdef=schema.data.decode(),
                        )
                    connections[record.id] = topics[key]
                elif isinstance(record, Message) and record.channel_id in connections:
                    connection = connections[record.channel_id]
                    writer.write(connection, record.log_time, record.data)
                    report.messages[connection.topic] += 1
        except torn:
            report.unclosed_files.append(source.name)


def salvage_bag(broken: str | Path, output: str | Path) -> SalvageReport:
    """Rewrite the complete records of ``broken`` (bag directory or ``.mcap``) into ``output``.

    ``output`` must not exist. Raises :class:`BagError` if there is nothing to salvage.
    """
    broken, output = Path(broken), Path(output)
    files = _input_files(broken)
    if output.exists():
        raise BagError(f"output {output} exists already; choose a new directory")
    report = SalvageReport(output=output)
    topics: dict[tuple[str, str], Connection] = {}
    with BagWriter(output) as writer:
        for source in files:
            _copy_stream(source, writer, topics, report)
    if report.total == 0:
        raise BagError(
            f"no complete message in {broken}: the recorder died before its first chunk "
            f"was written; an empty bag was left in {output}"
        )
    return report
