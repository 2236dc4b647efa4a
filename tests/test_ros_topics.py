"""Topic encodings: exact float64 round trips through rclpy's CDR and through rosbags."""

from __future__ import annotations

import math
from dataclasses import asdict

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.typesys import Stores, get_typestore

from vines_msgs_py import topics
from vines_msgs_py.events import ImpactEvent
from vines_msgs_py.excitation import ExcitationSegment
from vines_msgs_py.state import PlantState
from vines_ros.qos import qos

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


def through_rosbags(msg, topic: topics.Topic):
    """rclpy's serialized bytes as a bag reader decodes them (checks the CDR layout)."""
    return TYPESTORE.deserialize_cdr(serialize_message(msg), topic.type_name)


def through_rclpy(msg, topic: topics.Topic):
    return deserialize_message(serialize_message(msg), topic.msg_class())


@pytest.mark.parametrize("reader", [through_rclpy, through_rosbags])
def test_state_round_trip_keeps_every_field(reader):
    sample = topics.JointSample(12.345678901, 0.0123, -0.45, 0.0071, 1.25e-3, -3.5)
    decoded = topics.decode_state(reader(topics.encode_state(sample), topics.MEASUREMENT))
    assert decoded[1:] == sample[1:]  # float64 fields exact
    assert abs(decoded.t - sample.t) <= 0.5e-9 + 1e-15  # the stamp has ns resolution


@pytest.mark.parametrize("reader", [through_rclpy, through_rosbags])
@pytest.mark.parametrize("k", [1, 2, 10, 1000])
def test_samples_round_trip_keeps_every_value_exactly(reader, k):
    """k samples in one k x 6 message: every value float64-exact, times not rounded to ns."""
    rng = np.random.default_rng(k)
    t = 12.345678901 + np.arange(k) / 3000.0  # times off the ns grid
    rows = np.column_stack([t, *(rng.normal(scale=10.0 ** rng.integers(-8, 8), size=(5, k)))])
    msg = topics.tag_run(topics.encode_samples(rows), "0123456789abcdef")
    decoded = reader(msg, topics.SAMPLES)
    assert [(d.label, d.size, d.stride) for d in decoded.layout.dim] == [
        ("run=0123456789abcdef", 1, 6 * k),
        ("sample", k, 6 * k),
        ("t,q1,q1_dot,q2,q2_dot,base_force", 6, 6),
    ]
    assert decoded.layout.data_offset == 0
    samples = topics.decode_samples(decoded)
    assert samples == [topics.JointSample(*row) for row in rows.tolist()]
    assert topics.run_id_of(decoded) == "0123456789abcdef"
    assert topics.raw_array_time(serialize_message(msg)) == t[0]


def test_samples_need_rows_of_six_values_and_decode_only_samples():
    with pytest.raises(ValueError, match="k >= 1"):
        topics.encode_samples([])
    with pytest.raises(ValueError, match="k >= 1"):
        topics.encode_samples([(0.0, 1.0, 2.0, 3.0, 4.0)])
    with pytest.raises(ValueError, match="not a samples message"):
        topics.decode_samples(topics.encode_record("impact", {"t": 1.0}))
    with pytest.raises(ValueError, match="not a samples message"):
        topics.decode_samples(topics.encode_command(0.5, []))
    short = topics.encode_samples([SAMPLE, SAMPLE])
    short.data = short.data[:-1]
    with pytest.raises(ValueError, match="11 values for 2 samples"):
        topics.decode_samples(short)


def test_state_arrays_have_equal_length():
    msg = topics.encode_state(topics.JointSample(0.0, 1.0, 2.0, 3.0, 4.0, 5.0))
    assert len(msg.name) == len(msg.position) == len(msg.velocity) == len(msg.effort) == 2


