"""Package exports imported on first use (PEP 562), so that importing a package costs nothing
until one of its names is used (``import vines_ros`` does not import rclpy)."""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any


def lazy_exports(exports: dict[str, str]) -> Callable[[str], Any]:
    """A module ``__getattr__`` that serves ``name`` from the module ``exports[name]``."""

    def get_attribute(name: str) -> Any:
        module = exports.get(name)
        if module is None:
            raise AttributeError(f"no attribute {name!r}")
        return getattr(importlib.import_module(module), name)

    return get_attribute
