"""The one configuration schema: typed, documented settings in frozen dataclasses.

A settings class is a frozen dataclass whose fields are made with :func:`setting` (a default,
a one-line doc, a unit) and whose ``__post_init__`` validates them. The same classes serve
scene files, ``--set key=value`` overrides and ROS parameters:

* :func:`from_mapping` builds an instance from a (scene file) mapping, naming unknown keys;
* :func:`schema_entries` lists every leaf setting as a dotted key (``pll.K_p``) with its type,
  default and doc: the nodes declare their ROS parameters from it and print it for ``--help``;
* :func:`to_mapping` is the inverse of :func:`from_mapping` (the validated values).
"""

from __future__ import annotations

import dataclasses
import types
import typing
from dataclasses import dataclass, field
from typing import Any

from vines_msgs_py.checks import SHOWN_CHARS, shown
from vines_msgs_py.errors import VinesError

SettingType = type | types.UnionType


def setting(default: Any, doc: str, unit: str = "") -> Any:
    """A dataclass field with its doc line and unit (SI, or "" for dimensionless)."""
    return field(default=default, metadata={"doc": doc, "unit": unit})


@dataclass(frozen=True)
class SchemaEntry:
    """One leaf setting: dotted key, Python type, default, doc and unit."""

    key: str
    type: SettingType
    default: Any
    doc: str
    unit: str = ""

    @property
    def type_name(self) -> str:
        """ROS-style: "double", "integer", "bool", "string", "string[]" or "double|string"."""
        names = {float: "double", int: "integer", bool: "bool", str: "string"}
        if typing.get_origin(self.type) is tuple:
            return f"{names[typing.get_args(self.type)[0]]}[]"
        members = typing.get_args(self.type) or (self.type,)
        return "|".join(names.get(m, getattr(m, "__name__", str(m))) for m in members)


def schema_entries(cls: type, prefix: str = "") -> list[SchemaEntry]:
    """Every leaf setting of the settings class ``cls`` (nested settings classes recursed)."""
    hints = typing.get_type_hints(cls)
    entries: list[SchemaEntry] = []
    for f in dataclasses.fields(cls):
        key = f"{prefix}{f.name}"
        kind = hints[f.name]
        nested = _settings_class(kind)
        if nested is not None:
            entries += schema_entries(nested, f"{key}.")
            continue
        default = f.default if f.default is not dataclasses.MISSING else None
        doc, unit = f.metadata.get("doc", ""), f.metadata.get("unit", "")
        entries.append(SchemaEntry(key, kind, default, doc, unit))
    return entries


def _settings_class(kind: Any) -> type | None:
    """The settings dataclass of a field typed ``C`` or ``C | None``, else None."""
    members = [m for m in (typing.get_args(kind) or (kind,)) if m is not type(None)]
    if len(members) == 1 and dataclasses.is_dataclass(members[0]):
        return typing.cast(type, members[0])
    return None


SHOWN_KEYS = 5
"""Unknown keys named in one error (the rest counted)."""


def check_keys(mapping: dict, allowed: typing.Iterable[str], where: str, error: type) -> None:
    """``error`` naming the unknown keys of the ``where`` section (and the allowed ones)."""
    allowed = tuple(allowed)
    unknown = sorted(_key_text(k) for k in mapping if k not in allowed)
    if unknown:
        named = ", ".join(unknown[:SHOWN_KEYS])
        if len(unknown) > SHOWN_KEYS:
            named += f" and {len(unknown) - SHOWN_KEYS} more"
        raise error(f"unknown {where} key(s) {named}; allowed: {', '.join(allowed)}")


def _key_text(key: Any) -> str:
    """A key as written when it is a plain printable name, else its (cut) repr."""
    if isinstance(key, str) and key and key.isprintable() and key.strip() == key:
        return key if len(key) <= SHOWN_CHARS else shown(key)
    return shown(key)


def from_mapping(cls: type, mapping: Any, where: str, error: type[VinesError]) -> Any:
    """An instance of the settings class ``cls`` from a mapping of its field names.

    Missing keys take their defaults; nested settings classes are built from nested mappings;
    unknown keys and a non-mapping are ``error`` naming ``where``. Values are validated by
    the class itself (its ``__post_init__``)."""
    if mapping is None:
        mapping = {}
    if not isinstance(mapping, dict):
        raise error(f"{where} must be a mapping, got {shown(mapping)}")
    names = [f.name for f in dataclasses.fields(cls)]
    check_keys(mapping, names, where, error)
    hints = typing.get_type_hints(cls)
    values = {}
    for name, value in mapping.items():
        nested = _settings_class(hints[name])
        values[name] = (
            value if nested is None else from_mapping(nested, value, f"{where}.{name}", error)
        )
    return cls(**values)


def to_mapping(instance: Any) -> dict[str, Any]:
    """The field values of a settings instance as a nested mapping (inverse of from_mapping)."""
    values = {f.name: getattr(instance, f.name) for f in dataclasses.fields(instance)}
    return {k: to_mapping(v) if dataclasses.is_dataclass(v) else v for k, v in values.items()}


def flatten(mapping: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested mapping -> dotted keys (``{"pll": {"K_p": 0.1}}`` -> ``{"pll.K_p": 0.1}``)."""
    flat: dict[str, Any] = {}
    for key, value in mapping.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            flat.update(flatten(value, f"{name}."))
        else:
            flat[name] = value
    return flat


def nest(flat: dict[str, Any]) -> dict[str, Any]:
    """Dotted keys -> nested mapping (inverse of :func:`flatten`)."""
    tree: dict[str, Any] = {}
    for key, value in flat.items():
        *parents, leaf = key.split(".")
        node = tree
        for depth, part in enumerate(parents):
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                where = ".".join(parents[: depth + 1])
                raise VinesError(f"{key}: {where} is a value, not a section")
        node[leaf] = value
    return tree
