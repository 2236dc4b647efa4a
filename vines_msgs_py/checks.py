"""Input checks shared by every package: one rule for what counts as a finite number."""

from __future__ import annotations

import math
import numbers
from typing import Any

from vines_msgs_py.errors import VinesError


def finite_number(name: str, value: Any, error: type[VinesError] = VinesError) -> float:
    """``value`` as a float when it is a real number (not a bool, not text) and finite;
    otherwise ``error`` with a message naming ``name``."""
    if type(value) is not float:  # plain floats skip the ABC check (hot paths pass them)
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise error(f"{name} must be a number, got {value!r}")
        value = float(value)
    if not math.isfinite(value):
        raise error(f"{name} must be finite, got {value}")
    return value


def finite_or_none(value: Any) -> Any:
    """JSON has no inf or NaN: such a float becomes None (null); anything else is kept."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def json_safe(values: dict[str, Any]) -> dict[str, Any]:
    """:func:`finite_or_none` applied to every value of a flat mapping."""
    return {k: finite_or_none(v) for k, v in values.items()}
