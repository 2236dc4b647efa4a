"""The recorder inside the analyzer node: raw DDS subscriptions -> rosbag2 MCAP bag.

Every vines topic (``vines_msgs_py.topics.ALL_TOPICS``, ``/clock`` included) is subscribed
with ``raw=True`` when the recorder is created, i.e. before the plant's start-up handshake
lets it publish (docs/interfaces.md); the rig description is transient-local and reaches
the recorder whenever it joins. The serialized CDR bytes go to
:class:`~vines_ros.bagio.BagWriter` unchanged, stamped with the node's clock
(sim time when the node follows ``/clock``).

Loss accounting: every publishing node ends with an ``end`` event that carries how many
messages it published per topic; :meth:`Recorder.expect_published` takes those counts and
the report compares them with what arrived. (Publisher sequence numbers in the message info
would do too, but rclpy 7.1.6's EventsExecutor cannot deliver message info.)
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)

from vines_msgs_py import topics
from vines_msgs_py.topics import Topic
from vines_ros.bagio import DEFAULT_CHUNK_BYTES, BagWriter
from vines_ros.qos import qos

DEFAULT_FLUSH_PERIOD = 0.5
"""Wall seconds between forced chunk closes: bounds the loss in time at low message rates."""
READER_DEPTH = 5000
"""Recorder history depth: Fast DDS keeps at most 5000 unread samples per reader anyway."""

RawTap = Callable[[str, bytes], None]


@dataclass
class TopicCount:
    """Messages of one topic: received by the recorder, published (from ``end`` events)."""

    received: int = 0
    published: int | None = None

    @property
    def missing(self) -> int | None:
        return None if self.published is None else self.published - self.received


@dataclass
class RecordingReport:
    """Counts per topic after the bag was closed."""

    path: Path
    counts: dict[str, TopicCount] = field(default_factory=dict)

    @property
    def gaps(self) -> dict[str, int]:
        """Topics whose received count differs from the published one -> the difference."""
        return {t: c.missing for t, c in self.counts.items() if c.missing}

    @property
    def total(self) -> int:
        return sum(c.received for c in self.counts.values())

    def summary(self) -> str:
        lines = [f"recorded {self.total} messages into {self.path}"]
        for topic, count in sorted(self.counts.items()):
            if count.received == 0 and count.published is None:
                continue
            published = "?" if count.published is None else str(count.published)
            note = f"  ({count.missing} MISSING)" if count.missing else ""
            lines.append(f"  {topic}: {count.received} received / {published} published{note}")
        return "\n".join(lines)


def to_bag_qos(profile: QoSProfile) -> Qos:
    """An rclpy QoS profile as the rosbags ``Qos`` stored as the topic's offered QoS."""

    def duration(d: Any) -> QosTime:
        sec, nsec = divmod(int(d.nanoseconds), 1_000_000_000)
        return QosTime(sec, nsec)

    return Qos(
        history=QosHistory(int(profile.history)),
        depth=int(profile.depth),
        reliability=QosReliability(int(profile.reliability)),
        durability=QosDurability(int(profile.durability)),
        deadline=duration(profile.deadline),
        lifespan=duration(profile.lifespan),
        liveliness=QosLiveliness(int(profile.liveliness)),
        liveliness_lease_duration=duration(profile.liveliness_lease_duration),
        avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions),
    )


class Recorder:
    """Records the raw messages of ``recorded`` topics into a new bag at ``bag_dir``.

    ``tap(topic, raw_bytes)``, if given, also sees every message of the topics in
    ``tapped`` (the live analysis reads them without a second subscription).
    Call :meth:`close` in a ``finally`` (end of scene, SIGINT, SIGTERM).
    """

    def __init__(
        self,
        node: Node,
        bag_dir: str | Path,
        recorded: Sequence[Topic] = topics.ALL_TOPICS,
        *,
        tap: RawTap | None = None,
        tapped: Sequence[str] = (),
        chunk_bytes: int = DEFAULT_CHUNK_BYTES,
        flush_period: float = DEFAULT_FLUSH_PERIOD,
    ) -> None:
        self.node = node
        self.writer = BagWriter(bag_dir, chunk_bytes=chunk_bytes)
        self.counts: dict[str, TopicCount] = {}
        self._last_log_time = 0
        wall = Clock(clock_type=ClockType.STEADY_TIME)
        self._timer = node.create_timer(flush_period, self.writer.flush, clock=wall)
        try:
            for topic in recorded:
                self._subscribe(topic, tap if topic.name in tapped else None)
        except BaseException:
            self.close()
            raise

    @property
    def path(self) -> Path:
        return self.writer.path

    def _subscribe(self, topic: Topic, tap: RawTap | None) -> None:
        offered = qos(topic)
        connection = self.writer.add_topic(topic.name, topic.type_name, qos=[to_bag_qos(offered)])
        count = self.counts.setdefault(topic.name, TopicCount())
        name = topic.name

        def on_message(data: bytes) -> None:
            if self.writer.closed:
                return
            log_time = max(self.node.get_clock().now().nanoseconds, self._last_log_time)
            self._last_log_time = log_time
            self.writer.write(connection, log_time, data)
            count.received += 1
            if tap is not None:
                tap(name, data)

        reader_qos = QoSProfile(
            depth=max(offered.depth, READER_DEPTH),
            reliability=offered.reliability,
            durability=offered.durability,
        )
        self.node.create_subscription(
            topic.msg_class(), topic.name, on_message, reader_qos, raw=True
        )

    def expect_published(self, published: Mapping[str, int]) -> None:
        """Add publisher-side counts (the ``published.<topic>`` fields of an ``end`` event)."""
        for topic, n in published.items():
            count = self.counts.setdefault(topic, TopicCount())
            count.published = (count.published or 0) + int(n)

    def close(self) -> RecordingReport:
        """Stop recording, close the bag (footer, metadata.yaml) and report the counts.

        Idempotent; the subscriptions and the timer are released by ``destroy_node``.
        """
        if not self.writer.closed:
            self.node.destroy_timer(self._timer)
            self.writer.close()
        return RecordingReport(self.path, dict(self.counts))
