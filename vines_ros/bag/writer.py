"""Writing a bag: :class:`BagWriter` turns already serialized CDR messages into a rosbag2
(version 9) MCAP bag, ``<dir>/<dir name>_0.mcap`` and ``metadata.yaml``.

The MCAP file follows rosbag2's mcap plugin (profile ``ros2``, schemas ``ros2msg`` with the
full message definition, channels ``cdr`` with ``offered_qos_profiles`` and
``topic_type_hash``, a ``rosbag2`` metadata record naming the distribution), written with the
``mcap`` package's writer with every CRC it has: per chunk (``uncompressed_crc``), the data
section (in ``DataEnd``) and the summary (in the footer). Signal safe: every record, chunk
and the close run inside :data:`vines_ros.signals.UNINTERRUPTED`. Docs: docs/recording.md.
"""

from __future__ import annotations

import atexit
import contextlib
import io
import os
import struct
import weakref
from collections import Counter, defaultdict
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING, Any

from vines_ros.bag.errors import BagError
from vines_ros.bag.layout import (
    CUSTOM_DATA_RECORD,
    METADATA_FILE,
    QOS_KEY,
    ROS_DISTRO,
    TYPE_HASH_KEY,
    jazzy_typestore,
)
from vines_ros.bag.msgdefs import DEFINITIONS
from vines_ros.signals import UNINTERRUPTED

if TYPE_CHECKING:
    from rosbags.interfaces import Qos
    from rosbags.typesys.store import Typestore

DEFAULT_CHUNK_BYTES = 64 * 1024
"""Uncompressed MCAP chunk size bound: the most a killed recorder can lose (~350 samples)."""


@dataclass(frozen=True)
class BagTopic:
    """A topic (MCAP channel) of a bag being written: what :meth:`BagWriter.write` takes."""

    channel_id: int
    topic: str
    msgtype: str
    qos: tuple[Qos, ...]
    type_hash: str


def qos_profiles(qos: Sequence[Qos]) -> list[dict[str, Any]]:
    """Offered QoS profiles as rosbag2 (metadata version 9) writes them: policy names."""
    return [
        {
            "history": q.history.name.lower(),
            "depth": int(q.depth),
            "reliability": q.reliability.name.lower(),
            "durability": q.durability.name.lower(),
            "deadline": {"sec": q.deadline.sec, "nsec": q.deadline.nsec},
            "lifespan": {"sec": q.lifespan.sec, "nsec": q.lifespan.nsec},
            "liveliness": q.liveliness.name.lower(),
            "liveliness_lease_duration": {
                "sec": q.liveliness_lease_duration.sec,
                "nsec": q.liveliness_lease_duration.nsec,
            },
            "avoid_ros_namespace_conventions": bool(q.avoid_ros_namespace_conventions),
        }
        for q in qos
    ]


def _yaml_text(value: Any) -> str:
    import yaml

    return yaml.safe_dump(value, sort_keys=False, default_flow_style=False)


_MESSAGE_RECORD = struct.Struct("<BQHIQQ")
"""An MCAP Message record's head: opcode 0x05, record length, channel id, sequence, log time,
publish time; the message bytes follow."""
_MESSAGE_FIELDS = _MESSAGE_RECORD.size - 9  # the record length counts from the channel id


