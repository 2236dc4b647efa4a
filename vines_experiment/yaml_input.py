"""Reading YAML input safely: YAML 1.2 numbers, no duplicate keys, no aliases, bounded size.

PyYAML speaks YAML 1.1, where ``1e-12`` is a string and ``1:30`` is the number 90; here
plain scalars follow YAML 1.2's core schema (null, bool, int, float; everything else, dates
and ``<<`` included, is a string), a key given twice is an error, and aliases (the "billion
laughs" blow-up) are refused. Only regular files up to ``MAX_BYTES`` are read, opened without
blocking (a FIFO or device is refused, never waited on). Every failure is one
:class:`YamlInputError` naming the document.
"""

from __future__ import annotations

import os
import re
import stat
from pathlib import Path
from typing import Any

import yaml

from vines_msgs_py.checks import shown
from vines_msgs_py.errors import VinesError

MAX_BYTES = 1_000_000
"""Largest scene or params file read [bytes]."""
MAX_DEPTH = 32
"""Deepest nesting of mappings and lists accepted."""

_FLOAT_12 = re.compile(
    r"^[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?$|^[-+]?\.(inf|Inf|INF)$|^\.(nan|NaN|NAN)$"
)
_INT_12 = re.compile(r"^[-+]?[0-9]+$|^0o[0-7]+$|^0x[0-9a-fA-F]+$")


class YamlInputError(VinesError, ValueError):
    """A YAML document cannot be read (the message names the file and the cause)."""


class _StrictLoader(yaml.SafeLoader):
    """SafeLoader with YAML 1.2 core-schema scalars, duplicate-key and alias refusal."""

    def compose_node(self, parent, index):  # type: ignore[no-untyped-def]
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise YamlInputError(f"aliases are not accepted (line {event.start_mark.line + 1})")
        self._depth = getattr(self, "_depth", 0) + 1
        try:
            if self._depth > MAX_DEPTH:
                raise YamlInputError(f"nesting deeper than {MAX_DEPTH} levels")
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node, deep=False):  # type: ignore[no-untyped-def]
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            if not isinstance(key, str | int | float | bool) and key is not None:
                raise YamlInputError(f"line {key_node.start_mark.line + 1}: keys must be scalars")
            if key in seen:
                raise YamlInputError(f"line {key_node.start_mark.line + 1}: duplicate key {key!r}")
            seen.add(key)
        return super().construct_mapping(node, deep)


# YAML 1.2 core schema: null, bool, int (before float: the first match wins), float; on this
# class's own resolver table (PyYAML's is shared by every loader and dumper)
_StrictLoader.yaml_implicit_resolvers = {}
_StrictLoader.add_implicit_resolver(
    "tag:yaml.org,2002:null", re.compile(r"^(~|null|Null|NULL|)$"), ["~", "n", "N", ""]
)
_StrictLoader.add_implicit_resolver(
    "tag:yaml.org,2002:bool", re.compile(r"^(true|True|TRUE|false|False|FALSE)$"), list("tTfF")
)
_StrictLoader.add_implicit_resolver("tag:yaml.org,2002:int", _INT_12, list("-+0123456789"))
_StrictLoader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_12, list("-+0123456789."))


def _construct_int(loader: yaml.SafeLoader, node: yaml.ScalarNode) -> int:
    text = str(loader.construct_scalar(node))
    try:
        return int(text, 0) if text[:2] in ("0o", "0x") else int(text, 10)  # 010 is ten
    except ValueError:  # an explicit !!int that is not one, or beyond 4300 digits
        raise YamlInputError(
            f"line {node.start_mark.line + 1}: not an integer (or too long): {shown(text)}"
        ) from None


_StrictLoader.add_constructor("tag:yaml.org,2002:int", _construct_int)


def _construct_bool(loader: yaml.SafeLoader, node: yaml.ScalarNode) -> bool:
    text = str(loader.construct_scalar(node))
    if text.lower() not in ("true", "false"):  # an explicit !!bool yes
        raise YamlInputError(f"line {node.start_mark.line + 1}: not true or false: {shown(text)}")
    return text.lower() == "true"


_StrictLoader.add_constructor("tag:yaml.org,2002:bool", _construct_bool)


def parse_yaml(text: str, where: str) -> Any:
    """The document in ``text`` (``where`` names it in errors)."""
    try:
        return yaml.load(text, Loader=_StrictLoader)
    except YamlInputError as exc:
        raise YamlInputError(f"{where}: {exc}") from None
    except yaml.YAMLError as exc:
        raise YamlInputError(f"{where} is not valid YAML: {' '.join(str(exc).split())}") from None
    except RecursionError:
        raise YamlInputError(f"{where}: nesting too deep") from None
    except (ValueError, TypeError, OverflowError) as exc:  # a constructor refusing an explicit tag
        raise YamlInputError(f"{where}: bad value: {' '.join(str(exc).split())}") from None


def read_yaml_file(path: str | Path, what: str = "file") -> Any:
    """Read a regular YAML file of at most MAX_BYTES (UTF-8)."""
    data = read_regular_file(path, what, MAX_BYTES)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise YamlInputError(f"cannot read {what} {path}: not UTF-8 text") from None
    return parse_yaml(text, f"{what} {path}")


def read_regular_file(path: str | Path, what: str, max_bytes: int) -> bytes:
    """The bytes of the regular file ``path`` (at most ``max_bytes``). It is opened without
    blocking and checked after opening, so a FIFO, a device or a directory is refused, never
    read from or waited on; a file that grows while read is cut off at ``max_bytes``."""
    if "\x00" in str(path):
        raise YamlInputError(f"cannot read {what} {shown(str(path))}: the path holds a NUL byte")
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except OSError as exc:
        raise YamlInputError(f"cannot read {what} {path}: {exc.strerror}") from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            kind = "a directory" if stat.S_ISDIR(info.st_mode) else "a FIFO, socket or device"
            raise YamlInputError(f"cannot read {what} {path}: not a regular file ({kind})")
        if info.st_size > max_bytes:
            raise YamlInputError(f"{what} {path} is larger than {max_bytes} bytes")
        chunks, size = [], 0
        while size <= max_bytes and (chunk := os.read(fd, max_bytes + 1 - size)):
            chunks.append(chunk)
            size += len(chunk)
    except OSError as exc:
        raise YamlInputError(f"cannot read {what} {path}: {exc.strerror}") from None
    finally:
        os.close(fd)
    data = b"".join(chunks)
    if len(data) > max_bytes:
        raise YamlInputError(f"{what} {path} is larger than {max_bytes} bytes")
    return data
