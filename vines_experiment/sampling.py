"""The output sample grid of a scene: t_k = t0 + k / sample_rate in [t0, t0 + duration].

:class:`SampleGrid` hands out the grid piece by piece (its memory does not grow with the
scene's duration); :func:`sample_times` is the whole grid as one array. Both compute t_k as
exactly the same float64 expression, so their times agree bit for bit.
"""

from __future__ import annotations

import math

import numpy as np


def sample_times(t0: float, duration: float, sample_rate: float) -> np.ndarray:
    """t0 + k / sample_rate in [t0, t0 + duration]; empty for sample_rate 0."""
    grid = SampleGrid(t0, duration, sample_rate)
    return grid.compute(0, grid.count)


BLOCK = 4096
"""Grid times computed at a time (and kept) by :meth:`SampleGrid.times`."""


class SampleGrid:
    """t_k = t0 + k / sample_rate for k = 0 .. count - 1, the last one <= t0 + duration."""

    def __init__(self, t0: float, duration: float, sample_rate: float) -> None:
        self.t0, self.t_end, self.sample_rate = t0, t0 + duration, sample_rate
        self._start, self._block = 0, np.empty(0)  # t_k for k in [_start, _start + len)
        if sample_rate <= 0.0:
            self.count = 0
            return
        # candidates k <= duration * rate (with room for its rounding), then those in the scene
        self.count = math.floor(duration * sample_rate * (1.0 + 1e-12)) + 1
        self.count = self.index_after(self.t_end)

    def time(self, k: int) -> float:
        """t_k, the same float64 expression as the array of :meth:`times`."""
        return self.t0 + k / self.sample_rate

    def times(self, start: int, stop: int) -> np.ndarray:
        """t_k for k in [start, stop) (a read-only view of a block of BLOCK or more times)."""
        if stop <= start:
            return np.empty(0)
        if start < self._start or stop > self._start + len(self._block):
            self._block = self.compute(start, min(max(stop, start + BLOCK), self.count))
            self._block.flags.writeable = False
            self._start = start
        return self._block[start - self._start : stop - self._start]

    def compute(self, start: int, stop: int) -> np.ndarray:
        """A new array of t_k for k in [start, stop)."""
        return self.t0 + np.arange(start, max(stop, start), dtype=np.float64) / self.sample_rate

    def index_after(self, t: float) -> int:
        """The number of grid times <= ``t`` (the grid is non-decreasing)."""
        if self.count == 0 or t < self.t0:
            return 0
        k = min(max(math.floor((t - self.t0) * self.sample_rate), 0), self.count - 1)
        while k + 1 < self.count and self.time(k + 1) <= t:
            k += 1
        while k >= 0 and self.time(k) > t:
            k -= 1
        return k + 1
