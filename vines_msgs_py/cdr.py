"""CDR as rclpy writes it (XCDR1): the one module that knows how a message lies in bytes.

A serialized message starts with a 4-byte encapsulation header (``00 01``: little endian,
``00 00``: big endian, then two option bytes). Every primitive after it is aligned to its
size, counted from the end of that header; a string is a uint32 length (NUL included) and
its bytes with the NUL; a sequence is a uint32 count and its elements (an empty float64
sequence is not aligned). Padding written here is zero (rclpy leaves it uninitialised;
readers ignore it).
"""

from __future__ import annotations

import struct
from collections.abc import Sequence

ENCAPSULATION_SIZE = 4
LITTLE_ENDIAN = b"\x00\x01\x00\x00"
"""The encapsulation header of little-endian CDR, what rclpy writes on x86 and ARM."""


def padding(offset: int, size: int) -> int:
    """Bytes of padding before a ``size``-byte primitive at byte ``offset`` of a message."""
    return -(offset - ENCAPSULATION_SIZE) % size


_UINT32 = {"<": struct.Struct("<I"), ">": struct.Struct(">I")}
_TIME = {"<": struct.Struct("<iI"), ">": struct.Struct(">iI")}


class CdrReader:
    """Reads the fields of one serialized message in order (either byte order).

    ValueError when the bytes do not hold what is read: a bad encapsulation header, a
    message cut short, a sequence longer than the bytes left, a string without its NUL."""

    __slots__ = ("_time", "_uint32", "data", "order", "pos")

    def __init__(self, data: bytes) -> None:
        if len(data) < ENCAPSULATION_SIZE or data[0] != 0 or data[1] not in (0, 1):
            raise ValueError("not a CDR message (bad encapsulation header)")
        self.data, self.pos = data, ENCAPSULATION_SIZE
        self.order = "<" if data[1] == 1 else ">"
        self._uint32, self._time = _UINT32[self.order], _TIME[self.order]

    def take(self, size: int, align: int) -> int:
        """The offset of the next ``size`` bytes aligned to ``align``; moves past them."""
        start = self.pos + padding(self.pos, align)
        end = start + size
        if end > len(self.data):
            raise ValueError("the CDR message is cut short")
        self.pos = end
        return start

    def uint32(self) -> int:
        value: int = self._uint32.unpack_from(self.data, self.take(4, 4))[0]
        return value

    def count(self, item_size: int) -> int:
        """A sequence length, checked against the bytes left (at least ``item_size`` each)."""
        n = self.uint32()
        if n * item_size > len(self.data) - self.pos:
            raise ValueError(f"a sequence of {n} items does not fit the CDR message")
        return n

    def time(self) -> tuple[int, int]:
        """A builtin_interfaces/Time: (int32 sec, uint32 nanosec)."""
        sec, nanosec = self._time.unpack_from(self.data, self.take(8, 4))
        return sec, nanosec

    def string_bytes(self) -> bytes:
        """A string's bytes, without its NUL (bytes need no alignment)."""
        size = self.count(1)
        start, end = self.pos, self.pos + size
        if size == 0 or self.data[end - 1] != 0:
            raise ValueError("a CDR string lacks its terminating NUL")
        self.pos = end
        return self.data[start : end - 1]

    def string(self) -> str:
        """A UTF-8 string (UnicodeDecodeError, a ValueError, if it is not UTF-8)."""
        return self.string_bytes().decode("utf-8")

    def float64s(self) -> tuple[float, ...]:
        """A float64 sequence."""
        n = self.count(8)
        values = struct.Struct(f"{self.order}{n}d")
        start = self.take(values.size, 8) if n else self.pos  # an empty sequence: no padding
        return values.unpack_from(self.data, start)


class CdrWriter:
    """Builds one little-endian message field by field; ``offsets`` notes where the named
    fields went (to fill them in later, e.g. through a numpy record type)."""

    def __init__(self) -> None:
        self.data = bytearray(LITTLE_ENDIAN)
        self.offsets: dict[str, int] = {}

    def _field(self, size: int, name: str) -> None:
        self.data.extend(bytes(padding(len(self.data), size)))
        if name:
            self.offsets[name] = len(self.data)

    def uint32(self, value: int, name: str = "") -> None:
        self._field(4, name)
        self.data.extend(struct.pack("<I", value))

    def int32(self, value: int, name: str = "") -> None:
        self._field(4, name)
        self.data.extend(struct.pack("<i", value))

    def string(self, text: str) -> None:
        encoded = text.encode("utf-8") + b"\0"
        self.uint32(len(encoded))
        self.data.extend(encoded)

    def float64s(self, values: Sequence[float], names: Sequence[str] = ()) -> None:
        """A float64 sequence; ``names`` (one per value, or none) marks where each one lies."""
        self.uint32(len(values))
        for i, value in enumerate(values):
            self._field(8, names[i] if names else "")
            self.data.extend(struct.pack("<d", value))
