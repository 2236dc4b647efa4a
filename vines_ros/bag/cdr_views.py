"""The analysed message types decoded straight from their CDR bytes (:data:`CDR_VIEWS`).

A view carries the attributes the ``vines_msgs_py.topics.decode_*`` functions read, so the
meaning of the fields stays in topics.py and the byte layout in :mod:`vines_msgs_py.cdr`
(faster than rosbags' per-message deserializer, docs/recording.md).
"""

from __future__ import annotations

import struct
from collections.abc import Callable, Sequence
from typing import Any, NamedTuple

import numpy as np

from vines_msgs_py.cdr import ENCAPSULATION_SIZE, CdrReader


class TimeView(NamedTuple):
    sec: int
    nanosec: int


class HeaderView(NamedTuple):
    stamp: TimeView
    frame_id: str


class JointStateView(NamedTuple):
    header: HeaderView
    name: list[str]
    position: tuple[float, ...]
    velocity: tuple[float, ...]
    effort: tuple[float, ...]


class DimensionView(NamedTuple):
    label: str
    size: int
    stride: int


class LayoutView(NamedTuple):
    dim: list[DimensionView]
    data_offset: int


class Float64MultiArrayView(NamedTuple):
    layout: LayoutView
    data: tuple[float, ...]


class StringView(NamedTuple):
    data: str


def decode_joint_state(data: bytes, cdr: CdrReader | None = None) -> JointStateView:
    cdr = cdr or CdrReader(data)
    header = HeaderView(TimeView(*cdr.time()), cdr.string())
    names = [cdr.string() for _ in range(cdr.count(4))]
    return JointStateView(header, names, cdr.float64s(), cdr.float64s(), cdr.float64s())


def decode_float64_multi_array(data: bytes) -> Float64MultiArrayView:
    cdr = CdrReader(data)
    dims = [DimensionView(cdr.string(), cdr.uint32(), cdr.uint32()) for _ in range(cdr.count(12))]
    return Float64MultiArrayView(LayoutView(dims, cdr.uint32()), cdr.float64s())


def decode_string(data: bytes) -> StringView:
    return StringView(CdrReader(data).string())


class _LayoutReader(CdrReader):
    """A reader that notes where a message's structure lies: ``spans`` of the sequence
    lengths and string bytes (not the padding, nor the stamp), and ``arrays``, the offset
    and struct of each float64 sequence."""

    def __init__(self, data: bytes) -> None:
        super().__init__(data)
        self.spans: list[tuple[int, int]] = []
        self.arrays: list[tuple[int, struct.Struct]] = []

    def uint32(self) -> int:
        value = super().uint32()
        self.spans.append((self.pos - 4, self.pos))
        return value

    def string_bytes(self) -> bytes:
        text = super().string_bytes()
        self.spans.append((self.pos - len(text) - 1, self.pos))
        return text

    def float64s(self) -> tuple[float, ...]:
        values = super().float64s()
        layout = struct.Struct(f"{self.order}{len(values)}d")
        self.arrays.append((self.pos - layout.size, layout))
        return values


class JointStateDecoder:
    """JointState CDR bytes -> :class:`JointStateView`, fast for a run's samples.

    Every state sample of a run has the same layout (frame_id, joint names, array lengths).
    Once one message was read field by field, a message with the same length whose
    structure bytes equal its (sequence lengths and strings; the padding, which rclpy leaves
    uninitialized, is not compared) has its stamp and arrays read at the same offsets."""

    def __init__(self) -> None:
        self._template = b""
        self._spans: list[tuple[int, int]] = []
        self._stamp = struct.Struct("<iI")
        self._last: JointStateView | None = None
        self._arrays: list[tuple[int, struct.Struct]] = []

    def __call__(self, data: bytes) -> JointStateView:
        template, last = self._template, self._last
        if last is not None and len(data) == len(template) and data[:2] == template[:2]:
            for a, b in self._spans:
                if data[a:b] != template[a:b]:
                    break
            else:
                stamp = TimeView(*self._stamp.unpack_from(data, ENCAPSULATION_SIZE))
                arrays = [values.unpack_from(data, start) for start, values in self._arrays]
                return JointStateView(HeaderView(stamp, last.header.frame_id), last.name, *arrays)
        cdr = _LayoutReader(data)
        msg = decode_joint_state(data, cdr)
        self._template, self._last, self._arrays = data, msg, cdr.arrays
        self._spans = []
        for a, b in cdr.spans:  # adjacent spans (a length and its string) as one
            if self._spans and self._spans[-1][1] == a:
                a = self._spans.pop()[0]
            self._spans.append((a, b))
        self._stamp = struct.Struct(cdr.order + "iI")
        return msg


