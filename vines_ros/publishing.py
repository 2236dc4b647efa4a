"""Publishers that count what they sent, and the ``end`` record every node closes with."""

from __future__ import annotations

from vines_msgs_py import topics, wire
from vines_ros.qos import qos


# --- publishing with counts, the start-up gate and the end of a node -----------------
class CountingPublisher:
    """A publisher for one :class:`vines_msgs_py.topics.Topic` that counts what it sent.

    ``wanted`` tells whether anybody is subscribed: nodes build and serialize a message
    only when it is (nothing serializes samples nobody subscribed to). Every message gets the
    run id of ``guard`` (:func:`vines_msgs_py.topics.tag_run`).
    """

    def __init__(self, node, topic, guard) -> None:
        self.topic = topic
        self.guard = guard
        self.publisher = node.create_publisher(topic.msg_class(), topic.name, qos(topic))
        self.count = 0

    @property
    def wanted(self) -> bool:
        return self.publisher.get_subscription_count() > 0

    def publish(self, msg) -> None:
        self.publisher.publish(topics.tag_run(msg, self.guard.run_id))
        self.count += 1

    def publish_serialized(self, data: bytes) -> None:
        """Publish CDR bytes that already carry the run id (``vines_msgs_py.wire``)."""
        self.publisher.publish(data)
        self.count += 1

    # the per-step messages, serialized without message objects (vines_msgs_py.wire)
    def publish_record(self, kind: str, fields) -> None:
        self.publish_serialized(wire.record_bytes(self.guard.run_id, kind, fields))

    def publish_command(self, t_control: float, segments, drive_state: str) -> None:
        self.publish_serialized(
            wire.command_bytes(self.guard.run_id, t_control, segments, drive_state)
        )

    def publish_state(self, sample: topics.JointSample) -> None:
        self.publish_serialized(wire.state_bytes(self.guard.run_id, sample))

    def publish_clock(self, t: float) -> None:
        self.publish_serialized(wire.clock_bytes(t))

    def wait_acked(self, timeout: float) -> bool:
        from rclpy.duration import Duration

        return self.publisher.wait_for_all_acked(Duration(nanoseconds=int(timeout * 1e9)))


def publish_end(
    events: CountingPublisher, publishers, t: float, extra=None, ack_timeout: float = 2.0
) -> bool:
    """Publish the node's ``end`` event (time ``t``, ``extra`` fields, per-topic counts of
    what it published and of the foreign or malformed messages it rejected), then wait
    (finite) until every reliable publisher's data is acknowledged. Returns whether all were
    (a subscriber that died without unmatching makes this wait the full timeout)."""

    counts = {pub.topic.name: pub.count for pub in publishers if pub is not events}
    counts[events.topic.name] = events.count + 1  # the end event itself
    rejected = events.guard.rejected_fields()
    fields = {"t": t, **(extra or {}), **topics.end_fields(counts), **rejected}
    events.publish_record(topics.END_EVENT, fields)
    return all(pub.wait_acked(ack_timeout) for pub in publishers)
