"""The recorder inside the analyzer node: raw DDS subscriptions -> rosbag2 MCAP bag.

Every vines topic (``vines_msgs_py.topics.ALL_TOPICS``, ``/clock`` included) is subscribed
with ``raw=True`` when the recorder is created, i.e. before the plant's start-up handshake
lets it publish (docs/interfaces.md); the rig description is transient-local and reaches
the recorder whenever it joins. The serialized CDR bytes go to
:class:`~vines_ros.bag.BagWriter` unchanged.

Log times (docs/recording.md) are the messages' own times, never the time of reception: the
header stamp of a JointState or DiagnosticArray (the exact sample or status time), the time a
``/clock`` message carries, a record's ``t`` and a command's ``t_control``
(:func:`vines_msgs_py.topics.raw_array_time`), and for a message without a time of its own
(the description) the latest of those times seen so far (before the first one: the run's
``t0`` from the description). The bag's ``custom_data`` names the clock: ``sim`` when the
node follows ``/clock`` (lock-step, or a real-time factor other than 1: the log times are
the ROS time of the run), ``plant`` otherwise (plant time, not the wall clock of the nodes).
``/clock`` itself is counted but not written: it repeats the log times, and ``ros2 bag play
--clock`` publishes a clock from them.

Loss accounting: every publishing node ends with an ``end`` event that carries how many
messages it published per topic; :meth:`Recorder.expect_published` takes those counts and
the report compares them with what arrived. (Publisher sequence numbers in the message info
would do too, but rclpy 7.1.6's EventsExecutor cannot deliver message info.)
"""

from __future__ import annotations

import struct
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
from vines_msgs_py.cdr import LITTLE_ENDIAN, CdrReader
from vines_msgs_py.topics import NS_PER_S, Topic
from vines_ros.bag import CDR_VIEWS, DEFAULT_CHUNK_BYTES, LOG_TIME_CLOCK_KEY, BagWriter
from vines_ros.qos import qos
from vines_ros.signals import UNINTERRUPTED

DEFAULT_FLUSH_PERIOD = 0.5
"""Wall seconds between forced chunk closes: bounds the loss in time at low message rates."""
READER_DEPTH = 5000
"""Recorder history depth: Fast DDS keeps at most 5000 unread samples per reader anyway."""
NOT_WRITTEN = frozenset({topics.CLOCK.name})
"""Subscribed and counted, not written: ``/clock`` only repeats the log times."""
STAMPED_TYPES = frozenset(
    {
        "sensor_msgs/msg/JointState",  # header.stamp
        "diagnostic_msgs/msg/DiagnosticArray",  # header.stamp
        "rosgraph_msgs/msg/Clock",  # clock
    }
)
"""Types whose serialized bytes start with a builtin Time (int32 sec, uint32 nanosec)."""

_LITTLE_ENDIAN_START = LITTLE_ENDIAN[:2]  # the byte-order bytes of rclpy's CDR header
_LE_TIME = struct.Struct("<iI")

RawTap = Callable[[str, bytes], None]
Accept = Callable[[str, bytes], bool]


def own_time_ns(data: bytes) -> int | None:
    """The builtin Time at the start of a stamped message's CDR bytes [ns]; None if there is
    none that a log time can be (negative, nanoseconds out of range, cut short). rclpy's
    little-endian bytes are read with one ``struct`` call (a per-message path)."""
    if data[:2] == _LITTLE_ENDIAN_START and len(data) >= 12:
        sec, nanosec = _LE_TIME.unpack_from(data, 4)
    else:
        try:
            sec, nanosec = CdrReader(data).time()
        except ValueError:  # not CDR, or cut short
            return None
    if sec < 0 or nanosec >= NS_PER_S:
        return None
    return sec * NS_PER_S + nanosec


def _array_time_ns(data: bytes) -> int | None:
    """A record's ``t`` or a command's ``t_control`` [ns] (:func:`topics.raw_array_time`)."""
    t = topics.raw_array_time(data)
    return round(t * NS_PER_S) if t is not None and 0.0 <= t < 9e9 else None


def description_t0_ns(data: bytes) -> int | None:
    """The run's ``t0`` [ns] from the description's CDR bytes (None if it has none)."""
    try:
        t0 = topics.decode_description(CDR_VIEWS[topics.DESCRIPTION.type_name](data)).get("t0")
    except (ValueError, AttributeError):
        return None
    return round(t0 * NS_PER_S) if isinstance(t0, int | float) and 0.0 <= t0 < 9e9 else None


