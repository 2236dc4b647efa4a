"""Every vines topic: name, message type, QoS, field layout, encode and decode.

This is the only module that indexes message arrays. Types are standard common_interfaces
messages (no build step); SI units everywhere (REP-103). Times that matter travel as
float64 seconds inside the payload; a header stamp (integer ns) only where a tool expects
one, and then control instants are recovered exactly with :func:`snap_to_grid`.

Message classes are imported lazily, so the decode functions also work on the message
objects of a bag reader (rosbags) without importing rclpy: they only read attributes.
See docs/interfaces.md for the contract in prose.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib
import json
import struct
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any, NamedTuple

from vines_msgs_py import cdr
from vines_msgs_py.excitation import DRIVE_STATES

JOINT_NAMES = ("primary", "particle")
SHAKER = "shaker"
NS_PER_S = 1_000_000_000


@functools.cache
def message_class(type_name: str) -> type:
    """The rclpy message class of ``"pkg/msg/Name"`` (imported on first use, then cached)."""
    package, _, message = type_name.split("/")
    return getattr(importlib.import_module(f"{package}.msg"), message)


@dataclass(frozen=True)
class Topic:
    """A topic's name, its ROS type name and its QoS (reliable unless stated)."""

    name: str
    type_name: str  # e.g. "sensor_msgs/msg/JointState"
    depth: int
    transient_local: bool = False

    def msg_class(self) -> type:
        return message_class(self.type_name)


SAMPLES = Topic("/vines/plant/samples", "std_msgs/msg/Float64MultiArray", depth=1000)
"""Every output sample at ``output.sample_rate`` (for recording and analysis), the samples of
one control interval per message (:func:`encode_samples`): the measured values when the
scene has a measurement chain (``sensors:``, docs/sensors.md)."""
TRUE_SAMPLES = Topic("/vines/plant/true_samples", "std_msgs/msg/Float64MultiArray", depth=1000)
"""The plant's exact state at the times of the SAMPLES (same layout and run id), published
only when the scene has a measurement chain (else SAMPLES are exact)."""
MEASUREMENT = Topic("/vines/plant/measurement", "sensor_msgs/msg/JointState", depth=100)
"""The state at every control instant t_n: the controller's input and the lock-step token."""
COMMAND = Topic("/vines/excitation/command", "std_msgs/msg/Float64MultiArray", depth=100)
"""Excitation segments; in lock-step exactly one message answers each measurement."""
PLANT_EVENTS = Topic("/vines/plant/events", "std_msgs/msg/Float64MultiArray", depth=1000)
PLL_EVENTS = Topic("/vines/pll/events", "std_msgs/msg/Float64MultiArray", depth=1000)
PLL_LOOP = Topic("/vines/pll/loop", "std_msgs/msg/Float64MultiArray", depth=1000)
"""The PLL's state at every control step (numeric, for plots and the analyzer)."""
PLL_STATUS = Topic("/vines/pll/status", "diagnostic_msgs/msg/DiagnosticArray", depth=10)
DESCRIPTION = Topic("/vines/rig/description", "std_msgs/msg/String", depth=1, transient_local=True)
CLOCK = Topic("/clock", "rosgraph_msgs/msg/Clock", depth=100)
BACKBONE = Topic("/vines/analyzer/backbone", "std_msgs/msg/String", depth=1, transient_local=True)
"""The analyzer's live result: ``BackboneReport.to_json()`` (or ``{"error": ...}``) as JSON,
plus the key ``run_id``."""

ALL_TOPICS = (
    SAMPLES,
    TRUE_SAMPLES,
    MEASUREMENT,
    COMMAND,
    PLANT_EVENTS,
    PLL_EVENTS,
    PLL_LOOP,
    PLL_STATUS,
    DESCRIPTION,
    CLOCK,
)
"""What a recorder subscribes to (``/clock`` only carries data in sim time)."""

END_EVENT = "end"
"""Last event of a publishing node: its fields are ``published.<topic>`` message counts."""

RUN_LABEL_PREFIX = "run="
"""Float64MultiArray messages carry the run id as the label of their first (unit) dimension."""
HEADER_TYPES = ("sensor_msgs/msg/JointState", "diagnostic_msgs/msg/DiagnosticArray")
"""Messages with a std_msgs/Header: the run id travels as ``header.frame_id``."""
ARRAY_TYPE = "std_msgs/msg/Float64MultiArray"


