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


def bounded_number(
    name: str,
    value: Any,
    error: type[VinesError] = VinesError,
    minimum: float = 0.0,
    *,
    exclusive: bool = False,
    unit: str = "",
) -> float:
    """:func:`finite_number`, and at least ``minimum`` (above it when ``exclusive``)."""
    value = finite_number(name, value, error)
    if value < minimum or (exclusive and value == minimum):
        relation = ">" if exclusive else ">="
        raise error(
            f"{name} must be {relation} {minimum:g}{' ' + unit if unit else ''}, got {value}"
        )
    return value


def whole_number(
    name: str, value: Any, error: type[VinesError] = VinesError, minimum: int = 1
) -> int:
    """``value`` as an int when it is a whole number >= ``minimum`` (10.0 counts; True does not)."""
    integral = isinstance(value, int) or (isinstance(value, float) and value.is_integer())
    if isinstance(value, bool) or not integral or value < minimum:
        raise error(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def finite_or_none(value: Any) -> Any:
    """JSON has no inf or NaN: such a float becomes None (null); anything else is kept."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def json_safe(values: dict[str, Any]) -> dict[str, Any]:
    """:func:`finite_or_none` applied to every value of a flat mapping."""
    return {k: finite_or_none(v) for k, v in values.items()}
