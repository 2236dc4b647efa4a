"""A real lock-step run (plant and PLL nodes, ``vines run --record``) recorded completely and
in order, read back with rosbags AnyReader and with mcap + mcap-ros2-support."""

from __future__ import annotations

import json
import subprocess
import sys
from collections import Counter

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from vines_msgs_py import topics
from vines_ros.bag import bag_log_time_clock, open_bag, read_raw_messages

pytestmark = pytest.mark.ros


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """``vines run --record`` of the paper's experiment, cut at 2 s (still locking)."""
    bag = tmp_path_factory.mktemp("lockstep") / "bag"
    argv = ["run", "--record", str(bag), "--json", "--set", "duration=2.0"]
    proc = subprocess.run(  # on a free domain that `vines run` reserves
        [sys.executable, "-m", "vines_cli", *argv], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0, proc.stderr
    return bag, json.loads(proc.stdout)["analyzer"]


def test_every_published_message_is_recorded(recorded):
    """Received equals what each node says it published (its ``end`` event), per topic; the
    bag holds them all but ``/clock``, which the log times repeat."""
    bag, analyzer = recorded
    assert analyzer["gaps"] == {}
    published = {t: c["published"] for t, c in analyzer["messages"].items() if c["published"]}
    for name in (topics.SAMPLES, topics.MEASUREMENT, topics.COMMAND, topics.CLOCK, topics.PLL_LOOP):
        assert published.get(name.name, 0) > 100, name.name
    reader = open_bag(bag)
    try:
        in_bag = Counter(c.topic for c, _, _ in reader.messages())
    finally:
        reader.close()
    assert dict(in_bag) == {t: n for t, n in published.items() if t != topics.CLOCK.name}


def read_samples(bag) -> tuple[dict, list[tuple[int, list[topics.JointSample]]]]:
    """The bag's description and its samples messages as (log time, samples)."""
    reader = open_bag(bag)
    try:
        description, messages = None, []
        for c, log_time, raw in reader.messages():
            if c.topic == topics.SAMPLES.name:
                samples = topics.decode_samples(reader.deserialize(raw, c.msgtype))
                messages.append((log_time, samples))
            elif c.topic == topics.DESCRIPTION.name:
                description = topics.decode_description(reader.deserialize(raw, c.msgtype))
    finally:
        reader.close()
    return description, messages


def test_every_sample_is_recorded_one_message_per_control_interval(recorded):
    """The samples messages hold every sample of the scene's grid t0 + k / rate over its
    duration: the sample at t0 alone, then those of each control interval (t_{n-1}, t_n]."""
    bag, _ = recorded
    description, messages = read_samples(bag)
    scene = description["scene"]
    rate, t0 = scene["output"]["sample_rate"], description["t0"]
    period = description["control_period"]
    n_samples = round(scene["duration"] * rate) + 1
    times = [s.t for _, samples in messages for s in samples]
    assert times == [t0 + k / rate for k in range(n_samples)]
    assert n_samples > 1000
    assert [s.t for s in messages[0][1]] == [t0]
    intervals = round(scene["duration"] / period)
    assert len(messages) == 1 + intervals
    for n, (_, samples) in enumerate(messages[1:], start=1):
        assert all(t0 + (n - 1) * period < s.t <= t0 + n * period for s in samples), n


def test_log_times_are_the_sample_times_in_sim_time(recorded):
    """Every samples message's log time is its first sample's time (to 1 ns; one log time
    per control interval), and the bag says the log times are sim time."""
    bag, _ = recorded
    raw = [m for m in read_raw_messages(bag) if m.topic == topics.SAMPLES.name]
    _, messages = read_samples(bag)
    stamps = [round(samples[0].t * topics.NS_PER_S) for _, samples in messages]
    assert [m.log_time_ns for m in raw] == [log_time for log_time, _ in messages] == stamps
    assert len(set(stamps)) == len(stamps) > 100
    assert bag_log_time_clock(bag) == "sim"


def test_records_and_commands_are_logged_at_their_own_times(recorded):
    """An event's log time is its ``t`` field, a command's its ``t_control`` (to 1 ns)."""
    bag, _ = recorded
    reader = open_bag(bag)
    checked = 0
    try:
        for connection, log_time, raw in reader.messages():
            msg = reader.deserialize(raw, connection.msgtype)
            if connection.topic in (topics.PLANT_EVENTS.name, topics.PLL_EVENTS.name):
                t = topics.decode_record(msg).fields["t"]
            elif connection.topic == topics.COMMAND.name:
                t = topics.decode_command(msg).t_control
            else:
                continue
            assert log_time == round(t * topics.NS_PER_S), connection.topic
            checked += 1
    finally:
        reader.close()
    assert checked > 200


def test_messages_are_in_order_and_commands_answer_measurements(recorded):
    bag, _ = recorded
    reader = open_bag(bag)
    try:
        decoded: dict[str, list] = {}
        for connection, _, raw in reader.messages():
            msg = reader.deserialize(raw, connection.msgtype)
            decoded.setdefault(connection.topic, []).append(msg)
    finally:
        reader.close()
    state_t = np.array(
        [s.t for m in decoded[topics.SAMPLES.name] for s in topics.decode_samples(m)]
    )
    measured_t = [topics.decode_state(m).t for m in decoded[topics.MEASUREMENT.name]]
    answered_t = [topics.decode_command(m).t_control for m in decoded[topics.COMMAND.name]]
    assert np.all(np.diff(state_t) > 0.0)
    assert np.all(np.diff(measured_t) > 0.0)
    # lock-step: exactly one command per measurement, in order, naming its t_n (ns stamps)
    assert len(answered_t) == len(measured_t)
    np.testing.assert_allclose(answered_t, measured_t, rtol=0.0, atol=1e-9)


def test_mcap_reads_the_same_bag(recorded):
    bag, analyzer = recorded
    with next(bag.glob("*.mcap")).open("rb") as stream:
        reader = make_reader(stream, validate_crcs=True, decoder_factories=[DecoderFactory()])
        counts = Counter(channel.topic for _, channel, _, _ in reader.iter_decoded_messages())
    assert counts == Counter(
        {
            t: c["received"]
            for t, c in analyzer["messages"].items()
            if c["received"] and t != topics.CLOCK.name
        }
    )
