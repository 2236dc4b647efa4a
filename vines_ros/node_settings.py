"""The settings of each node that are not the scene's: how it runs (mode, clock, handshake).

Validated here once, whatever the channel (ROS parameters, a params file, ``vines run``)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from vines_msgs_py.checks import bounded_number, whole_number
from vines_msgs_py.errors import VinesError
from vines_msgs_py.settings import setting
from vines_ros.handshake import parse_wait_for
from vines_ros.run_guard import RunIdError, check_run_id

MODES = ("lockstep", "realtime")


class NodeSettingsError(VinesError, ValueError):
    """A node parameter is unknown or outside its range."""


def _positive(name: str, value: Any, allow_zero: bool = False) -> float:
    return bounded_number(name, value, NodeSettingsError, exclusive=not allow_zero)


@dataclass(frozen=True)
class RunSettings:
    """What every vines node takes besides the scene."""

    mode: str = setting("lockstep", "lockstep (deterministic, sim time) or realtime.")
    real_time_factor: float = setting(1.0, "Realtime mode: plant time per wall time.")
    wait_for: tuple[str, ...] = setting(
        ("",), "Start-up handshake: '/topic=count' entries (matched subscribers)."
    )
    startup_timeout: float = setting(20.0, "Wall time the handshake may take.", "s")
    run_id: str = setting(
        "", "Run id every message carries (empty: the plant draws one, others adopt it)."
    )

    def __post_init__(self) -> None:
        try:
            check_run_id(self.run_id)
        except RunIdError as exc:
            raise NodeSettingsError(str(exc)) from None
        if self.mode not in MODES:
            raise NodeSettingsError(f"mode must be one of {', '.join(MODES)}, got {self.mode!r}")
        _positive("real_time_factor", self.real_time_factor)
        _positive("startup_timeout", self.startup_timeout)
        entries = self.wait_for
        if isinstance(entries, str) or not all(isinstance(e, str) for e in entries):
            raise NodeSettingsError(f"wait_for must be a list of strings, got {entries!r}")
        try:
            parse_wait_for(e for e in entries if e)
        except ValueError as exc:
            raise NodeSettingsError(str(exc)) from None
        object.__setattr__(self, "wait_for", tuple(entries))
        for name in ("real_time_factor", "startup_timeout"):
            object.__setattr__(self, name, float(getattr(self, name)))

    def wait_counts(self) -> dict[str, int]:
        return parse_wait_for(e for e in self.wait_for if e)


@dataclass(frozen=True)
class PlantSettings(RunSettings):
    """The plant node's own settings."""

    tick_period: float = setting(1e-3, "Realtime: plant time per tick; free run: per step.", "s")
    late_tolerance: float = setting(0.0, "A tick later than this is late (0: one tick).", "s")
    watchdog_timeout: float = setting(
        0.2, "Realtime: drive off after this long without a command (0: no watchdog).", "s"
    )
    stall_timeout: float = setting(
        10.0, "Lock-step: fail when a measurement has had no answer for this long (wall).", "s"
    )
    realtime_priority: int = setting(
        20, "Realtime: SCHED_FIFO priority of the plant's process, 1-99 (0: default policy)."
    )

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("late_tolerance", "watchdog_timeout"):
            object.__setattr__(self, name, _positive(name, getattr(self, name), allow_zero=True))
        for name in ("tick_period", "stall_timeout"):
            object.__setattr__(self, name, _positive(name, getattr(self, name)))
        priority = whole_number(
            "realtime_priority", self.realtime_priority, NodeSettingsError, minimum=0, maximum=99
        )
        object.__setattr__(self, "realtime_priority", priority)


@dataclass(frozen=True)
class AnalyzerSettings(RunSettings):
    """The analyzer node's own settings."""

    record_dir: str = setting("", "Bag directory to create (required).")
    method: str = setting("default", "Frequency estimator of the backbone extraction.")

    def __post_init__(self) -> None:
        super().__post_init__()
        if not isinstance(self.record_dir, str) or not self.record_dir:
            raise NodeSettingsError("record_dir (the bag directory to create) is required")
        if not isinstance(self.method, str):
            raise NodeSettingsError(f"method must be a string, got {self.method!r}")
