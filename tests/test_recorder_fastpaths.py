"""The recording and replay fast paths give exactly what the full parses give: the run-id
check (``RunGuard.accepts_raw``), a record's own time (``topics.raw_array_time``), the log
time of a stamped message (``LogTimes``) and the bulk decoding of state samples
(``cdr_views.decode_states``), on real messages and on every one-byte change and cut of them."""

from __future__ import annotations

import random

import numpy as np
import pytest
from rclpy.serialization import serialize_message

from vines_msgs_py import cdr, topics
from vines_msgs_py.excitation import ExcitationSegment
from vines_msgs_py.state_cdr import serialize_states
from vines_ros.bag.cdr_views import JointStateDecoder, decode_states
from vines_ros.recorder import LogTimes, own_time_ns
from vines_ros.run_guard import RunGuard

RUN = "0123456789abcdef"
SAMPLE = topics.JointSample(0.25, 1e-3, 0.1, -1e-3, 0.2, 3.0)
MESSAGES = {
    topics.STATE: lambda: topics.encode_state(SAMPLE),
    topics.PLANT_EVENTS: lambda: topics.encode_record("impact", {"t": 1.0, "wall": -1.0}),
    topics.COMMAND: lambda: topics.encode_command(0.5, [ExcitationSegment(0.5, 1e-3, 0.0, 6.0)]),
    topics.PLL_STATUS: lambda: topics.encode_status(2.5, "locked", {"sigma_c": 0.1}),
}


def _slow_array_time(data: bytes) -> float | None:
    """raw_array_time through the CdrReader path (what the fast path must equal)."""
    try:
        reader = cdr.CdrReader(data)
        labels = []
        for _ in range(reader.count(12)):
            labels.append(reader.string_bytes())
            reader.take(8, 4)
        reader.uint32()
        values = reader.float64s()
    except ValueError:
        return None
    if not values or len(labels) != 3 or not labels[0].startswith(b"run="):
        return None
    if labels[1] == b"segment" or labels[2].split(b",", 1)[0] == b"t":
        return values[0]
    return None


def _variants(data: bytes, seed: int) -> list[bytes]:
    rng = random.Random(seed)
    out = [data, data[:-1], data + b"\0"]
    out += [data[:n] for n in range(0, len(data), 3)]
    for i in range(len(data)):
        for value in (0, 0xFF, rng.randrange(256), data[i] ^ 1):
            out.append(data[:i] + bytes([value]) + data[i + 1 :])
    return out


@pytest.fixture(scope="module")
def tagged() -> dict[topics.Topic, bytes]:
    return {t: serialize_message(topics.tag_run(make(), RUN)) for t, make in MESSAGES.items()}


def test_run_id_fast_path_agrees_with_the_parse(tagged):
    for topic, data in tagged.items():
        for variant in _variants(data, 1):
            expected = topics.raw_run_id(topic.type_name, variant) == RUN
            assert RunGuard(RUN).accepts_raw(topic, variant) is expected, (topic.name, variant)


def test_run_id_fast_path_follows_an_adopted_id(tagged):
    guard = RunGuard("")
    assert not guard.accepts_raw(topics.STATE, tagged[topics.STATE])
    guard.run_id = RUN
    assert guard.accepts_raw(topics.STATE, tagged[topics.STATE])
    guard.run_id = "other"
    assert not guard.accepts_raw(topics.STATE, tagged[topics.STATE])


def test_record_time_fast_path_agrees_with_the_parse(tagged):
    for topic in (topics.PLANT_EVENTS, topics.COMMAND):
        data = tagged[topic]
        assert topics.raw_array_time(data) == (1.0 if topic is topics.PLANT_EVENTS else 0.5)
        for variant in _variants(data, 2):
            assert topics.raw_array_time(variant) == _slow_array_time(variant), variant


def test_stamped_log_time_fast_path_agrees(tagged):
    for topic in (topics.STATE, topics.PLL_STATUS):
        for variant in _variants(tagged[topic], 3):
            own = own_time_ns(variant)
            if own is not None:
                assert LogTimes()(topic, variant) == own


def test_bulk_state_decoding_equals_one_by_one():
    rng = np.random.default_rng(7)
    n = 500
    t = 0.5 + np.arange(n) / 1000.0
    columns = [rng.normal(size=n) for _ in range(5)]
    messages = serialize_states(RUN, t, *columns)
    messages[3] = serialize_message(topics.tag_run(topics.encode_state(SAMPLE), RUN))
    one_by_one = JointStateDecoder()
    expected = np.array([topics.decode_state(one_by_one(m)) for m in messages], dtype=float)
    values = decode_states(messages, JointStateDecoder())
    assert values is not None
    np.testing.assert_array_equal(values, expected)
    # another layout (another run id, so another length) among them: no bulk decoding
    messages[10] = serialize_states("r", t[:1], *(c[:1] for c in columns))[0]
    assert decode_states(messages, JointStateDecoder()) is None