# --- time ---------------------------------------------------------------------------
def stamp_fields(t: float) -> tuple[int, int]:
    """float64 seconds -> (sec, nanosec) of a builtin Time, rounded to the nearest ns."""
    total_ns = round(t * NS_PER_S)
    return total_ns // NS_PER_S, total_ns % NS_PER_S


def stamp_seconds(stamp: Any) -> float:
    """A builtin Time (``sec``, ``nanosec``) -> float seconds (ns resolution)."""
    return stamp.sec + stamp.nanosec * 1e-9


def stamp_nanoseconds(stamp: Any) -> int:
    return stamp.sec * NS_PER_S + stamp.nanosec


def snap_to_grid(stamp: Any, t0: float, period: float) -> tuple[int, float]:
    """(n, t_n) of the grid instant ``t_n = t0 + n * period`` this ns stamp stands for.

    ``t_n`` is computed with exactly the closed-loop contract's expression, so both sides
    of a topic agree on it bit for bit. Raises ValueError if the stamp is more than 1 ns
    off the grid (then it was not produced on this grid).
    """
    n = round((stamp_nanoseconds(stamp) * 1e-9 - t0) / period)
    t_n = t0 + n * period
    if abs(stamp_nanoseconds(stamp) - round(t_n * NS_PER_S)) > 1:
        raise ValueError(
            f"stamp {stamp_seconds(stamp):.9f} s is not on the grid t0={t0} + n*{period}"
        )
    return n, t_n


def _set_stamp(header: Any, t: float) -> None:
    header.stamp.sec, header.stamp.nanosec = stamp_fields(t)


# --- plant state: sensor_msgs/JointState ------------------------------------------
class JointSample(NamedTuple):
    """One state sample in SI: time [s] (ns resolution), positions [m], velocities [m/s],
    and the force k e + c e' the base applies to the primary [N]."""

    t: float
    q1: float
    q1_dot: float
    q2: float
    q2_dot: float
    base_force: float


def encode_state(sample: JointSample, msg: Any = None) -> Any:
    """JointState: names [primary, particle], position [q1, q2], velocity [q1', q2'],
    effort [k e + c e', 0]; stamp = sample time. All three arrays have length 2 (rclpy pads
    after an empty float64[] and rosbags then rejects the message)."""
    msg = msg if msg is not None else MEASUREMENT.msg_class()()
    _set_stamp(msg.header, sample.t)
    msg.name = list(JOINT_NAMES)
    msg.position = [float(sample.q1), float(sample.q2)]
    msg.velocity = [float(sample.q1_dot), float(sample.q2_dot)]
    msg.effort = [float(sample.base_force), 0.0]
    return msg


def decode_state(msg: Any) -> JointSample:
    if list(msg.name) != list(JOINT_NAMES):
        raise ValueError(f"state message must name joints {JOINT_NAMES}, got {list(msg.name)}")
    return JointSample(
        t=stamp_seconds(msg.header.stamp),
        q1=float(msg.position[0]),
        q1_dot=float(msg.velocity[0]),
        q2=float(msg.position[1]),
        q2_dot=float(msg.velocity[1]),
        base_force=float(msg.effort[0]),
    )


# --- output samples: std_msgs/Float64MultiArray, k x 6 -----------------------------
SAMPLE_COLUMNS = JointSample._fields
"""The columns of a samples message: t [s], q1 [m], q1_dot [m/s], q2 [m], q2_dot [m/s],
base_force [N] (exact float64; times are the sample grid's, not rounded to ns)."""


def encode_samples(samples: Iterable[Iterable[float]], msg: Any = None) -> Any:
    """k samples (rows in :data:`SAMPLE_COLUMNS` order, k >= 1) as one k x 6 array: ``dim =
    [run (1), sample (k), "t,q1,q1_dot,q2,q2_dot,base_force" (6)]``, ``data_offset = 0``,
    row-major ``data``. (:func:`vines_msgs_py.wire.samples_bytes` builds the same bytes in
    bulk.)"""
    dimension = message_class("std_msgs/msg/MultiArrayDimension")
    rows = [[float(x) for x in row] for row in samples]
    if not rows or any(len(row) != len(SAMPLE_COLUMNS) for row in rows):
        raise ValueError(f"samples need k >= 1 rows of {len(SAMPLE_COLUMNS)} values")
    k, width = len(rows), len(SAMPLE_COLUMNS)
    msg = msg if msg is not None else SAMPLES.msg_class()()
    msg.layout.dim = [
        _run_dimension(width * k),
        dimension(label="sample", size=k, stride=width * k),
        dimension(label=",".join(SAMPLE_COLUMNS), size=width, stride=width),
    ]
    msg.layout.data_offset = 0
    msg.data = [value for row in rows for value in row]
    return msg


