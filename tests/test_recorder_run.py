"""The analyzer node records a lock-step-paced run completely, and its live analysis equals
the replay of its bag (vines_ros.recorder, analyzer_node, bag; vines_cli.backbone)."""

from __future__ import annotations

import contextlib
import io
import json
import math

import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.parameter import Parameter
from rclpy.serialization import deserialize_message

from benchmarks.recorder_workload import (
    WORKLOAD_RUN_ID,
    RunPublisher,
    default_run,
    run_messages,
)
from vines_msgs_py import topics
from vines_ros.analyzer_node import AnalyzerNode
from vines_ros.bag import CDR_VIEWS, bag_log_time_clock, open_bag, read_raw_messages
from vines_ros.qos import qos

pytestmark = pytest.mark.ros


@pytest.fixture(scope="module")
def messages():
    result, description = default_run(decay_duration=2.0, sample_rate=500.0)
    return run_messages(result, description)


def record(ros, messages, bag_dir) -> AnalyzerNode:
    import rclpy

    # the run id as `vines run` gives it (else samples that overtake the description, from
    # which the analyzer would adopt it, are rejected)
    parameters = [
        Parameter("record_dir", value=str(bag_dir)),
        Parameter("run_id", value=WORKLOAD_RUN_ID),
    ]
    analyzer = ros.add(AnalyzerNode(parameters, context=ros.context))
    publisher = RunPublisher(ros.add(rclpy.create_node("fake_plant_and_pll", context=ros.context)))
    assert ros.spin_until(publisher.matched, 10.0)

    def received() -> int:  # every message that arrived, written or rejected
        return sum(c.received + c.rejected for c in analyzer.recorder.counts.values())

    publisher.publish(messages, lambda: ros.executor.spin_once(timeout_sec=0.01), received)
    assert ros.spin_until(lambda: analyzer.finished, 30.0)
    return analyzer


@pytest.mark.parametrize("ros", ["events"], indirect=True)
def test_every_published_message_is_in_the_bag_in_order(ros, messages, tmp_path):
    analyzer = record(ros, messages, tmp_path / "bag")
    expected: dict[str, list] = {}
    for topic, msg in messages:
        expected.setdefault(topic.name, []).append(msg)

    summary = analyzer.summary()
    assert summary["gaps"] == {}
    for name, sent in expected.items():
        assert summary["messages"][name] == {"received": len(sent), "published": len(sent)}

    # Compare decoded messages: rclpy leaves CDR padding bytes uninitialized.
    reader = open_bag(tmp_path / "bag")
    try:
        classes = {t.name: t.msg_class() for t in topics.ALL_TOPICS}
        recorded: dict[str, list] = {}
        for connection, _, data in reader.messages():
            msg = deserialize_message(bytes(data), classes[connection.topic])
            recorded.setdefault(connection.topic, []).append(msg)
        offered = {c.topic: c.ext.offered_qos_profiles[0] for c in reader.connections}
    finally:
        reader.close()
    assert recorded.keys() == expected.keys()
    for name, sent in expected.items():
        assert recorded[name] == sent, name
    assert offered[topics.DESCRIPTION.name].durability.name == "TRANSIENT_LOCAL"

    with (tmp_path / "bag" / "bag_0.mcap").open("rb") as stream:
        reader = make_reader(stream, validate_crcs=True, decoder_factories=[DecoderFactory()])
        decoded = [
            (channel.topic, message.log_time, msg)
            for _, channel, message, msg in reader.iter_decoded_messages(log_time_order=False)
        ]

    def samples_of(msgs) -> list[topics.JointSample]:
        return [s for m in msgs for s in topics.decode_samples(m)]

    recorded_samples = [m for name, _, m in decoded if name == topics.SAMPLES.name]
    sent_samples = [m for t, m in messages if t == topics.SAMPLES]
    assert len(recorded_samples) == len(sent_samples)
    assert samples_of(recorded_samples) == samples_of(sent_samples)
    # every sample of the 500 Hz grid from t0 = 0 to the run's end (the first control instant
    # 2 s or more after the release), in one message per control interval (t_{n-1}, t_n]
    # after the message of the sample at t0
    times = [s.t for s in samples_of(sent_samples)]
    assert times == [k / 500.0 for k in range(len(times))]
    description = topics.decode_description(messages[0][1])
    control_period = description["control_period"]
    decay = description["scene"]["end"]["decay_duration"]
    (release,) = [
        topics.decode_record(m).fields["t"]
        for t, m in messages
        if t == topics.PLL_EVENTS and topics.decode_record(m).kind == "release"
    ]
    assert release + decay <= times[-1] < release + decay + control_period
    assert [s.t for s in topics.decode_samples(sent_samples[0])] == [0.0]
    intervals = []
    for msg in sent_samples[1:]:
        t = [s.t for s in topics.decode_samples(msg)]
        n = math.ceil(t[-1] / control_period - 1e-6)
        assert (n - 1) * control_period + 1e-9 < t[0] and t[-1] <= n * control_period + 1e-9
        intervals.append(n)
    assert intervals == list(range(1, len(intervals) + 1))  # one message per interval

    # log times: a samples message's is its first sample's time, a record's its t; the
    # others' (the description), the latest of those
    stamps = [round(topics.decode_samples(m)[0].t * 1e9) for m in sent_samples]
    assert [t for name, t, _ in decoded if name == topics.SAMPLES.name] == stamps
    latest, others = 0, []
    for name, log_time, msg in decoded:
        if name == topics.SAMPLES.name:
            latest = max(latest, log_time)
        elif name in (topics.PLANT_EVENTS.name, topics.PLL_EVENTS.name) and "t" in (
            fields := topics.decode_record(msg).fields
        ):
            latest = max(latest, round(fields["t"] * 1e9))
            assert log_time == round(fields["t"] * 1e9), name
        else:
            others.append((log_time, latest))
    assert others and all(log_time == expected for log_time, expected in others)
    assert bag_log_time_clock(tmp_path / "bag") == "plant"  # the node does not use /clock


