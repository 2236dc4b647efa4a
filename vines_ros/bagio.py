"""Bag I/O: write serialized messages to a rosbag2 MCAP bag, open bags, decode vines topics.

Bags are rosbag2 version 9 with MCAP storage, written by rosbags' ``Writer`` from the raw CDR
bytes received over DDS (no re-encoding), and readable by rosbags ``AnyReader``, by
mcap + mcap-ros2-support, Foxglove and ``ros2 bag``.

Crash safety (docs/recording.md): rosbags writes ``metadata.yaml`` and the MCAP footer only
in ``close()``. :class:`BagWriter` closes an MCAP chunk every ``chunk_bytes`` and on
:meth:`BagWriter.flush`, and hands each closed chunk to the OS, so a killed writer loses at
most the pending chunk; ``vines bag salvage`` (``salvage.py``) recovers the rest.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING, Any

import numpy as np

from vines_msgs_py import topics
from vines_msgs_py.errors import VinesError
from vines_msgs_py.excitation import ExcitationSegment
from vines_msgs_py.params import RigParameters

if TYPE_CHECKING:
    from rosbags.highlevel import AnyReader
    from rosbags.interfaces import Connection, Qos
    from rosbags.typesys.store import Typestore

    from vines_decay_analyzer.extraction import DecayData

DEFAULT_CHUNK_BYTES = 64 * 1024
"""Uncompressed MCAP chunk size bound: the most a killed recorder can lose (~400 samples)."""

MCAP_MAGIC = b"\x89MCAP0\r\n"
SALVAGE_HINT = "recover its complete records with `vines bag salvage {path} OUTDIR`"


class BagError(VinesError):
    """The path is not a readable vines bag (the message says why)."""


class BrokenBagError(BagError):
    """The bag's writer did not close it (killed: no footer or no metadata.yaml), or a record
    inside it is damaged."""


def _damaged_storage_errors() -> tuple[type[BaseException], ...]:
    """What rosbags' MCAP reader raises on damaged records (bad lengths, corrupt chunks)."""
    import struct

    from rosbags.highlevel import AnyReaderError

    errors: list[type[BaseException]] = [AnyReaderError, struct.error, EOFError]
    try:
        from backports.zstd import ZstdError

        errors.append(ZstdError)
    except ImportError:  # rosbags on Python >= 3.14 uses compression.zstd
        pass
    return tuple(errors)


def _damaged(path: str | Path, exc: BaseException) -> BrokenBagError:
    return BrokenBagError(
        f"bag {path} is damaged ({type(exc).__name__}: {exc}); "
        f"`vines bag salvage {path} OUTDIR` recovers the complete records before the damage"
    )


def jazzy_typestore() -> Typestore:
    """rosbags' type store with every ROS 2 Jazzy common_interfaces message definition."""
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


class BagWriter:
    """A rosbag2 v9 MCAP bag written from already serialized CDR messages.

    Topics are added with :meth:`add_topic` (message definitions from the Jazzy type store,
    or ``msgdef`` for a type it lacks); :meth:`write` appends raw bytes. The pending chunk is
    closed whenever it exceeds ``chunk_bytes`` and on :meth:`flush`, and every closed chunk is
    flushed to the OS, which bounds what a SIGKILL can lose. Use as a context manager or call
    :meth:`close` in a ``finally``: only ``close`` writes the footer and ``metadata.yaml``.
    """

    def __init__(
        self, path: str | Path, *, chunk_bytes: int = DEFAULT_CHUNK_BYTES, compress: bool = True
    ) -> None:
        from rosbags.rosbag2 import (
            CompressionFormat,
            CompressionMode,
            StoragePlugin,
            Writer,
            WriterError,
        )

        if chunk_bytes < 1024:
            raise BagError(f"chunk_bytes must be >= 1024 bytes, got {chunk_bytes}")
        self.path = Path(path)
        self.chunk_bytes = chunk_bytes
        self._typestore = jazzy_typestore()
        self._writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        if compress:
            self._writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        try:
            self._writer.open()
        except WriterError as exc:
            raise BagError(f"cannot create bag {self.path}: {exc}") from None
        self._storage = self._writer.storage  # rosbags' McapWriter (rosbags pinned in pyproject)
        self.closed = False

    def add_topic(
        self, topic: str, msgtype: str, qos: Sequence[Qos] = (), msgdef: str | None = None
    ) -> Connection:
        """Register ``topic`` with ROS type ``msgtype`` (``pkg/msg/Name``) and offered QoS."""
        if msgdef is not None and msgtype not in self._typestore.fielddefs:
            from rosbags.typesys import get_types_from_msg

            self._typestore.register(get_types_from_msg(msgdef, msgtype))
        if msgtype not in self._typestore.fielddefs:
            raise BagError(f"message type {msgtype!r} of {topic} has no known definition")
        return self._writer.add_connection(
            topic, msgtype, typestore=self._typestore, offered_qos_profiles=list(qos)
        )

    def write(self, connection: Connection, log_time_ns: int, data: bytes | memoryview) -> None:
        """Append one serialized message; closes the chunk once it exceeds ``chunk_bytes``."""
        self._writer.write(connection, log_time_ns, data)
        if self._storage.chunk.bio.tell() >= self.chunk_bytes:
            self._close_chunk()

    def flush(self) -> None:
        """Close the pending chunk (if it holds any message) and hand it to the OS."""
        if self._storage.chunk.msgs:
            self._close_chunk()

    def _close_chunk(self) -> None:
        self._storage.close_chunk()
        self._storage.bio.flush()

    def message_counts(self) -> dict[str, int]:
        """Messages written so far, per topic."""
        return {c.topic: self._writer.counts[c.id] for c in self._writer.connections}

    def close(self) -> None:
        """Write the last chunk, the MCAP summary and footer, and ``metadata.yaml``."""
        if not self.closed:
            self.closed = True
            self._writer.close()

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