class LogTimes:
    """Log times of a bag: each message's own time (see the module docstring).

    Own times are written as they are, so across topics the log times may step back a little
    (a status stamped t_n that arrives after the samples past t_n); per topic they follow the
    publisher. Messages without a time of their own get the latest own time seen (before the
    first: the description's ``t0``), which never decreases."""

    def __init__(self) -> None:
        self.latest_ns: int | None = None
        self.t0_ns = 0

    def __call__(self, topic: Topic, data: bytes) -> int:
        if topic.type_name in STAMPED_TYPES:
            own = own_time_ns(data)
        elif topic.type_name == topics.ARRAY_TYPE:
            own = _array_time_ns(data)
        else:
            own = None
        if own is not None:
            latest = self.latest_ns
            if latest is None or own > latest:
                self.latest_ns = own
            return own
        if self.latest_ns is None and topic.name == topics.DESCRIPTION.name:
            self.t0_ns = description_t0_ns(data) or self.t0_ns
        return self.t0_ns if self.latest_ns is None else self.latest_ns


@dataclass
class TopicCount:
    """Messages of one topic: received (accepted) by the recorder, published (from ``end``
    events), and rejected by the recorder's ``accept`` check (not written)."""

    received: int = 0
    published: int | None = None
    rejected: int = 0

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
        return sum(c.received for t, c in self.counts.items() if t not in NOT_WRITTEN)

    @property
    def rejected(self) -> int:
        return sum(c.rejected for c in self.counts.values())

    def summary(self) -> str:
        rejected = f"; {self.rejected} rejected (foreign or malformed)" if self.rejected else ""
        lines = [f"recorded {self.total} messages into {self.path}{rejected}"]
        for topic, count in sorted(self.counts.items()):
            if count.received == 0 and count.published is None and count.rejected == 0:
                continue
            published = "?" if count.published is None else str(count.published)
            notes = [f"{count.missing} MISSING"] if count.missing else []
            if count.rejected:
                notes.append(f"{count.rejected} rejected")
            if topic in NOT_WRITTEN:
                notes.append("not written: the log times are this clock")
            note = f"  ({'; '.join(notes)})" if notes else ""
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

    ``accept(topic, raw_bytes)``, if given, decides per message: a message it refuses is not
    written, not tapped, and counted as ``rejected`` (foreign or malformed). ``tap(topic,
    raw_bytes)``, if given, also sees every accepted message of the topics in ``tapped``
    (the live analysis reads them without a second subscription). Call :meth:`close` in a
    ``finally`` (end of scene, SIGINT, SIGTERM).
    """

    def __init__(
        self,
        node: Node,
        bag_dir: str | Path,
        recorded: Sequence[Topic] = topics.ALL_TOPICS,
        *,
        tap: RawTap | None = None,
        tapped: Sequence[str] = (),
        accept: Accept | None = None,
        chunk_bytes: int = DEFAULT_CHUNK_BYTES,
        flush_period: float = DEFAULT_FLUSH_PERIOD,
    ) -> None:
        self.node = node
        clock = "sim" if node.get_parameter("use_sim_time").value else "plant"
        self.writer = BagWriter(
            bag_dir, chunk_bytes=chunk_bytes, custom_data={LOG_TIME_CLOCK_KEY: clock}
        )
        self.counts: dict[str, TopicCount] = {}
        self._accept = accept
        self.log_time_ns = LogTimes()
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
        written = topic.name not in NOT_WRITTEN
        connection = (
            self.writer.add_topic(topic.name, topic.type_name, qos=[to_bag_qos(offered)])
            if written
            else None
        )
        count = self.counts.setdefault(topic.name, TopicCount())
        name = topic.name
        writer, accept, log_time_of = self.writer, self._accept, self.log_time_ns
        write = writer.write

        def on_message(data: bytes) -> None:
            if writer.closed:
                return
            with UNINTERRUPTED:  # the message is written, counted and tapped, or not at all
                if accept is not None and not accept(name, data):
                    count.rejected += 1
                    return
                log_time = log_time_of(topic, data)
                if connection is not None:
                    write(connection, log_time, data)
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
