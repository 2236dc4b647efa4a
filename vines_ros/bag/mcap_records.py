"""The MCAP record format (https://mcap.dev/spec), as far as reading a bag checks it: the
opcodes, bounds-checked record fields, chunk decompression, schema and channel records, and
the records inside one chunk.

A file is the magic, then records of (opcode u8, length u64, body); little-endian integers,
strings as u32 length + UTF-8, maps as u32 byte length + entries. The data section ends with
DataEnd (the data CRC), the summary section with the Footer (the summary CRC), then the
magic again. Damage found here is a :class:`DamageError`; :mod:`vines_ros.bag.scan` turns
it into a one-line problem.
"""

from __future__ import annotations

import struct
from collections.abc import Mapping
from typing import Any, NamedTuple

MCAP_MAGIC = b"\x89MCAP0\r\n"

HEADER = 0x01
FOOTER = 0x02
SCHEMA = 0x03
CHANNEL = 0x04
MESSAGE = 0x05
CHUNK = 0x06
MESSAGE_INDEX = 0x07
CHUNK_INDEX = 0x08
ATTACHMENT = 0x09
ATTACHMENT_INDEX = 0x0A
STATISTICS = 0x0B
METADATA = 0x0C
METADATA_INDEX = 0x0D
SUMMARY_OFFSET = 0x0E
DATA_END = 0x0F
OPCODES = {
    HEADER: "header",
    FOOTER: "footer",
    SCHEMA: "schema",
    CHANNEL: "channel",
    MESSAGE: "message",
    CHUNK: "chunk",
    MESSAGE_INDEX: "message index",
    CHUNK_INDEX: "chunk index",
    ATTACHMENT: "attachment",
    ATTACHMENT_INDEX: "attachment index",
    STATISTICS: "statistics",
    METADATA: "metadata",
    METADATA_INDEX: "metadata index",
    SUMMARY_OFFSET: "summary offset",
    DATA_END: "data end",
}
"""Record names by opcode (0x80 and above are private records)."""
DATA_RECORDS = {SCHEMA, CHANNEL, MESSAGE, CHUNK, MESSAGE_INDEX, ATTACHMENT, METADATA}
SUMMARY_RECORDS = {
    SCHEMA,
    CHANNEL,
    CHUNK_INDEX,
    ATTACHMENT_INDEX,
    STATISTICS,
    METADATA_INDEX,
    SUMMARY_OFFSET,
}
RECORD_HEAD = 9  # opcode and length
RECORD_HEAD_STRUCT = struct.Struct("<BQ")
MESSAGE_HEAD = struct.Struct("<HIQQ")  # channel id, sequence, log time, publish time
DATA_END_LENGTH = RECORD_HEAD + 4
MAX_CHUNK_BYTES = 1 << 30
"""Uncompressed chunk size above which a chunk header is taken for damaged."""


class McapSchema(NamedTuple):
    id: int
    name: str
    encoding: str
    data: bytes


class McapChannel(NamedTuple):
    """A channel (one topic with one type) and its schema's type name."""

    id: int
    topic: str
    msgtype: str
    message_encoding: str
    metadata: dict[str, str]
    schema: McapSchema | None


class DamageError(Exception):
    """A record that does not decode: ``offset`` in the file, ``text`` what is wrong."""

    def __init__(self, offset: int, text: str) -> None:
        super().__init__(text)
        self.offset = offset
        self.text = text


class RecordFields:
    """Little-endian MCAP fields of one record body ``buffer[pos:end]``, bounds-checked."""

    def __init__(self, buffer: Any, pos: int, end: int, what: str, base: int = 0) -> None:
        self.buffer, self.pos, self.end, self.what, self.base = buffer, pos, end, what, base

    def take(self, size: int) -> int:
        """The offset of the next ``size`` bytes of the body; moves past them."""
        start = self.pos
        if size < 0 or start + size > self.end:
            raise DamageError(self.base + start, f"{self.what} is cut short")
        self.pos = start + size
        return start

    def unpack(self, fmt: str) -> tuple[Any, ...]:
        return struct.unpack_from("<" + fmt, self.buffer, self.take(struct.calcsize("<" + fmt)))

    def u16(self) -> int:
        return self.unpack("H")[0]

    def u32(self) -> int:
        return self.unpack("I")[0]

    def u64(self) -> int:
        return self.unpack("Q")[0]

    def raw(self, size: int) -> bytes:
        start = self.take(size)
        return bytes(self.buffer[start : start + size])

    def string(self) -> str:
        size = self.u32()
        offset = self.base + self.pos
        try:
            return self.raw(size).decode("utf-8")
        except UnicodeDecodeError:
            raise DamageError(offset, f"{self.what} has a string that is not UTF-8") from None

    def string_map(self) -> dict[str, str]:
        size = self.u32()
        inner = RecordFields(self.buffer, self.take(size), self.pos, self.what, self.base)
        entries = {}
        while inner.pos < inner.end:
            key = inner.string()
            entries[key] = inner.string()
        return entries


