"""The analysed message types decoded straight from their CDR bytes (:data:`CDR_VIEWS`).

A view carries the attributes the ``vines_msgs_py.topics.decode_*`` functions read, so the
meaning of the fields stays in topics.py and the byte layout in :mod:`vines_msgs_py.cdr`
(faster than rosbags' per-message deserializer, docs/recording.md).
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from typing import Any, NamedTuple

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


def decode_float64_multi_array(data: bytes, cdr: CdrReader | None = None) -> Float64MultiArrayView:
    cdr = cdr or CdrReader(data)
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


class ArrayDecoder:
    """Float64MultiArray CDR bytes -> :class:`Float64MultiArrayView`, fast for repeated layouts.

    A run's records of one kind, and its commands with one segment count, differ only in
    their doubles. Once a message was read field by field, a message of the same length
    whose bytes before the doubles are identical (dimensions, data offset, count and
    padding) has its doubles read at the same offset. At most :attr:`LAYOUTS_KEPT` layouts
    are kept (a publisher of ever new layouts only costs the full parse)."""

    LAYOUTS_KEPT = 64

    def __init__(self) -> None:
        self._layouts: dict[int, tuple[bytes, LayoutView, struct.Struct]] = {}

    def __call__(self, data: bytes) -> Float64MultiArrayView:
        known = self._layouts.get(len(data))
        if known is not None and data.startswith(known[0]):
            head, layout, values = known
            return Float64MultiArrayView(layout, values.unpack_from(data, len(head)))
        cdr = CdrReader(data)
        view = decode_float64_multi_array(data, cdr)
        room = known is not None or len(self._layouts) < self.LAYOUTS_KEPT
        if cdr.order == "<" and cdr.pos == len(data) and room:  # the doubles end the bytes
            n = len(view.data)
            head = data[: len(data) - 8 * n]
            self._layouts[len(data)] = (head, view.layout, struct.Struct(f"<{n}d"))
        return view


CDR_VIEWS: dict[str, Callable[[bytes], Any]] = {
    "sensor_msgs/msg/JointState": decode_joint_state,
    "std_msgs/msg/Float64MultiArray": decode_float64_multi_array,
    "std_msgs/msg/String": decode_string,
}
"""Message type -> decoder of its CDR bytes into an object with the message's attributes."""


def cdr_decoders() -> dict[str, Callable[[bytes], Any]]:
    """:data:`CDR_VIEWS` for reading a whole bag: JointState and Float64MultiArray by a fresh
    :class:`JointStateDecoder` and :class:`ArrayDecoder` (they keep the layouts seen)."""
    return {
        **CDR_VIEWS,
        "sensor_msgs/msg/JointState": JointStateDecoder(),
        "std_msgs/msg/Float64MultiArray": ArrayDecoder(),
    }
