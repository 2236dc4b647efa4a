"""vines_msgs_py.wire builds the bytes of the per-step messages without message objects: rclpy
and rosbags deserialize them to exactly what the ``encode_*`` functions of topics.py build
(the independent reference: rclpy's own CDR code)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from rclpy.serialization import deserialize_message, serialize_message

from vines_msgs_py import topics, wire
from vines_msgs_py.excitation import DRIVE_STATES
from vines_ros.bag import jazzy_typestore

TYPESTORE = jazzy_typestore()
FAST = settings(max_examples=80, deadline=None)
run_ids = st.sampled_from(["", "a", "0123456789abcdef", "r" * 63])
finite = st.floats(allow_nan=False, allow_infinity=False, width=64)
names = st.text("abcdefghij_.", min_size=1, max_size=12)


def _same(data: bytes, reference, topic: topics.Topic) -> None:
    """``data`` deserializes (rclpy, rosbags) to ``reference``, and is as long as rclpy's."""
    assert len(data) == len(serialize_message(reference))
    assert deserialize_message(data, topic.msg_class()) == reference
    TYPESTORE.deserialize_cdr(data, topic.type_name)  # rosbags accepts it (sizes, padding)


@FAST
@given(run_ids, names, st.dictionaries(names, finite, min_size=1, max_size=9))
def test_record_bytes_are_encode_record(run_id, kind, fields):
    reference = topics.tag_run(topics.encode_record(kind, fields), run_id)
    _same(wire.record_bytes(run_id, kind, fields), reference, topics.PLANT_EVENTS)


@FAST
@given(
    run_ids,
    finite,
    st.lists(st.tuples(finite, finite, finite, finite), max_size=3),
    st.sampled_from(DRIVE_STATES),
)
def test_command_bytes_are_encode_command(run_id, t_control, rows, drive_state):
    segments = [topics.SegmentRecord(*row) for row in rows]
    reference = topics.tag_run(topics.encode_command(t_control, segments, drive_state), run_id)
    data = wire.command_bytes(run_id, t_control, segments, drive_state)
    _same(data, reference, topics.COMMAND)
    assert topics.raw_array_time(data) == t_control


@FAST
@given(run_ids, st.floats(0.0, 1e6), st.lists(finite, min_size=5, max_size=5))
def test_state_bytes_are_encode_state(run_id, t, values):
    sample = topics.JointSample(t, *values)
    reference = topics.tag_run(topics.encode_state(sample), run_id)
    _same(wire.state_bytes(run_id, sample), reference, topics.MEASUREMENT)


@FAST
@given(st.floats(0.0, 1e6))
def test_clock_bytes_are_encode_clock(t):
    _same(wire.clock_bytes(t), topics.encode_clock(t), topics.CLOCK)


@FAST
@given(run_ids, st.integers(1, 40), st.integers(0, 2**32 - 1))
def test_samples_bytes_are_encode_samples_and_decode_back(run_id, k, seed):
    rng = np.random.default_rng(seed)
    columns = [np.sort(rng.uniform(0.0, 1e4, k))] + [
        rng.normal(scale=10.0 ** rng.integers(-8, 8), size=k) for _ in range(5)
    ]
    rows = np.column_stack(columns)
    reference = topics.tag_run(topics.encode_samples(rows.tolist()), run_id)
    data = wire.samples_bytes(run_id, columns)
    _same(data, reference, topics.SAMPLES)
    decoded = topics.decode_samples(deserialize_message(data, topics.SAMPLES.msg_class()))
    np.testing.assert_array_equal(np.array(decoded), rows)  # exact: times are not rounded
    assert topics.raw_array_time(data) == columns[0][0]
    assert topics.raw_run_id(topics.SAMPLES.type_name, data) == run_id


def test_bad_input_is_refused_like_the_encoders_refuse_it():
    with pytest.raises(ValueError, match="at least one field"):
        wire.record_bytes("r", "impact", {})
    with pytest.raises(ValueError, match="','"):
        wire.record_bytes("r", "a,b", {"t": 1.0})
    with pytest.raises(ValueError, match="drive_state"):
        wire.command_bytes("r", 0.0, [], "coasting")
    with pytest.raises(ValueError, match="k >= 1"):
        wire.samples_bytes("r", [np.empty(0)] * 6)
    with pytest.raises(ValueError, match="k >= 1"):
        topics.encode_samples([])
    with pytest.raises(ValueError, match="k >= 1"):
        topics.encode_samples([[1.0, 2.0]])


def test_decode_samples_refuses_other_arrays():
    record = topics.tag_run(topics.encode_record("impact", {"t": 1.0}), "r")
    with pytest.raises(ValueError, match="not a samples message"):
        topics.decode_samples(record)
    msg = topics.tag_run(topics.encode_samples([[0.0] * 6, [1.0] * 6]), "r")
    msg.data = msg.data[:-1]
    with pytest.raises(ValueError, match="11 values for 2 samples"):
        topics.decode_samples(msg)
    assert math.isnan(topics.decode_samples(topics.encode_samples([[math.nan] * 6]))[0].t)


def test_decode_samples_refuses_a_layout_that_contradicts_its_data():
    for dim, field, value in ((2, "size", 5), (2, "stride", 5), (1, "stride", 3), (0, "stride", 7)):
        msg = topics.tag_run(topics.encode_samples([[0.0] * 6]), "r")
        setattr(msg.layout.dim[dim], field, value)
        with pytest.raises(ValueError, match=r"not k x 6|not a samples message"):
            topics.decode_samples(msg)