class _ChunkRecords:
    """The chunk being built, in place of the ``mcap`` writer's ``ChunkBuilder`` (the part
    of its interface the writer uses besides ``add_message``, which :class:`BagWriter` never
    calls; the writer still closes, compresses, checksums and indexes the chunk): a
    message record is appended as one precomputed struct head and its bytes, without the
    ``Message`` object and the per-field stream writes of ``ChunkBuilder.add_message``."""

    def __init__(self) -> None:
        from mcap.data_stream import RecordBuilder

        self._definitions = RecordBuilder()
        self.buffer = bytearray()
        self.message_indices: dict[int, Any] = {}
        self.message_start_time = 0
        self.message_end_time = 0
        self.num_messages = 0

    @property
    def count(self) -> int:
        return len(self.buffer)

    def end(self) -> bytes:
        data = bytes(self.buffer)
        self.buffer.clear()
        return data

    def add_channel(self, channel: Any) -> None:
        channel.write(self._definitions)
        self.buffer += self._definitions.end()

    def add_schema(self, schema: Any) -> None:
        schema.write(self._definitions)
        self.buffer += self._definitions.end()

    def add(self, channel_id: int, log_time: int, data: bytes | memoryview) -> None:
        buffer = self.buffer
        index = self.message_indices.get(channel_id)
        if index is None:
            from mcap.records import MessageIndex

            index = self.message_indices[channel_id] = MessageIndex(channel_id, [])
        index.records.append((log_time, len(buffer)))
        buffer += _MESSAGE_RECORD.pack(
            0x05, _MESSAGE_FIELDS + len(data), channel_id, 0, log_time, log_time
        )
        buffer += data
        if self.num_messages == 0:
            self.message_start_time = self.message_end_time = log_time
        elif log_time < self.message_start_time:
            self.message_start_time = log_time
        elif log_time > self.message_end_time:
            self.message_end_time = log_time
        self.num_messages += 1

    def reset(self) -> None:
        self.buffer.clear()
        self.message_indices = {}
        self.message_start_time = self.message_end_time = self.num_messages = 0


class _ChunkStream(io.BufferedWriter):
    """The MCAP file's stream; ``written`` tells that mcap wrote to it (it does when a chunk
    closes), so the writer hands the bytes to the OS right then."""

    written = False

    def write(self, data: Any) -> int:
        self.written = True
        return super().write(data)