def decompress_chunk(compression: str, data: bytes, size: int, offset: int) -> bytes:
    """A chunk's records, checked to be exactly ``size`` bytes (never more are produced)."""
    if size > MAX_CHUNK_BYTES:
        raise DamageError(offset, f"its header claims {size} uncompressed bytes")
    try:
        if compression == "":
            raw = data
        elif compression == "zstd":
            import zstandard

            frame_size = zstandard.frame_content_size(data)
            if frame_size not in (-1, size):
                raise DamageError(
                    offset, f"its zstd frame holds {frame_size} bytes, its header says {size}"
                )
            raw = zstandard.ZstdDecompressor().decompress(data, max_output_size=size)
        elif compression == "lz4":
            import lz4.frame

            raw = lz4.frame.LZ4FrameDecompressor().decompress(data, max_length=size + 1)
        else:
            raise DamageError(offset, f"its compression {compression!r} is unknown")
    except DamageError:
        raise
    except Exception as exc:  # zstandard.ZstdError, lz4's RuntimeError: the stream is damaged
        raise DamageError(offset, f"its data does not decompress ({compression}: {exc})") from None
    if len(raw) != size:
        raise DamageError(
            offset, f"its data decompresses to {len(raw)} bytes, its header says {size}"
        )
    return raw


def read_schema(fields: RecordFields) -> McapSchema:
    schema_id, name, encoding = fields.u16(), fields.string(), fields.string()
    return McapSchema(schema_id, name, encoding, fields.raw(fields.u32()))


def read_channel(fields: RecordFields, schemas: Mapping[int, McapSchema], pos: int) -> McapChannel:
    channel_id, schema_id = fields.unpack("HH")
    topic, encoding, metadata = fields.string(), fields.string(), fields.string_map()
    schema = schemas.get(schema_id)
    if schema_id != 0 and schema is None:
        raise DamageError(pos, f"channel {topic} refers to the unknown schema {schema_id}")
    msgtype = schema.name if schema is not None else ""
    return McapChannel(channel_id, topic, msgtype, encoding, metadata, schema)


class ChunkRecords:
    """The records of one decompressed chunk, kept apart until the chunk is found intact:
    its schema and channel definitions, its messages and their (log time, offset) pairs.

    ``schemas`` and ``channels`` are the file's definitions so far; a definition of the
    chunk is noted in ``defined`` with the table it belongs in, not added to it."""

    def __init__(self, schemas: dict[int, McapSchema], channels: dict[int, McapChannel]) -> None:
        self.schemas = dict(schemas)  # the file's definitions so far, and the chunk's
        self.channels = dict(channels)
        self.defined: list[tuple[dict[int, Any], McapSchema | McapChannel]] = []
        self.messages: list[tuple[McapChannel, int, bytes]] = []
        self.offsets: dict[int, list[tuple[int, int]]] = {}
        self._file_schemas, self._file_channels = schemas, channels

    def read(self, raw: bytes, where: str, pos: int) -> None:
        """Every record of ``raw``; messages (the bulk) on a fast path."""
        start, end = 0, len(raw)
        channels, messages, offsets = self.channels, self.messages, self.offsets
        while start < end:
            if start + RECORD_HEAD > end:
                raise DamageError(pos, "a record is cut short")
            opcode, length = RECORD_HEAD_STRUCT.unpack_from(raw, start)
            body, stop = start + RECORD_HEAD, start + RECORD_HEAD + length
            if stop > end:
                raise DamageError(pos, "a record is cut short")
            if opcode == MESSAGE and length >= MESSAGE_HEAD.size:
                channel_id, _, log_time, _ = MESSAGE_HEAD.unpack_from(raw, body)
                channel = channels.get(channel_id)
                if channel is None:
                    raise DamageError(pos, f"a message refers to the unknown channel {channel_id}")
                messages.append((channel, log_time, raw[body + MESSAGE_HEAD.size : stop]))
                offsets.setdefault(channel_id, []).append((log_time, start))
            elif opcode == SCHEMA:
                schema = read_schema(RecordFields(raw, body, stop, f"a schema in {where}", pos))
                self.schemas[schema.id] = schema
                self.defined.append((self._file_schemas, schema))
            elif opcode == CHANNEL:
                fields = RecordFields(raw, body, stop, f"a channel in {where}", pos)
                channel = read_channel(fields, self.schemas, pos)
                self.channels[channel.id] = channel
                self.defined.append((self._file_channels, channel))
            elif opcode == MESSAGE:
                raise DamageError(pos, "a message record is cut short")
            else:
                raise DamageError(pos, f"it holds a {OPCODES.get(opcode, 'unknown')} record")
            start = stop
