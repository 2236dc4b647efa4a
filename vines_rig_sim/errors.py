"""The plant's error type."""

from __future__ import annotations

from vines_msgs_py.errors import VinesError


class PlantError(VinesError, RuntimeError):
    """The plant cannot carry out a request (bad state, bad times, event cap reached)."""


class EventCapError(PlantError):
    """The plant reached its cap on events per run (``ImpactPlant(max_events=...)``)."""

    def __init__(self, cap: int, t: float) -> None:
        super().__init__(
            f"more than {cap:,} plant events since the start of the run (at t = {t!r} s): "
            "the cap max_events of ImpactPlant; shorten the run or raise the cap"
        )
        self.cap, self.t = cap, t