@pytest.mark.parametrize("reader", [through_rclpy, through_rosbags])
def test_command_carries_release_time_exactly(reader):
    segment = ExcitationSegment(0.37, 5.2e-4, 1.0 + 2.0**-40, 54.7)
    # a release between control instants: its zero crossing must survive the wire bit for bit
    rest = segment.followed_by_rest(0.371)
    decoded = topics.decode_command(
        reader(topics.encode_command(0.37, [segment, rest], "released"), topics.COMMAND)
    )
    assert decoded.t_control == 0.37
    assert decoded.drive_state == "released"
    assert decoded.segments == [tuple(asdict(segment).values()), tuple(asdict(rest).values())]
    assert abs(segment.value(decoded.segments[1].t_start)) <= 1e-9 * segment.amplitude
    # the same instant rounded to a ns stamp misses the zero crossing by far more
    sec, nanosec = topics.stamp_fields(rest.t_start)
    assert abs(segment.value(sec + nanosec * 1e-9)) > 1e-9 * segment.amplitude


def test_empty_command_is_valid():
    msg = topics.encode_command(0.25, [])
    assert topics.decode_command(through_rosbags(msg, topics.COMMAND)) == (0.25, "driving", [])


@pytest.mark.parametrize("reader", [through_rclpy, through_rosbags])
def test_event_record_round_trip(reader):
    state = PlantState(0.01, -0.2, 0.025, 0.3)
    event = ImpactEvent(t=1.0 / 3.0, wall=-1, rel_vel_before=-0.5, rel_vel_after=0.325, state=state)
    fields = topics.flatten_fields(event)
    assert fields == topics.flatten_fields(asdict(event))  # dataclass or mapping alike
    assert "type" not in fields and fields["state.q2_dot"] == 0.3
    record = topics.decode_record(
        reader(topics.encode_record(event.type, fields), topics.PLANT_EVENTS)
    )
    assert record.kind == "impact"
    assert record.fields == fields
    assert record.fields["t"] == 1.0 / 3.0


def tagged(msg, run_id: str):
    return serialize_message(topics.tag_run(msg, run_id))


@pytest.mark.parametrize("run_id", ["", "a", "abc", "0123456789abcdef", "x" * 64])
def test_end_record_is_recognised_without_decoding(run_id):
    """Every run-id length (4-byte alignment of the label that follows) and other kinds."""
    end = tagged(topics.encode_record(topics.END_EVENT, {"t": 1.0}), run_id)
    assert topics.is_end_record(end, run_id)
    assert not topics.is_end_record(end, run_id + "0")
    for kind in ("impact", "endx", "en"):
        record = tagged(topics.encode_record(kind, {"t": 1.0}), run_id)
        assert not topics.is_end_record(record, run_id)


SAMPLE = topics.JointSample(0.25, 1e-3, 0.1, -1e-3, 0.2, 3.0)
TAGGED_MESSAGES = {
    "state": lambda: topics.encode_state(SAMPLE),
    "samples": lambda: topics.encode_samples([SAMPLE, SAMPLE._replace(t=0.251)]),
    "record": lambda: topics.encode_record("impact", {"t": 1.0, "wall": -1.0}),
    "command": lambda: topics.encode_command(0.5, [ExcitationSegment(0.5, 1e-3, 0.0, 6.0)]),
    "status": lambda: topics.encode_status(2.5, "locked", {"sigma_c": 0.1}),
}


@pytest.mark.parametrize("kind", sorted(TAGGED_MESSAGES))
@pytest.mark.parametrize("run_id", ["0123456789abcdef", "r", "run-id_7"])
def test_run_id_travels_in_every_tagged_message(kind, run_id):
    """Raw bytes (recorder, PLL) and decoded messages (nodes) agree on the run id."""
    msg = topics.tag_run(TAGGED_MESSAGES[kind](), run_id)
    assert topics.run_id_of(msg) == run_id
    raw = serialize_message(msg)
    type_name = f"{type(msg).__module__.split('.')[0]}/msg/{type(msg).__name__}"
    assert topics.raw_run_id(type_name, raw) == run_id
    decoded = deserialize_message(raw, type(msg))
    assert topics.run_id_of(decoded) == run_id