CDR_VIEWS: dict[str, Callable[[bytes], Any]] = {
    "sensor_msgs/msg/JointState": decode_joint_state,
    "std_msgs/msg/Float64MultiArray": decode_float64_multi_array,
    "std_msgs/msg/String": decode_string,
}
"""Message type -> decoder of its CDR bytes into an object with the message's attributes."""


def cdr_decoders() -> dict[str, Callable[[bytes], Any]]:
    """:data:`CDR_VIEWS` for reading a whole bag: JointState by a fresh
    :class:`JointStateDecoder` (it keeps the layout of the samples it has seen)."""
    return {**CDR_VIEWS, "sensor_msgs/msg/JointState": JointStateDecoder()}


def decode_states(messages: Sequence[bytes], decoder: Any) -> np.ndarray | None:
    """State samples of JointState CDR bytes decoded together: an (n, 6) array in
    ``topics.JointSample`` order (t, q1, q1', q2, q2', base force), or None unless every
    message has the layout :class:`JointStateDecoder` ``decoder`` learned from the first one
    (same length, byte order, sequence lengths and strings; little endian; at least two
    positions and velocities and one effort): then decode them one by one.

    The same values as ``topics.decode_state`` of each message: the stamp as
    ``sec + nanosec * 1e-9`` in float64, the doubles as stored."""
    if not messages or not isinstance(decoder, JointStateDecoder):
        return None
    first = messages[0]
    if decoder._template != first:
        decoder(first)
    size = len(first)
    arrays = decoder._arrays
    if (
        first[:2] != b"\x00\x01"
        or len(arrays) != 3
        or min(layout.size for _, layout in arrays[:2]) < 16
        or arrays[2][1].size < 8
        or any(len(m) != size for m in messages)
    ):
        return None
    data = b"".join(messages)
    raw = np.frombuffer(data, dtype=np.uint8).reshape(len(messages), size)
    template = np.frombuffer(first, dtype=np.uint8)
    if not (raw[:, :2] == template[:2]).all():
        return None
    for a, b in decoder._spans:
        if not (raw[:, a:b] == template[a:b]).all():
            return None
    (position, _), (velocity, _), (effort, _) = arrays
    fields = {
        "sec": ("<i4", ENCAPSULATION_SIZE),
        "nanosec": ("<u4", ENCAPSULATION_SIZE + 4),
        "q1": ("<f8", position),
        "q1_dot": ("<f8", velocity),
        "q2": ("<f8", position + 8),
        "q2_dot": ("<f8", velocity + 8),
        "base_force": ("<f8", effort),
    }
    dtype = np.dtype(
        {
            "names": list(fields),
            "formats": [f[0] for f in fields.values()],
            "offsets": [f[1] for f in fields.values()],
            "itemsize": size,
        }
    )
    records = np.frombuffer(data, dtype=dtype)
    values = np.empty((len(messages), 6))
    values[:, 0] = records["sec"] + records["nanosec"] * 1e-9
    for column, name in enumerate(("q1", "q1_dot", "q2", "q2_dot", "base_force"), start=1):
        values[:, column] = records[name]
    return values