def mcap_files(bag_dir: Path) -> list[Path]:
    """The ``.mcap`` storage files of a bag directory, sorted by name."""
    return sorted(p for p in bag_dir.glob("*.mcap") if p.is_file())


def is_complete_mcap(path: Path) -> bool:
    """Whether an MCAP file ends with its footer magic (its writer closed it)."""
    size = path.stat().st_size
    if size < 2 * len(MCAP_MAGIC):
        return False
    with path.open("rb") as stream:
        stream.seek(size - len(MCAP_MAGIC))
        return stream.read() == MCAP_MAGIC


def _check_mcap_file(path: Path, shown: Path) -> None:
    with path.open("rb") as stream:
        if stream.read(len(MCAP_MAGIC)) != MCAP_MAGIC:
            raise BagError(f"{path} is not an MCAP file (no MCAP magic at its start)")
    if not is_complete_mcap(path):
        raise BrokenBagError(
            f"bag {shown} is incomplete: {path.name} has no MCAP footer (the recorder was "
            f"killed before closing it); {SALVAGE_HINT.format(path=shown)}"
        )


def bag_storage_path(path: str | Path) -> Path:
    """The path to hand to AnyReader for a bag directory or a bare ``.mcap`` file.

    Raises :class:`BagError` naming the problem for a missing path or a non-bag, and
    :class:`BrokenBagError` (with the salvage command) for a bag whose writer was killed.
    """
    path = Path(path)
    if not path.exists():
        raise BagError(f"no such bag: {path}")
    if path.is_file() and path.name == "metadata.yaml":
        path = path.parent
    if path.is_dir():
        storage = mcap_files(path)
        if not storage:
            raise BagError(f"{path} is not a rosbag2 MCAP bag: it holds no .mcap file")
        for file in storage:
            _check_mcap_file(file, path)
        if not (path / "metadata.yaml").is_file():
            raise BrokenBagError(
                f"bag {path} has no metadata.yaml (the recorder was killed before closing "
                f"it); {SALVAGE_HINT.format(path=path)}"
            )
        return path
    _check_mcap_file(path, path)
    return path


def open_bag(path: str | Path) -> AnyReader:
    """An opened rosbags ``AnyReader`` on a bag directory or bare ``.mcap`` (close it after)."""
    from rosbags.highlevel import AnyReader, AnyReaderError

    storage = bag_storage_path(path)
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
    """Every message of the bag (or of ``topic_names``) in log-time order, undecoded."""
    reader = open_bag(path)
    try:
        connections = [
            c for c in reader.connections if topic_names is None or c.topic in topic_names
        ]
        try:
            for connection, log_time, data in reader.messages(connections=connections):
                yield RawMessage(connection.topic, connection.msgtype, log_time, bytes(data))
        except _damaged_storage_errors() as exc:
            raise _damaged(path, exc) from None
    finally:
        reader.close()


# --- vines messages -> DecayData (shared by replay and the live analyzer) ------------
STAMP_RESOLUTION = 1e-9
"""Header stamps carry integer nanoseconds [s]."""


class NotAVinesRunError(BagError):
    """The bag lacks what a backbone analysis needs (description, state, release)."""