def decode_samples(msg: Any) -> list[JointSample]:
    """The samples of a samples message; ValueError for anything else."""
    dims = _run_dims(msg, "samples message")
    if (
        len(dims) != 2
        or dims[0].label != "sample"
        or dims[1].label != ",".join(SAMPLE_COLUMNS)
        or msg.layout.data_offset != 0
    ):
        raise ValueError(f"not a samples message (columns must be {SAMPLE_COLUMNS})")
    data = [float(x) for x in msg.data]
    width, k = len(SAMPLE_COLUMNS), dims[0].size
    if k < 1 or len(data) != width * k:
        raise ValueError(f"samples message has {len(data)} values for {k} samples")
    strides = (msg.layout.dim[0].stride, dims[0].stride, dims[1].size, dims[1].stride)
    if strides != (width * k, width * k, width, width):
        raise ValueError(f"samples message: dimension sizes and strides {strides} are not k x 6")
    return [JointSample(*data[i : i + width]) for i in range(0, len(data), width)]


# --- the run id: which run a message belongs to ------------------------------------
def _run_dimension(stride: int) -> Any:
    return message_class("std_msgs/msg/MultiArrayDimension")(
        label=RUN_LABEL_PREFIX, size=1, stride=stride
    )


def tag_run(msg: Any, run_id: str) -> Any:
    """Write ``run_id`` into a vines message (``header.frame_id``, or the label of a
    Float64MultiArray's leading run dimension); other messages are returned unchanged."""
    if hasattr(msg, "header"):
        msg.header.frame_id = run_id
    elif hasattr(msg, "layout") and msg.layout.dim:
        msg.layout.dim[0].label = RUN_LABEL_PREFIX + run_id
    return msg


def run_id_of(msg: Any) -> str | None:
    """The run id a decoded vines message carries (None: a message without one)."""
    if hasattr(msg, "header"):
        return str(msg.header.frame_id)
    if hasattr(msg, "layout"):
        dims = msg.layout.dim
        if dims and dims[0].label.startswith(RUN_LABEL_PREFIX):
            return dims[0].label[len(RUN_LABEL_PREFIX) :]
    return None


def raw_run_id(type_name: str, data: bytes) -> str | None:
    """The run id in rclpy's serialized bytes of a vines message, without deserializing:
    ``header.frame_id`` after the stamp for a Header message, dim[0].label (after the
    dimension count) for a Float64MultiArray. None when absent or malformed (a foreign
    message, or one that is not little-endian CDR)."""
    header = type_name in HEADER_TYPES
    if not header and type_name != ARRAY_TYPE:
        return None
    prefix = b"" if header else RUN_LABEL_PREFIX.encode()
    try:
        reader = cdr.CdrReader(data)
        if reader.order != "<":  # rclpy writes little endian: a foreign message
            return None
        if header:
            reader.take(8, 4)  # header.stamp: int32 sec, uint32 nanosec
        elif reader.uint32() == 0:  # no dimension, so no run dimension
            return None
        label = reader.string_bytes()
        return label[len(prefix) :].decode("ascii") if label.startswith(prefix) else None
    except ValueError:  # cut short, no NUL, not ASCII (UnicodeDecodeError)
        return None


RAW_ID_CDR_START = cdr.LITTLE_ENDIAN[:2]
"""The start of a little-endian CDR message (what :func:`raw_run_id` reads)."""


def raw_run_id_bytes(run_id: str) -> dict[str, tuple[int, bytes, int]]:
    """Where and how ``run_id`` lies in little-endian CDR bytes, per message type: ``(offset,
    bytes, nonzero)``: bytes equal at ``offset`` (and a message starting with
    :data:`RAW_ID_CDR_START`, and for an array a non-zero dimension count at ``nonzero``; -1:
    none) are exactly what makes :func:`raw_run_id` return ``run_id``. Empty for a run id
    that is not ASCII (then only the full parse can tell)."""
    try:
        encoded = run_id.encode("ascii")
    except UnicodeEncodeError:
        return {}
    frame_id = struct.pack("<I", len(encoded) + 1) + encoded + b"\0"
    label = RUN_LABEL_PREFIX.encode() + encoded
    dim_label = struct.pack("<I", len(label) + 1) + label + b"\0"
    ids = {name: (12, frame_id, -1) for name in HEADER_TYPES}  # after the stamp
    ids[ARRAY_TYPE] = (8, dim_label, 4)  # after the dimension count
    return ids


