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
    for name in (topics.STATE, topics.MEASUREMENT, topics.COMMAND, topics.CLOCK, topics.PLL_LOOP):
        assert published.get(name.name, 0) > 100, name.name
    reader = open_bag(bag)
    try:
        in_bag = Counter(c.topic for c, _, _ in reader.messages())
    finally:
        reader.close()
    assert dict(in_bag) == {t: n for t, n in published.items() if t != topics.CLOCK.name}


def test_log_times_are_the_sample_times_in_sim_time(recorded):
    """Every state sample's log time is its own stamp (one log time per sample, not one per
    control step), and the bag says the log times are sim time."""
    bag, _ = recorded
    state = [m for m in read_raw_messages(bag) if m.topic == topics.STATE.name]
    reader = open_bag(bag)
    try:
        stamps = [
            topics.stamp_nanoseconds(reader.deserialize(raw, c.msgtype).header.stamp)
            for c, _, raw in reader.messages()
            if c.topic == topics.STATE.name
        ]
    finally:
        reader.close()
    assert [m.log_time_ns for m in state] == stamps
    assert len(set(stamps)) == len(stamps) > 1000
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
    state_t = np.array([topics.decode_state(m).t for m in decoded[topics.STATE.name]])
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
