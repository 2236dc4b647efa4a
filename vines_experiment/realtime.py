"""Real-time stepping decisions, without ROS: the tick schedule and the command watchdog."""

from __future__ import annotations

import math

import numpy as np

from vines_msgs_py.errors import VinesError


class RealtimeError(VinesError, ValueError):
    """The real-time tick and the control period do not fit together."""


def ticks_per_control(control_period: float, tick: float) -> int:
    """How many plant ticks make one control period (it must be a whole multiple)."""
    ratio = control_period / tick
    if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
        raise RealtimeError(
            f"realtime mode: the control period 1/pll.control_rate = {control_period:.6g} s must "
            f"be a whole multiple of the plant's tick_period {tick:g} s "
            f"(pll.control_rate = {1.0 / tick:g}/N Hz)"
        )
    return round(ratio)


class LatenessHistogram:
    """Tick lateness in bounded memory: geometric bins of 1 % width from 0.1 µs to 100 s
    (about 2100 counters), so that percentiles are exact to 1 % of their value (0.1 µs at
    the bottom) however long a run lasts; the maximum is kept exactly."""

    SMALLEST = 1e-7
    LARGEST = 100.0
    RATIO = 1.01

    def __init__(self) -> None:
        self.edges = self.SMALLEST * self.RATIO ** np.arange(
            math.ceil(math.log(self.LARGEST / self.SMALLEST) / math.log(self.RATIO)) + 1
        )
        self.counts = np.zeros(len(self.edges) + 1, dtype=np.int64)  # [0, e0), ..., [e_last, inf)
        self.maximum = 0.0

    def add(self, lateness: float) -> None:
        self.counts[int(np.searchsorted(self.edges, lateness, side="right"))] += 1
        self.maximum = max(self.maximum, lateness)

    @property
    def total(self) -> int:
        return int(self.counts.sum())

    def percentile(self, q: float) -> float:
        """The upper edge of the bin holding the q-th percentile (capped at the maximum)."""
        if not self.total:
            return 0.0
        rank = math.ceil(q / 100.0 * self.total)
        index = int(np.searchsorted(np.cumsum(self.counts), max(rank, 1)))
        upper = self.edges[index] if index < len(self.edges) else math.inf
        return float(min(upper, self.maximum))


class TickSchedule:
    """Wall-clock schedule of real-time ticks: tick k is due at ``start + k * period``.

    :meth:`due` returns how many ticks are due at wall time ``now`` and records the
    lateness (now - due time) of each tick it hands out in a :class:`LatenessHistogram`; a
    tick more than ``tolerance`` s late counts as late. Ticks that were skipped by a slow
    callback are handed out (and counted) at the next call, so no tick is ever silently
    dropped.
    """

    def __init__(
        self, period: float, start: float, tolerance: float, total: int | None = None
    ) -> None:
        self.period, self.start, self.tolerance = period, start, tolerance
        self.total = total  # no tick beyond this one
        self.ticks = 0
        self.late = 0
        self.lateness = LatenessHistogram()

    def due(self, now: float) -> int:
        """Ticks handed out so far, including the ones newly due at ``now``."""
        target = math.floor((now - self.start) / self.period + 1e-9)
        if self.total is not None:
            target = min(target, self.total)
        for k in range(self.ticks + 1, target + 1):
            lateness = now - (self.start + k * self.period)
            self.lateness.add(lateness)
            if lateness > self.tolerance:
                self.late += 1
        self.ticks = max(self.ticks, target)
        return self.ticks

    def summary(self) -> dict[str, float]:
        return {
            "count": float(self.late),
            "ticks": float(self.ticks),
            "tolerance": self.tolerance,
            "lateness_p50": self.lateness.percentile(50),
            "lateness_p99": self.lateness.percentile(99),
            "lateness_max": self.lateness.maximum,
        }


class CommandWatchdog:
    """Trips once when no command arrived for ``timeout`` s of plant time (0: disabled)."""

    def __init__(self, timeout: float) -> None:
        self.timeout = timeout
        self.last_command: float | None = None
        self.tripped = False

    def feed(self, t: float) -> None:
        self.last_command = t

    def check(self, t: float) -> bool:
        """True exactly once: at the first ``t`` more than ``timeout`` after the last command."""
        if self.tripped or self.timeout <= 0.0 or self.last_command is None:
            return False
        if t - self.last_command > self.timeout:
            self.tripped = True
        return self.tripped
