"""Only the run's own messages count: a run id in every message, and a guard that drops and
counts the others (docs/interfaces.md, "Threat model").

``vines run`` draws a run id and gives it to every node (parameter ``run_id``); each node
writes it into what it publishes (:func:`vines_msgs_py.topics.tag_run`) and accepts a
message only if it carries the same id and decodes. A node started by hand with an empty
``run_id`` adopts the id of the first rig description it receives (trust on first use); the
plant then draws one itself.
"""

from __future__ import annotations

import secrets
from collections import Counter
from collections.abc import Callable
from typing import Any

from vines_msgs_py import topics
from vines_msgs_py.errors import VinesError

RUN_ID_CHARACTERS = frozenset("0123456789abcdefghijklmnopqrstuvwxyz_-")
MAX_RUN_ID_LENGTH = 64


class RunIdError(VinesError, ValueError):
    """A run id that is not lowercase ASCII letters, digits, '_' or '-' (1-64 of them)."""


def new_run_id() -> str:
    """A fresh random run id: 16 hex digits (64 bits)."""
    return secrets.token_hex(8)


def check_run_id(run_id: Any, allow_empty: bool = True) -> str:
    if not isinstance(run_id, str) or not (
        (allow_empty or run_id)
        and len(run_id) <= MAX_RUN_ID_LENGTH
        and set(run_id) <= RUN_ID_CHARACTERS
    ):
        raise RunIdError(
            f"run_id must be 1-{MAX_RUN_ID_LENGTH} characters of [0-9a-z_-], got {run_id!r}"
        )
    return run_id


def _valid_run_id(run_id: Any) -> bool:
    try:
        return bool(check_run_id(run_id, allow_empty=False))
    except RunIdError:
        return False


class RunGuard:
    """Accepts the messages of one run and counts every other one per topic.

    ``warn(text)`` is called once per topic, at the first rejected message.
    """

    def __init__(self, run_id: str, warn: Callable[[str], None] | None = None) -> None:
        self.run_id = check_run_id(run_id)
        self.rejected: Counter[str] = Counter()
        self._warn = warn
        self._raw_ids: dict[str, tuple[int, bytes, int]] = {}
        self._raw_id_of = ""

    @property
    def adopting(self) -> bool:
        """No run id yet: the first rig description sets it."""
        return not self.run_id

    def accepts(self, topic: str, msg: Any) -> bool:
        """Whether a decoded message belongs to this run (a description may set the id)."""
        if topic == topics.DESCRIPTION.name:
            try:
                run_id = topics.decode_description(msg).get("run_id")
            except (ValueError, TypeError, AttributeError):  # not JSON, not an object
                run_id = None
            if self.adopting and _valid_run_id(run_id):  # a foreign id must fit too
                self.run_id = run_id
        else:
            run_id = topics.run_id_of(msg)
        return self._verdict(topic, run_id)

    def accepts_raw(self, topic: topics.Topic, data: bytes) -> bool:
        """Whether serialized bytes belong to this run, read without deserializing (the
        description is decoded; ``/clock`` carries no id and is accepted).

        Fast path: a little-endian message whose run id bytes (:func:`topics.raw_run_id_bytes`)
        are this run's is accepted by one comparison; anything else takes the full parse."""
        if self._raw_id_of != self.run_id:
            self._raw_ids = topics.raw_run_id_bytes(self.run_id) if self.run_id else {}
            self._raw_id_of = self.run_id
        expected = self._raw_ids.get(topic.type_name)
        if (
            expected is not None
            and data.startswith(expected[1], expected[0])
            and data.startswith(topics.RAW_ID_CDR_START)
            and (expected[2] < 0 or data[expected[2] : expected[2] + 4] != b"\0\0\0\0")
        ):
            return True
        if topic.name == topics.CLOCK.name:
            return True
        if topic.name == topics.DESCRIPTION.name:
            from rclpy.serialization import deserialize_message

            try:
                msg = deserialize_message(data, topic.msg_class())
            except Exception:  # rclpy raises bare exceptions on malformed CDR
                return self._verdict(topic.name, None)
            return self.accepts(topic.name, msg)
        return self._verdict(topic.name, topics.raw_run_id(topic.type_name, data))

    def _verdict(self, topic: str, run_id: str | None) -> bool:
        if run_id is not None and run_id == self.run_id and run_id:
            return True
        self.reject(topic, f"run id {run_id!r}" if run_id is not None else "no run id")
        return False

    def reject(self, topic: str, why: str) -> None:
        """Count a message of ``topic`` that is not applied (foreign or malformed)."""
        self.rejected[topic] += 1
        if self.rejected[topic] == 1 and self._warn is not None:
            self._warn(
                f"ignoring messages on {topic} that are not this run's "
                f"(run id {self.run_id or 'not known yet'}): first one has {why}"
            )

    def rejected_fields(self) -> dict[str, float]:
        """``rejected.<topic>`` counts for a node's ``end`` record."""
        return {f"rejected.{topic}": float(n) for topic, n in sorted(self.rejected.items())}
