"""The start-up handshake: a node publishes only once its subscribers are matched."""

from __future__ import annotations

import time

from vines_msgs_py.errors import VinesError


def parse_wait_for(entries) -> dict[str, int]:
    """``["/vines/plant/samples=2", ...]`` -> {topic: minimum matched subscribers}."""
    counts: dict[str, int] = {}
    for entry in entries or ():
        topic, sep, count = str(entry).rpartition("=")
        if not sep or not topic.startswith("/") or not count.isdigit():
            raise ValueError(f"wait_for entry must look like '/topic=count', got {entry!r}")
        counts[topic] = int(count)
    return counts


def format_wait_for(counts: dict[str, int]) -> list[str]:
    return [f"{topic}={count}" for topic, count in counts.items() if count > 0]


class HandshakeError(VinesError, TimeoutError):
    """Discovery did not match the expected subscribers in time."""


class StartupGate:
    """The start-up handshake: open once every listed publisher has its matched subscribers.

    ``required`` maps topic names to minimum counts (the ``wait_for`` parameter); ``extra``
    are further (description, predicate) conditions (e.g. "a command publisher is matched").
    :meth:`is_open` raises :class:`HandshakeError` after ``timeout`` s of wall time.
    """

    def __init__(self, publishers, required: dict[str, int], timeout: float, extra=()) -> None:

        by_topic = {pub.topic.name: pub for pub in publishers}
        unknown = sorted(set(required) - set(by_topic))
        if unknown:
            raise HandshakeError(f"wait_for names topics this node does not publish: {unknown}")
        self._checks = [
            (f"{topic}: {{}} of {count} subscribers", by_topic[topic], count)
            for topic, count in required.items()
        ]
        self._extra = list(extra)
        self._deadline = time.monotonic() + timeout
        self._timeout = timeout
        self._open = False

    def _missing(self) -> list[str]:
        missing = []
        for text, pub, count in self._checks:
            matched = pub.publisher.get_subscription_count()
            if matched < count:
                missing.append(text.format(matched))
        missing += [text for text, predicate in self._extra if not predicate()]
        return missing

    def is_open(self) -> bool:

        if self._open:
            return True
        missing = self._missing()
        if not missing:
            self._open = True
        elif time.monotonic() > self._deadline:
            raise HandshakeError(
                f"start-up handshake timed out after {self._timeout} s: {'; '.join(missing)}"
            )
        return self._open


def wait_for_parameter(node) -> dict[str, int]:
    return parse_wait_for(entry for entry in node.get_parameter("wait_for").value if entry)
