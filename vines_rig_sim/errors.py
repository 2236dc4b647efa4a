"""The plant's error type."""

from __future__ import annotations

from vines_msgs_py.errors import VinesError


class PlantError(VinesError, RuntimeError):
    """The plant cannot carry out a request (bad state, bad times, event cap reached)."""