class RunAssembler:
    """Collects decoded vines messages and builds the :class:`DecayData` of the run.

    Feed it messages as decoded by ``vines_msgs_py.topics`` (rclpy or rosbags objects):
    the description, state samples, and plant events (``impact`` and ``excitation``).
    The base displacement e at the samples is evaluated from the applied excitation
    segments (exact float64 fields of the ``excitation`` events), the release instant is
    the start of the zero-amplitude segment that ends the forcing, and G is the last
    forcing amplitude over eps b (3).
    """

    def __init__(self) -> None:
        self.description: dict[str, Any] | None = None
        self.samples: list[topics.JointSample] = []
        self.impacts: list[dict[str, float]] = []
        self.segments: list[ExcitationSegment] = []

    def add(self, topic: str, msg: Any) -> None:
        """Decode and keep ``msg`` if it matters for the analysis; :class:`BagError` if it does
        not follow docs/interfaces.md."""
        try:
            self._add(topic, msg)
        except (ValueError, KeyError, IndexError) as exc:  # a decode_* check failed
            raise BagError(f"a {topic} message does not follow docs/interfaces.md: {exc}") from None

    def _add(self, topic: str, msg: Any) -> None:
        if topic == topics.DESCRIPTION.name:
            self.description = topics.decode_description(msg)
        elif topic == topics.STATE.name:
            self.samples.append(topics.decode_state(msg))
        elif topic == topics.PLANT_EVENTS.name:
            record = topics.decode_record(msg)
            if record.kind == "impact":
                self.impacts.append(record.fields)
            elif record.kind == "excitation":
                fields = record.fields
                self.segments.append(
                    ExcitationSegment(*(fields[f"segment.{n}"] for n in topics.SEGMENT_FIELDS))
                )

    def rig(self) -> RigParameters:
        if self.description is None or "rig" not in self.description:
            raise NotAVinesRunError(
                "no rig description (/vines/rig/description): not a vines recording"
            )
        return RigParameters.from_mapping(self.description["rig"])

    def _segments(self) -> list[ExcitationSegment]:
        return sorted(self.segments, key=lambda seg: seg.t_start)

    def _release_and_amplitude(self) -> tuple[float | None, float | None]:
        """(release instant, forcing amplitude before it); (None, None) without forcing."""
        segments = self._segments()
        forced = [i for i, seg in enumerate(segments) if seg.amplitude != 0.0]
        if not forced:
            return None, None
        last = forced[-1]
        if last == len(segments) - 1:
            raise NotAVinesRunError(
                "no release: the excitation is still on at the end of the recording "
                f"(last segment from t = {segments[last].t_start:.6g} s)"
            )
        return segments[last + 1].t_start, segments[last].amplitude

    def base_displacement(self, t: np.ndarray) -> np.ndarray:
        """e [m] at the sample times ``t`` from the applied excitation segments (0 before)."""
        segments = self._segments()
        starts = np.array([seg.t_start for seg in segments])
        # A sample at a control instant t_n is taken before the segment from t_n applies
        # (docs/architecture.md); stamps are rounded to 1 ns.
        which = np.searchsorted(starts, np.asarray(t) - STAMP_RESOLUTION, side="right") - 1
        return np.array(
            [segments[i].value(ti) if i >= 0 else 0.0 for i, ti in zip(which, t, strict=True)]
        )

    def decay_data(self) -> DecayData:
        """The run as :class:`~vines_decay_analyzer.extraction.DecayData`."""
        from vines_decay_analyzer.extraction import DecayData, Impacts

        rig = self.rig()
        if len(self.samples) < 3:
            raise NotAVinesRunError(
                f"only {len(self.samples)} state samples (/vines/plant/state): nothing to analyse"
            )
        samples = sorted(self.samples, key=lambda s: s.t)
        t = np.array([s.t for s in samples])
        release, amplitude = self._release_and_amplitude()
        impacts = sorted(self.impacts, key=lambda f: f["t"])
        return DecayData(
            rig=rig,
            t=t,
            q1=np.array([s.q1 for s in samples]),
            q1_dot=np.array([s.q1_dot for s in samples]),
            q2=np.array([s.q2 for s in samples]),
            q2_dot=np.array([s.q2_dot for s in samples]),
            e=self.base_displacement(t),
            impacts=Impacts(
                t=[f["t"] for f in impacts],
                wall=[f["wall"] for f in impacts],
                rel_vel_before=[f["rel_vel_before"] for f in impacts],
                rel_vel_after=[f["rel_vel_after"] for f in impacts],
            ),
            release_time=release,
            G=None if amplitude is None else float(rig.G_from_E(abs(amplitude))),
        )


ANALYSED_TOPICS = (topics.DESCRIPTION.name, topics.STATE.name, topics.PLANT_EVENTS.name)


def read_run(path: str | Path) -> RunAssembler:
    """Decode the analysed topics of a bag; :class:`NotAVinesRunError` if it has none."""
    reader = open_bag(path)
    try:
        connections = [c for c in reader.connections if c.topic in ANALYSED_TOPICS]
        if not connections:
            found = sorted({c.topic for c in reader.connections}) or ["none"]
            raise NotAVinesRunError(
                f"bag {path} has none of the vines topics {', '.join(ANALYSED_TOPICS)} "
                f"(topics found: {', '.join(found)})"
            )
        run = RunAssembler()
        try:
            for connection, _, data in reader.messages(connections=connections):
                run.add(connection.topic, reader.deserialize(data, connection.msgtype))
        except _damaged_storage_errors() as exc:
            raise _damaged(path, exc) from None
        except BagError as exc:
            raise BagError(f"bag {path}: {exc}") from None
        return run
    finally:
        reader.close()