class BagWriter:
    """A rosbag2 v9 MCAP bag written from already serialized CDR messages.

    Topics are added with :meth:`add_topic` (message definitions from the Jazzy type store,
    or ``msgdef`` for a type it lacks); :meth:`write` appends raw bytes with their log time.
    The pending chunk is closed once it exceeds ``chunk_bytes`` and on :meth:`flush`, and
    every closed chunk is handed to the OS at once, which bounds what a SIGKILL can lose. Use
    as a context manager or call :meth:`close` in a ``finally``: only ``close`` writes the
    summary, the footer and (atomically, last) ``metadata.yaml``.

    Every record, chunk close and the close itself runs inside ``UNINTERRUPTED``: a SIGINT or
    SIGTERM arriving meanwhile is raised (as ``StopSignal``) only once the record is whole.
    If a write fails half-way (a full disk), the bag is never finished: ``close`` leaves it
    without footer and metadata.yaml, so readers call it incomplete and salvage recovers it.
    """

    def __init__(
        self,
        path: str | Path,
        *,
        chunk_bytes: int = DEFAULT_CHUNK_BYTES,
        compress: bool = True,
        custom_data: Mapping[str, str] | None = None,
    ) -> None:
        from mcap import __version__ as mcap_version
        from mcap.writer import CompressionType, Writer

        if not hasattr(Writer, "_Writer__finalize_chunk"):  # the internals used below
            raise BagError(f"mcap {mcap_version} is not supported (pyproject.toml pins it)")
        if chunk_bytes < 1024:
            raise BagError(f"chunk_bytes must be >= 1024 bytes, got {chunk_bytes}")
        self.path = Path(path)
        self.chunk_bytes = chunk_bytes
        self.file_name = f"{self.path.name}_0.mcap"
        try:
            self.path.mkdir(parents=True)
            self._file = _ChunkStream(io.FileIO(self.path / self.file_name, "xb"))
        except FileExistsError:
            raise BagError(f"cannot create bag {self.path}: it exists already") from None
        except OSError as exc:
            raise BagError(f"cannot create bag {self.path}: {exc.strerror}") from None
        self._mcap = Writer(
            self._file,
            chunk_size=chunk_bytes,
            compression=CompressionType.ZSTD if compress else CompressionType.NONE,
            enable_crcs=True,
            enable_data_crcs=True,
        )
        self._typestore: Typestore | None = None
        self._schemas: dict[str, int] = {}
        self._topics: dict[tuple[str, str], BagTopic] = {}
        self._counts: Counter[int] = Counter()
        self._first_ns: int | None = None
        self._last_ns = 0
        self._failure: BaseException | None = None
        self.custom_data = dict(custom_data or {})
        """metadata.yaml's ``custom_data``; also an MCAP metadata record, written at once (a
        killed writer's file keeps it) and again at the close if it changed."""
        self.closed = False
        # Messages go straight into our chunk builder; mcap's writer closes the chunks and
        # writes every other record. Its statistics are set from our counts before the
        # summary (:meth:`_sync_statistics`).
        self._chunk = _ChunkRecords()
        self._mcap._Writer__chunk_builder = self._chunk  # type: ignore[attr-defined]
        self._finalize_chunk = self._mcap._Writer__finalize_chunk  # type: ignore[attr-defined]
        _OPEN_WRITERS.add(self)
        self._guarded(self._mcap.start, "ros2", f"vines mcap-python/{mcap_version}")
        self._custom_written = dict(self.custom_data)
        if self.custom_data:
            self._guarded(self._mcap.add_metadata, CUSTOM_DATA_RECORD, dict(self.custom_data))
        self._file.flush()

    # A record goes into the chunk being built in memory; when the chunk closes, mcap writes
    # it (and its message index) to the stream, and the bytes go to the OS at once.
    def _guarded(self, call: Callable[..., Any], *args: Any) -> Any:
        if self.closed or self._failure is not None:
            raise BagError(f"bag {self.path} is closed")
        try:
            result = call(*args)
            if self._file.written:
                self._file.flush()
                self._file.written = False
        except BaseException as exc:
            self._failure = exc
            raise
        return result

    def add_topic(
        self,
        topic: str,
        msgtype: str,
        qos: Sequence[Qos] = (),
        msgdef: str | None = None,
        *,
        type_hash: str | None = None,
    ) -> BagTopic:
        """Register ``topic`` with ROS type ``msgtype`` (``pkg/msg/Name``) and offered QoS.

        The same topic and type again returns the first registration; a topic may carry
        several types (one channel each), as MCAP allows. ``msgdef`` (the ``ros2msg`` text
        with its dependencies) is needed only for a type the Jazzy type store lacks."""
        key = (topic, msgtype)
        if key in self._topics:
            return self._topics[key]
        if msgtype in DEFINITIONS and msgdef is None:  # the vines types: no type store
            msgdef, known_hash = DEFINITIONS[msgtype]
            type_hash = known_hash if type_hash is None else type_hash
        elif msgdef is None or type_hash is None:
            store = self._store()
            known = msgtype in store.fielddefs
            if msgdef is None and not known:
                raise BagError(f"message type {msgtype!r} of {topic} has no known definition")
            if type_hash is None:
                type_hash = store.hash_rihs01(msgtype) if known else ""
            if msgdef is None:
                msgdef = store.generate_msgdef(msgtype, ros_version=2)[0]
        with UNINTERRUPTED:
            schema_id = self._schemas.get(msgtype)
            if schema_id is None:
                encoding = "ros2idl" if msgdef.startswith("=" * 80 + "\nIDL: ") else "ros2msg"
                schema_id = self._guarded(
                    self._mcap.register_schema, msgtype, encoding, msgdef.encode()
                )
                self._schemas[msgtype] = schema_id
            metadata = {QOS_KEY: _yaml_text(qos_profiles(qos)).strip(), TYPE_HASH_KEY: type_hash}
            channel_id = self._guarded(
                self._mcap.register_channel, topic, "cdr", schema_id, metadata
            )
            self._topics[key] = BagTopic(channel_id, topic, msgtype, tuple(qos), type_hash)
        return self._topics[key]

    def _store(self) -> Typestore:
        if self._typestore is None:
            self._typestore = jazzy_typestore()
        return self._typestore

    def write(self, connection: BagTopic, log_time_ns: int, data: bytes | memoryview) -> None:
        """Append one serialized message; closes the chunk once it exceeds ``chunk_bytes``."""
        if not 0 <= log_time_ns < 2**63:
            raise BagError(
                f"log time {log_time_ns} ns of a {connection.topic} message lies outside "
                "[0, 2**63) ns"
            )
        if self.closed or self._failure is not None:
            raise BagError(f"bag {self.path} is closed")
        channel_id = connection.channel_id
        with UNINTERRUPTED:  # the record is appended whole, and counted, or not at all
            chunk = self._chunk
            chunk.add(channel_id, log_time_ns, data)
            if len(chunk.buffer) > self.chunk_bytes:
                self._guarded(self._finalize_chunk)
            self._counts[channel_id] += 1
            if self._first_ns is None or log_time_ns < self._first_ns:
                self._first_ns = log_time_ns
            if log_time_ns > self._last_ns:
                self._last_ns = log_time_ns

    def _sync_statistics(self) -> None:
        """The summary's Statistics record from our counts (messages bypass mcap's
        ``add_message``, which would have kept them)."""
        statistics = self._mcap._Writer__statistics  # type: ignore[attr-defined]
        statistics.message_count = sum(self._counts.values())
        statistics.channel_message_counts = defaultdict(int, self._counts)
        statistics.message_start_time = self._first_ns or 0
        statistics.message_end_time = self._last_ns

    def flush(self) -> None:
        """Close the pending chunk (if it holds any message) and hand it to the OS."""
        if not self.closed and self._failure is None:
            with UNINTERRUPTED:
                self._guarded(self._mcap.flush)

    def message_counts(self) -> dict[str, int]:
        """Messages written so far, per topic."""
        counts: Counter[str] = Counter()
        for topic in self._topics.values():
            counts[topic.topic] += self._counts[topic.channel_id]
        return dict(counts)

    def close(self) -> None:
        """Write the last chunk, the summary and footer, then ``metadata.yaml`` (atomically).

        Idempotent. After a failed write only the file is closed (no footer: salvage it)."""
        if self.closed:
            return
        _OPEN_WRITERS.discard(self)
        with UNINTERRUPTED:
            try:
                if self._failure is None:
                    self._guarded(self._mcap.add_metadata, "rosbag2", {"ROS_DISTRO": ROS_DISTRO})
                    if self.custom_data != self._custom_written:
                        record = dict(self.custom_data)
                        self._guarded(self._mcap.add_metadata, CUSTOM_DATA_RECORD, record)
                    self._sync_statistics()
                    self._guarded(self._mcap.finish)
                    self._file.flush()
                    os.fsync(self._file.fileno())
            except OSError as exc:
                self._failure = exc
            finally:
                self.closed = True
                try:
                    self._file.close()
                except OSError as exc:
                    self._failure = self._failure or exc
            if self._failure is None:
                try:
                    self._write_metadata()
                except OSError as exc:
                    self._failure = exc
        if isinstance(self._failure, OSError):
            raise BagError(f"cannot finish bag {self.path}: {self._failure.strerror}")

    def _write_metadata(self) -> None:
        start = self._first_ns or 0
        duration = self._last_ns - start if self._first_ns is not None else 0
        total = sum(self._counts.values())
        info = {
            "version": 9,
            "storage_identifier": "mcap",
            "duration": {"nanoseconds": duration},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": total,
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": t.topic,
                        "type": t.msgtype,
                        "serialization_format": "cdr",
                        "offered_qos_profiles": qos_profiles(t.qos),
                        "type_description_hash": t.type_hash,
                    },
                    "message_count": self._counts[t.channel_id],
                }
                for t in self._topics.values()
            ],
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [self.file_name],
            "files": [
                {
                    "path": self.file_name,
                    "starting_time": {"nanoseconds_since_epoch": start},
                    "duration": {"nanoseconds": duration},
                    "message_count": total,
                }
            ],
            "custom_data": dict(self.custom_data) or None,
            "ros_distro": ROS_DISTRO,
        }
        target = self.path / METADATA_FILE
        temporary = target.with_name(METADATA_FILE + ".tmp")
        with temporary.open("w", encoding="utf-8") as stream:
            stream.write(_yaml_text({"rosbag2_bagfile_information": info}))
            stream.flush()
            os.fsync(stream.fileno())
        temporary.replace(target)

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


_OPEN_WRITERS: weakref.WeakSet[BagWriter] = weakref.WeakSet()


@atexit.register
def _close_open_writers() -> None:
    """At interpreter exit, close the bags nobody closed (a stop signal that came while a
    recording node was being built leaves no node to close them)."""
    for writer in list(_OPEN_WRITERS):
        with contextlib.suppress(BagError):
            writer.close()