_U32 = struct.Struct("<I")
_F64 = struct.Struct("<d")


def raw_array_time(data: bytes) -> float | None:
    """The time [s] a vines Float64MultiArray is about, from its serialized bytes: the ``t``
    field of a record (its first field, by :func:`encode_record`'s convention for events and
    loop records), the first sample's ``t`` of a samples message or a command's
    ``t_control``. None for anything else or malformed bytes."""
    if data[:2] == RAW_ID_CDR_START:
        return _raw_array_time_le(data)
    try:
        reader = cdr.CdrReader(data)
        labels = []
        for _ in range(reader.count(12)):  # label, size, stride
            labels.append(reader.string_bytes())
            reader.take(8, 4)
        reader.uint32()  # data_offset
        values = reader.float64s()
    except ValueError:
        return None
    if not values or len(labels) != 3 or not labels[0].startswith(RUN_LABEL_PREFIX.encode()):
        return None
    is_command = labels[1] == b"segment"
    is_timed_record = labels[2].split(b",", 1)[0] == b"t"
    return values[0] if is_command or is_timed_record else None


def _raw_array_time_le(data: bytes) -> float | None:
    """:func:`raw_array_time` of little-endian bytes, the same checks in plain arithmetic
    (no reader object: it runs for every record the recorder logs)."""
    size = len(data)
    if size < 8:
        return None
    n_dims = _U32.unpack_from(data, 4)[0]
    if n_dims != 3 or 36 > size - 8:  # a record or command has 3 dimensions
        return None
    pos, labels = 8, []
    for _ in range(3):
        pos += -(pos - 4) % 4
        if pos + 4 > size:
            return None
        length = _U32.unpack_from(data, pos)[0]
        pos += 4
        end = pos + length
        if length == 0 or end > size or data[end - 1] != 0:
            return None
        labels.append(data[pos : end - 1])
        pos = end + (-(end - 4) % 4) + 8  # size, stride
        if pos > size:
            return None
    pos += 4  # data_offset (pos is aligned to 4 here)
    if pos + 4 > size:
        return None
    n = _U32.unpack_from(data, pos)[0]
    pos += 4
    if n == 0 or n * 8 > size - pos:
        return None
    pos += -(pos - 4) % 8
    if pos + 8 * n > size or not labels[0].startswith(RUN_LABEL_PREFIX.encode()):
        return None
    if labels[1] == b"segment" or labels[2].split(b",", 1)[0] == b"t":
        value: float = _F64.unpack_from(data, pos)[0]
        return value
    return None


# --- labelled float64 records: std_msgs/Float64MultiArray --------------------------
# A record is a 1 x 1 x n array: dim[0] = the run dimension (label ``run=<id>``), dim[1].label
# = the record kind (event type), dim[2].label = the n field names joined by ",". Values are
# exact float64 (times included).
class Record(NamedTuple):
    kind: str
    fields: dict[str, float]


@functools.cache
def _field_names(cls: type) -> tuple[str, ...]:
    return tuple(f.name for f in dataclasses.fields(cls))


def flatten_fields(values: Any, prefix: str = "") -> dict[str, float]:
    """Numeric leaves of a dataclass instance or a nested mapping as dotted names
    (``state.q1``); strings and None are skipped. No deep copy (unlike ``asdict``)."""
    if dataclasses.is_dataclass(values):
        cls: type = type(values)
        items = ((name, getattr(values, name)) for name in _field_names(cls))
    else:
        items = values.items()
    flat: dict[str, float] = {}
    for key, value in items:
        if isinstance(value, bool | int | float):  # the common case first
            flat[prefix + key] = float(value)
        elif isinstance(value, Mapping) or dataclasses.is_dataclass(value):
            flat.update(flatten_fields(value, prefix=f"{prefix}{key}."))
    return flat


def check_record_names(kind: str, names: Iterable[str]) -> None:
    """ValueError unless a record of ``kind`` with field ``names`` can be encoded."""
    names = list(names)
    if not names:
        raise ValueError(f"record {kind!r} needs at least one field (an empty float64[] is padded)")
    if any("," in name for name in names) or "," in kind:
        raise ValueError(f"record names must not contain ',': {kind!r} {names}")