def test_foreign_messages_carry_no_run_id():
    """What anybody else might publish on a vines topic: no id, so a guard drops it."""
    Array = topics.message_class("std_msgs/msg/Float64MultiArray")
    JointState = topics.message_class("sensor_msgs/msg/JointState")
    empty = Array()
    assert topics.run_id_of(empty) is None
    assert topics.raw_run_id("std_msgs/msg/Float64MultiArray", serialize_message(empty)) is None
    dims = topics.message_class("std_msgs/msg/MultiArrayDimension")
    labelled = Array(data=[1.0] * 6)
    labelled.layout.dim = [dims(label="segment", size=1, stride=4)]
    assert topics.raw_run_id("std_msgs/msg/Float64MultiArray", serialize_message(labelled)) is None
    assert topics.raw_run_id("sensor_msgs/msg/JointState", serialize_message(JointState())) == ""
    for junk in (b"", b"\x00\x01", b"\x00\x01\x00\x00\xff\xff\xff\xff", bytes(range(64))):
        for type_name in ("std_msgs/msg/Float64MultiArray", "sensor_msgs/msg/JointState"):
            assert topics.raw_run_id(type_name, junk) in (None, "")
    with pytest.raises(ValueError, match="run dimension"):
        topics.decode_command(empty)
    with pytest.raises(ValueError, match="run dimension"):
        topics.decode_record(labelled)


def test_end_record_counts():
    counts = {topics.SAMPLES.name: 1234, topics.TRUE_SAMPLES.name: 1234, topics.CLOCK.name: 7}
    msg = topics.encode_record(topics.END_EVENT, topics.end_fields(counts))
    assert (
        topics.published_counts(topics.decode_record(through_rosbags(msg, topics.PLANT_EVENTS)))
        == counts
    )


def test_status_round_trip():
    msg = topics.encode_status(
        2.5, "cannot_lock", {"sigma_c": -1.0 / 7.0}, level=2, reason="no lock"
    )
    status = topics.decode_status(through_rosbags(msg, topics.PLL_STATUS))
    assert status == ("cannot_lock", {"t": 2.5, "sigma_c": -1.0 / 7.0}, "no lock", "")
    msg = topics.encode_status(3.0, "released", {}, level=1, regime="4ipp")
    assert topics.decode_status(through_rosbags(msg, topics.PLL_STATUS)).regime == "4ipp"


def test_description_round_trip():
    description = {
        "rig": {"M": 3.807, "b": 0.015},
        "scene": {"duration": 0.1 + 0.2},
        "nodes": ["plant"],
    }
    msg = topics.encode_description(description)
    assert topics.decode_description(through_rosbags(msg, topics.DESCRIPTION)) == description
    with pytest.raises(ValueError, match="scene"):
        topics.encode_description({"rig": {}})


@pytest.mark.parametrize("period", [0.01, 1e-3, 1.0 / 3.0])
@pytest.mark.parametrize("t0", [0.0, 0.25])
def test_snap_to_grid_recovers_control_instants_bit_exactly(period, t0):
    for n in (0, 1, 7, 999, 123_456):
        t_n = t0 + n * period
        msg = topics.encode_clock(t_n)
        assert topics.snap_to_grid(msg.clock, t0, period) == (n, t_n)


def test_snap_to_grid_rejects_off_grid_stamps():
    msg = topics.encode_clock(0.0123)
    with pytest.raises(ValueError, match="grid"):
        topics.snap_to_grid(msg.clock, 0.0, 0.01)


def test_stamp_fields_split():
    assert topics.stamp_fields(1.5) == (1, 500_000_000)
    assert topics.stamp_fields(2.0 - 1e-10) == (2, 0)
    assert math.isclose(topics.stamp_seconds(topics.encode_clock(7.25).clock), 7.25)


def test_all_topics_have_importable_types():
    for topic in topics.ALL_TOPICS:
        assert topic.msg_class().__name__ == topic.type_name.rsplit("/", 1)[1]
        assert qos(topic).depth == topic.depth
