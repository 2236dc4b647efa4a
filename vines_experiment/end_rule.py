"""The one rule for when a scene ends, and its thresholds (the scene's ``end:`` section)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from vines_msgs_py.checks import bounded_number, whole_number
from vines_msgs_py.errors import VinesError
from vines_msgs_py.events import PlantEvent
from vines_msgs_py.params import RigParameters
from vines_msgs_py.settings import setting
from vines_msgs_py.state import PlantState

MAX_PERIODS = 1_000_000
"""Largest end.inactive_periods: a million linear periods is 31 hours at Table 1."""


class EndSettingsError(VinesError, ValueError):
    """An ``end:`` setting is outside its range."""


@dataclass(frozen=True)
class EndSettings:
    """When a driven scene ends after the release (the scene's duration bounds it anyway)."""

    decay_duration: float = setting(30.0, "Free decay after the release.", "s")
    inactive_amplitude: float = setting(
        0.1, "The decay ends when sqrt(v^2 + v'^2) of (93) is below this (v in units of b) ..."
    )
    inactive_periods: int = setting(
        10, "... and no impact came for this many linear periods (at most 1e6)."
    )

    def __post_init__(self) -> None:
        for name in ("decay_duration", "inactive_amplitude"):
            value = bounded_number(f"end.{name}", getattr(self, name), EndSettingsError)
            object.__setattr__(self, name, value)
        periods = whole_number(
            "end.inactive_periods", self.inactive_periods, EndSettingsError, maximum=MAX_PERIODS
        )
        object.__setattr__(self, "inactive_periods", periods)


@dataclass
class EndOfScene:
    """When a scene ends; the headless closed loop and the plant node both ask it.

    ``reason(...)`` after control step n: "cannot_lock" (once the drive is off), after release
    "decay_duration" or "inactive" (no impact for ``inactive_periods`` and the amplitude
    sqrt(v² + v'²) of (93) below ``inactive_amplitude``), "duration" at the scene's end, and
    "" while the scene goes on. ``drive_state`` is the PLL's phase or a command's drive state.
    """

    rig: RigParameters
    settings: EndSettings
    t_limit: float
    last_impact: float

    def observe(self, events: list[PlantEvent]) -> None:
        """Note the latest impact among the plant events of the last control interval."""
        self.last_impact = next(
            (e.t for e in reversed(events) if e.type == "impact"), self.last_impact
        )

    def reason(
        self, t_n: float, drive_state: str, release_time: float, state: Callable[[], PlantState]
    ) -> str:
        """``state()`` is the plant's state at t_n, asked for only by the inactivity test."""
        if drive_state == "cannot_lock" and t_n >= release_time:
            return "cannot_lock"
        if drive_state == "released":
            if t_n >= release_time + self.settings.decay_duration:
                return "decay_duration"
            if self._inactive(t_n, state):
                return "inactive"
        return "duration" if t_n >= self.t_limit else ""

    def _inactive(self, t_n: float, state_at_t_n: Callable[[], PlantState]) -> bool:
        period = 2.0 * math.pi / self.rig.omega0
        if t_n - self.last_impact < self.settings.inactive_periods * period:
            return False
        state = state_at_t_n()
        v, _, v_prime, _ = self.rig.to_normalized_state(
            state.q1, state.q1_dot, state.q2, state.q2_dot
        )
        return math.hypot(v, v_prime) < self.settings.inactive_amplitude