def encode_record(kind: str, fields: Mapping[str, float], msg: Any = None) -> Any:
    names = list(fields)
    check_record_names(kind, names)
    dimension = message_class("std_msgs/msg/MultiArrayDimension")
    msg = msg if msg is not None else PLANT_EVENTS.msg_class()()
    msg.layout.dim = [
        _run_dimension(len(names)),
        dimension(label=kind, size=1, stride=len(names)),
        dimension(label=",".join(names), size=len(names), stride=1),
    ]
    msg.layout.data_offset = 0
    msg.data = [float(fields[name]) for name in names]
    return msg


def _run_dims(msg: Any, what: str) -> list[Any]:
    """The dimensions after the leading run dimension (ValueError if there is none)."""
    dims = list(msg.layout.dim)
    if not dims or not dims[0].label.startswith(RUN_LABEL_PREFIX) or dims[0].size != 1:
        raise ValueError(f"not a vines {what} (no leading run dimension)")
    return dims[1:]


def decode_record(msg: Any) -> Record:
    dims = _run_dims(msg, "record")
    if len(dims) != 2 or dims[0].size != 1:
        raise ValueError("not a vines record (expected a 1 x 1 x n labelled Float64MultiArray)")
    names = dims[1].label.split(",") if dims[1].label else []
    values = [float(x) for x in msg.data]
    if len(names) != len(values):
        raise ValueError(f"record {dims[0].label!r}: {len(names)} names, {len(values)} values")
    return Record(dims[0].label, dict(zip(names, values, strict=True)))


def raw_record_kind(serialized: bytes, run_id: str) -> str | None:
    """The kind of run ``run_id``'s record in rclpy's serialized bytes, without
    deserializing: the labels of dim[0] (``run=<id>``) and dim[1] (the record kind). None
    for another run's record or bytes that are no record."""
    try:
        reader = cdr.CdrReader(serialized)
        if reader.order != "<":  # rclpy writes little endian: a foreign message
            return None
        reader.uint32()  # the dimension count
        if reader.string_bytes() != (RUN_LABEL_PREFIX + run_id).encode():
            return None
        reader.take(8, 4)  # dim[0].size and stride, uint32 each
        return reader.string_bytes().decode("ascii", errors="replace")
    except ValueError:  # not a record (cut short)
        return None


def is_end_record(serialized: bytes, run_id: str) -> bool:
    """Whether rclpy's serialized bytes are run ``run_id``'s ``end`` record (no decoding)."""
    return raw_record_kind(serialized, run_id) == END_EVENT


def end_fields(published: Mapping[str, int]) -> dict[str, float]:
    """Fields of an ``end`` event from per-topic published message counts."""
    return {f"published.{topic}": float(count) for topic, count in published.items()}


def published_counts(end_record: Record) -> dict[str, int]:
    prefix = "published."
    return {
        name[len(prefix) :]: int(value)
        for name, value in end_record.fields.items()
        if name.startswith(prefix)
    }


# --- excitation command: Float64MultiArray, t_control + k x 4 ----------------------
SEGMENT_FIELDS = ("t_start", "amplitude", "phase", "omega")


class SegmentRecord(NamedTuple):
    """e(t) = amplitude sin(phase + omega (t - t_start)) from t_start [s] on; m, rad, rad/s."""

    t_start: float
    amplitude: float
    phase: float
    omega: float


class Command(NamedTuple):
    """The answer to the measurement at ``t_control`` [s]: segments to apply (maybe none)."""

    t_control: float
    drive_state: str
    segments: list[SegmentRecord]


def encode_command(
    t_control: float, segments: Iterable[Any], drive_state: str = "driving", msg: Any = None
) -> Any:
    """``data = [t_control, drive_state index, rows...]`` (``layout.data_offset = 2``), one row
    of (t_start, amplitude, phase, omega) per segment. The leading elements name the
    measurement being answered and the controller's verdict (:data:`DRIVE_STATES`), and keep
    ``data`` non-empty (rclpy pads after an empty float64[]).

    ``segments`` are any objects with those attributes (e.g. ExcitationSegment)."""
    dimension = message_class("std_msgs/msg/MultiArrayDimension")
    if drive_state not in DRIVE_STATES:
        raise ValueError(f"drive_state must be one of {DRIVE_STATES}, got {drive_state!r}")
    rows = [[float(getattr(seg, name)) for name in SEGMENT_FIELDS] for seg in segments]
    msg = msg if msg is not None else COMMAND.msg_class()()
    msg.layout.dim = [
        _run_dimension(4 * len(rows)),
        dimension(label="segment", size=len(rows), stride=4 * len(rows)),
        dimension(label=",".join(SEGMENT_FIELDS), size=4, stride=4),
    ]
    msg.layout.data_offset = 2
    head = [float(t_control), float(DRIVE_STATES.index(drive_state))]
    msg.data = head + [value for row in rows for value in row]
    return msg