@pytest.mark.parametrize("ros", ["events"], indirect=True)
def test_live_analysis_equals_replay_of_the_bag(ros, messages, tmp_path):
    from vines_cli.main import main

    analyzer = record(ros, messages, tmp_path / "bag")
    live = analyzer.result
    assert "points" in live, live
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["backbone", str(tmp_path / "bag"), "--json"]) == 0
    replay = json.loads(out.getvalue())
    assert replay["points"] == live["points"]
    assert replay["release_time"] == live["release_time"]
    assert any(p["regime"] == "active" for p in live["points"])


def publish_samples(ros, node, n):
    """Publish ``n`` samples messages 1 ms apart (message k: the samples at k ms and at
    k + 0.5 ms) once the recorder listens."""
    publisher = node.create_publisher(
        topics.SAMPLES.msg_class(), topics.SAMPLES.name, qos(topics.SAMPLES)
    )
    assert ros.spin_until(lambda: publisher.get_subscription_count() > 0, 10.0)
    for k in range(n):
        rows = [(t, 0.0, 0.0, 0.0, 0.0, 0.0) for t in (k * 1e-3, (k + 0.5) * 1e-3)]
        publisher.publish(topics.encode_samples(rows))


def test_missing_messages_are_reported_as_gaps(ros, tmp_path):
    """The publisher says (end event counts) it sent 5 where 3 arrived: a gap of 2."""
    import rclpy

    from vines_ros.recorder import Recorder

    node = ros.add(rclpy.create_node("recorder_only", context=ros.context))
    recorder = Recorder(node, tmp_path / "bag", [topics.SAMPLES])
    publish_samples(ros, node, 3)
    count = recorder.counts[topics.SAMPLES.name]
    assert ros.spin_until(lambda: count.received == 3, 10.0)
    recorder.expect_published({topics.SAMPLES.name: 5})
    report = recorder.close()
    assert report.gaps == {topics.SAMPLES.name: 2}
    assert "3 received / 5 published  (2 MISSING)" in report.summary()
    in_bag = [
        s.t
        for m in read_raw_messages(tmp_path / "bag")
        for s in topics.decode_samples(CDR_VIEWS[m.msgtype](m.data))
    ]
    assert in_bag == [t for k in range(3) for t in (k * 1e-3, (k + 0.5) * 1e-3)]
    assert recorder.close().gaps == report.gaps  # idempotent


@pytest.mark.parametrize("ros", ["events"], indirect=True)
def test_a_foreign_message_is_rejected_counted_and_not_fatal(ros, messages, tmp_path):
    """A description without the run id (a foreign publisher's) is refused by the analyzer's
    run guard (its ``accept`` hook): not in the bag, counted, and the analysis goes on."""
    from std_msgs.msg import String

    foreign = [(topics.DESCRIPTION, String(data="this is not JSON"))]
    analyzer = record(ros, foreign + list(messages), tmp_path / "bag")
    counts = analyzer.recorder.counts[topics.DESCRIPTION.name]
    assert (counts.received, counts.rejected) == (1, 1)
    assert "points" in analyzer.result, analyzer.result
    descriptions = read_raw_messages(tmp_path / "bag", [topics.DESCRIPTION.name])
    assert len(list(descriptions)) == 1


def test_the_accept_hook_keeps_refused_messages_out_of_the_bag_and_counts_them(ros, tmp_path):
    """A message ``accept`` refuses is neither written nor tapped, and counts as rejected."""
    import rclpy

    from vines_ros.recorder import Recorder

    def even_milliseconds(topic: str, data: bytes) -> bool:
        return round(topics.raw_array_time(data) * 1e3) % 2 == 0

    tapped = []
    node = ros.add(rclpy.create_node("recorder_with_accept", context=ros.context))
    recorder = Recorder(
        node,
        tmp_path / "bag",
        [topics.SAMPLES],
        accept=even_milliseconds,
        tap=lambda topic, data: tapped.append(data),
        tapped=[topics.SAMPLES.name],
    )
    publish_samples(ros, node, 6)
    count = recorder.counts[topics.SAMPLES.name]
    assert ros.spin_until(lambda: count.received + count.rejected == 6, 10.0)
    report = recorder.close()
    assert (count.received, count.rejected) == (3, 3)
    recorded = [m.log_time_ns for m in read_raw_messages(tmp_path / "bag")]
    assert recorded == [0, 2_000_000, 4_000_000]
    assert [round(topics.raw_array_time(d) * 1e9) for d in tapped] == recorded
    assert "3 rejected (foreign or malformed)" in report.summary()
