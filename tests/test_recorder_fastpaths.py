"""The recording and replay fast paths give exactly what the full parses give: the run-id
check (``RunGuard.accepts_raw``), a record's own time (``topics.raw_array_time``), the log
time of a stamped message (``LogTimes``) and the decoding of repeated array layouts
(``cdr_views.ArrayDecoder``), on real messages and on every one-byte change and cut of them."""

from __future__ import annotations

import random

import pytest
from rclpy.serialization import serialize_message

from vines_msgs_py import cdr, topics, wire
from vines_msgs_py.excitation import ExcitationSegment
from vines_ros.bag.cdr_views import ArrayDecoder, decode_float64_multi_array
from vines_ros.recorder import LogTimes, own_time_ns
from vines_ros.run_guard import RunGuard

RUN = "0123456789abcdef"
SAMPLE = topics.JointSample(0.25, 1e-3, 0.1, -1e-3, 0.2, 3.0)
MESSAGES = {
    topics.MEASUREMENT: lambda: topics.encode_state(SAMPLE),
    topics.SAMPLES: lambda: topics.encode_samples([SAMPLE, SAMPLE._replace(t=0.251)]),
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
    assert not guard.accepts_raw(topics.SAMPLES, tagged[topics.SAMPLES])
    guard.run_id = RUN
    assert guard.accepts_raw(topics.SAMPLES, tagged[topics.SAMPLES])
    guard.run_id = "other"
    assert not guard.accepts_raw(topics.SAMPLES, tagged[topics.SAMPLES])


def test_record_time_fast_path_agrees_with_the_parse(tagged):
    expected = {topics.PLANT_EVENTS: 1.0, topics.COMMAND: 0.5, topics.SAMPLES: SAMPLE.t}
    for topic, t in expected.items():
        data = tagged[topic]
        assert topics.raw_array_time(data) == t
        for variant in _variants(data, 2):
            assert topics.raw_array_time(variant) == _slow_array_time(variant), variant


def test_stamped_log_time_fast_path_agrees(tagged):
    for topic in (topics.MEASUREMENT, topics.PLL_STATUS):
        for variant in _variants(tagged[topic], 3):
            own = own_time_ns(variant)
            if own is not None:
                assert LogTimes()(topic, variant) == own


def _parsed(data: bytes):
    try:
        return decode_float64_multi_array(data)
    except ValueError as exc:
        return type(exc)


def test_repeated_array_layouts_decode_as_the_full_parse(tagged):
    """After a layout was learned, every one-byte change and cut of each array message (and
    wire's zero-padded bytes) decodes as the full parse decodes it, or fails the same way."""
    samples = wire.samples_bytes(RUN, [[SAMPLE.t, 0.251], *([x, x] for x in SAMPLE[1:])])
    arrays = [tagged[t] for t in (topics.PLANT_EVENTS, topics.COMMAND, topics.SAMPLES)]
    for data in [*arrays, samples]:
        decoder = ArrayDecoder()
        assert decoder(data) == decode_float64_multi_array(data)
        for variant in _variants(data, 4):
            try:
                got = decoder(variant)
            except ValueError as exc:
                got = type(exc)
            assert got == _parsed(variant), variant


def test_array_decoder_keeps_a_bounded_number_of_layouts():
    decoder = ArrayDecoder()
    for k in range(1, 3 * ArrayDecoder.LAYOUTS_KEPT):
        data = wire.record_bytes(RUN, "impact", {f"f{i}": float(i) for i in range(k)})
        assert topics.decode_record(decoder(data)).fields["f0"] == 0.0
    assert len(decoder._layouts) == ArrayDecoder.LAYOUTS_KEPT