def decode_command(msg: Any) -> Command:
    """The command in ``msg``; ValueError for anything else (a malformed or foreign message:
    wrong layout, counts that do not match, a drive state index out of range)."""
    dims = _run_dims(msg, "excitation command")
    if len(dims) != 2 or dims[1].label != ",".join(SEGMENT_FIELDS) or msg.layout.data_offset != 2:
        raise ValueError(f"not an excitation command (columns must be {SEGMENT_FIELDS})")
    data = [float(x) for x in msg.data]
    if len(data) != 2 + 4 * dims[0].size:
        raise ValueError(f"command has {len(data)} values for {dims[0].size} segments")
    state = data[1]
    if not (state.is_integer() and 0 <= state < len(DRIVE_STATES)):
        raise ValueError(
            f"command drive state index {state!r} is not one of 0-{len(DRIVE_STATES) - 1}"
        )
    rows = [SegmentRecord(*data[i : i + 4]) for i in range(2, len(data), 4)]
    return Command(data[0], DRIVE_STATES[int(state)], rows)


# --- PLL status: diagnostic_msgs/DiagnosticArray -----------------------------------
STATUS_NAME = "vines_pll"


class Status(NamedTuple):
    phase: str
    values: dict[str, float]
    reason: str
    regime: str = ""
    """The impact pattern the PLL settled on (vines_decay_analyzer.impact_pattern codes)."""


def encode_status(
    t: float,
    phase: str,
    values: Mapping[str, float],
    level: int = 0,
    reason: str = "",
    regime: str = "",
) -> Any:
    """One DiagnosticStatus named ``vines_pll``: message = phase (e.g. locking, locked,
    released, cannot_lock), values = ``t`` and each number as repr() (exact round trip),
    plus ``reason`` and ``regime`` (texts) when given; level 0 OK, 1 WARN, 2 ERROR."""
    status_class = message_class("diagnostic_msgs/msg/DiagnosticStatus")
    key_value = message_class("diagnostic_msgs/msg/KeyValue")
    msg = PLL_STATUS.msg_class()()
    _set_stamp(msg.header, t)
    status = status_class(level=bytes([level]), name=STATUS_NAME, message=phase)
    status.hardware_id = "vines_pll_node"
    numbers = {"t": t, **values}
    status.values = [key_value(key=key, value=repr(float(value))) for key, value in numbers.items()]
    for key, text in (("reason", reason), ("regime", regime)):
        if text:
            status.values.append(key_value(key=key, value=text))
    msg.status = [status]
    return msg


def decode_status(msg: Any) -> Status:
    """The ``vines_pll`` status in a DiagnosticArray."""
    for status in msg.status:
        if status.name == STATUS_NAME:
            values = {kv.key: kv.value for kv in status.values}
            reason, regime = values.pop("reason", ""), values.pop("regime", "")
            numbers = {k: float(v) for k, v in values.items()}
            return Status(status.message, numbers, reason, regime)
    raise ValueError(f"no {STATUS_NAME!r} status in the diagnostic array")


# --- description: std_msgs/String with JSON, transient-local -----------------------
def encode_description(description: Mapping[str, Any]) -> Any:
    """JSON text (floats round-trip exactly): at least ``rig`` (SI parameters) and
    ``scene`` (the resolved scene mapping), plus the run's mode and rates."""
    for key in ("rig", "scene"):
        if key not in description:
            raise ValueError(f"description needs {key!r}")
    msg = DESCRIPTION.msg_class()()
    msg.data = json.dumps(description, sort_keys=True, allow_nan=False)
    return msg


def decode_description(msg: Any) -> dict[str, Any]:
    return json.loads(msg.data)


# --- /clock: rosgraph_msgs/Clock ---------------------------------------------------
def encode_clock(t: float, msg: Any = None) -> Any:
    msg = msg if msg is not None else CLOCK.msg_class()()
    msg.clock.sec, msg.clock.nanosec = stamp_fields(t)
    return msg
