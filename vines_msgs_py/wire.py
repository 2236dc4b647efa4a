"""The per-step vines messages serialized straight to CDR bytes, without message objects.

Building a message object in Python and letting rclpy serialize it costs 17-21 µs; the bytes
of a record, a command or a measurement cost 1.4-2.8 µs here, a control interval's 10
samples (one k x 6 block from numpy columns, :func:`samples_bytes`) 6 µs
(``benchmarks/wire_costs.py``; docs/benchmarks.md, "Recorded run and replay").

The layouts are those of :mod:`vines_msgs_py.topics` (``encode_record``,
``encode_command``, ``encode_state``, ``encode_samples``, ``encode_clock``): a subscriber
deserializes these bytes to exactly the message the ``encode_*`` function builds
(tests/test_wire.py checks it against rclpy's and rosbags' deserializers). The structure of
a message (labels, counts, padding) depends only on its run id, kind and field names, so it
is written once by :class:`vines_msgs_py.cdr.CdrWriter` and cached; only the numbers are
packed per message.
"""

from __future__ import annotations

import functools
import struct
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from vines_msgs_py.cdr import LITTLE_ENDIAN, CdrWriter
from vines_msgs_py.excitation import DRIVE_STATES
from vines_msgs_py.topics import (
    JOINT_NAMES,
    RUN_LABEL_PREFIX,
    SAMPLE_COLUMNS,
    SEGMENT_FIELDS,
    JointSample,
    check_record_names,
    stamp_fields,
)

_TIME = struct.Struct("<iI")
_F64 = struct.Struct("<d")
_SEGMENT_LABELS = ",".join(SEGMENT_FIELDS)
STATE_COLUMNS = ("q1", "q2", "q1_dot", "q2_dot", "base_force", "particle_effort")
"""The doubles of a JointState in wire order: position, velocity, effort (2 each)."""


def _array_head(dims: Sequence[tuple[str, int, int]], data_offset: int, count: int) -> bytes:
    """A Float64MultiArray up to its first double: dims, data_offset, count and padding."""
    writer = CdrWriter()
    writer.uint32(len(dims))
    for label, size, stride in dims:
        writer.string(label)
        writer.uint32(size)
        writer.uint32(stride)
    writer.uint32(data_offset)
    writer.float64s((0.0,) * count)
    return bytes(writer.data[: len(writer.data) - 8 * count])  # the doubles end the message


@functools.lru_cache(maxsize=256)
def _record_head(run_id: str, kind: str, names: tuple[str, ...]) -> tuple[bytes, struct.Struct]:
    check_record_names(kind, names)  # once per layout (an error is not cached)
    n = len(names)
    dims = ((RUN_LABEL_PREFIX + run_id, 1, n), (kind, 1, n), (",".join(names), n, 1))
    return _array_head(dims, 0, n), struct.Struct(f"<{n}d")


def record_bytes(run_id: str, kind: str, fields: Mapping[str, float]) -> bytes:
    """``tag_run(encode_record(kind, fields), run_id)`` as rclpy serializes it."""
    names = tuple(fields)
    head, values = _record_head(run_id, kind, names)
    return head + values.pack(*[float(fields[name]) for name in names])


@functools.lru_cache(maxsize=64)
def _command_head(run_id: str, rows: int) -> tuple[bytes, struct.Struct]:
    dims = (
        (RUN_LABEL_PREFIX + run_id, 1, 4 * rows),
        ("segment", rows, 4 * rows),
        (_SEGMENT_LABELS, 4, 4),
    )
    return _array_head(dims, 2, 2 + 4 * rows), struct.Struct(f"<{2 + 4 * rows}d")


def command_bytes(
    run_id: str, t_control: float, segments: Iterable[Any], drive_state: str = "driving"
) -> bytes:
    """``tag_run(encode_command(t_control, segments, drive_state), run_id)`` serialized."""
    if drive_state not in DRIVE_STATES:
        raise ValueError(f"drive_state must be one of {DRIVE_STATES}, got {drive_state!r}")
    rows = [float(getattr(seg, name)) for seg in segments for name in SEGMENT_FIELDS]
    head, values = _command_head(run_id, len(rows) // 4)
    return head + values.pack(float(t_control), float(DRIVE_STATES.index(drive_state)), *rows)


def clock_bytes(t: float) -> bytes:
    """``encode_clock(t)`` serialized: the builtin Time alone."""
    return LITTLE_ENDIAN + _TIME.pack(*stamp_fields(t))


def state_bytes(run_id: str, sample: JointSample) -> bytes:
    """``tag_run(encode_state(sample), run_id)`` serialized (one JointState: the
    measurement at a control instant)."""
    template, offsets = _state_layout(run_id)
    data = bytearray(template)
    _TIME.pack_into(data, len(LITTLE_ENDIAN), *stamp_fields(sample.t))
    values = (sample.q1, sample.q2, sample.q1_dot, sample.q2_dot, sample.base_force, 0.0)
    for offset, value in zip(offsets, values, strict=True):
        _F64.pack_into(data, offset, float(value))
    return bytes(data)


@functools.lru_cache(maxsize=16)
def _state_layout(run_id: str) -> tuple[bytes, tuple[int, ...]]:
    """A run's JointState template (stamp 0, frame id = run id, joint names, the sequence
    counts) and the offsets of its doubles, in STATE_COLUMNS order."""
    writer = CdrWriter()
    writer.int32(0)  # header.stamp, a builtin_interfaces/Time
    writer.uint32(0)
    writer.string(run_id)  # header.frame_id
    writer.uint32(len(JOINT_NAMES))
    for name in JOINT_NAMES:
        writer.string(name)
    for pair in (STATE_COLUMNS[0:2], STATE_COLUMNS[2:4], STATE_COLUMNS[4:6]):
        writer.float64s((0.0, 0.0), names=pair)
    return bytes(writer.data), tuple(writer.offsets[name] for name in STATE_COLUMNS)


@functools.lru_cache(maxsize=64)
def _samples_head(run_id: str, rows: int) -> bytes:
    width = len(SAMPLE_COLUMNS)
    dims = (
        (RUN_LABEL_PREFIX + run_id, 1, width * rows),
        ("sample", rows, width * rows),
        (",".join(SAMPLE_COLUMNS), width, width),
    )
    return _array_head(dims, 0, width * rows)


def samples_bytes(run_id: str, columns: Sequence[np.ndarray]) -> bytes:
    """``tag_run(encode_samples(rows), run_id)`` serialized, from the six columns of
    :data:`~vines_msgs_py.topics.SAMPLE_COLUMNS` (arrays of one length k >= 1)."""
    block = np.column_stack([np.asarray(c, dtype="<f8") for c in columns])
    if block.shape[0] < 1 or block.shape[1] != len(SAMPLE_COLUMNS):
        raise ValueError(f"samples need k >= 1 rows of {len(SAMPLE_COLUMNS)} columns")
    return _samples_head(run_id, block.shape[0]) + block.tobytes()
