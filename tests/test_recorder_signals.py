"""The analyzer process under SIGTERM and SIGINT (valid bag) and SIGKILL (salvage recovers
all but the documented tail: at most one chunk) (recorder.py, node.py, salvage.py)."""

from __future__ import annotations

import random
import signal
import subprocess
import sys
import time

import pytest

from vines_msgs_py import topics
from vines_ros.bagio import (
    DEFAULT_CHUNK_BYTES,
    BrokenBagError,
    open_bag,
    read_raw_messages,
)
from vines_ros.qos import qos
from vines_ros.recorder import DEFAULT_FLUSH_PERIOD
from vines_ros.salvage import salvage_bag
from vines_ros.shm import clean_dead_shared_memory

pytestmark = [pytest.mark.ros]

RATE = 2000.0
"""State messages per second the test publishes (paced, well below the recorder's speed)."""
MCAP_MESSAGE_OVERHEAD = 31
"""Opcode, record length, channel id, sequence, log and publish times of an MCAP message."""


def start_analyzer(ros, bag_dir) -> subprocess.Popen:
    return subprocess.Popen(
        [
            sys.executable,
            "-m",
            "vines_ros.analyzer_node",
            "--ros-args",
            "-p",
            f"record_dir:={bag_dir}",
        ],
        env=ros.env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


TAG = random.SystemRandom().uniform(1.0, 2.0)
"""Marks this test's samples (base_force): another test run on the same domain id must not
be mistaken for a hole or a duplicate."""


class StatePublisher:
    """Publishes state samples numbered by q1 = k at :data:`RATE`, tagged with :data:`TAG`."""

    def __init__(self, ros) -> None:
        import rclpy

        node = ros.add(rclpy.create_node("numbered_state", context=ros.context))
        self.publisher = node.create_publisher(
            topics.STATE.msg_class(), topics.STATE.name, qos(topics.STATE)
        )
        self.sent = 0

    def wait_matched(self, timeout: float) -> None:
        deadline = time.monotonic() + timeout
        while self.publisher.get_subscription_count() == 0:
            assert time.monotonic() < deadline, "the analyzer never subscribed"
            time.sleep(0.02)

    def wait_delivered(self, timeout: float) -> None:
        """Every sample so far acknowledged by the analyzer's reader (reliable QoS)."""
        from rclpy.duration import Duration

        acked = self.publisher.wait_for_all_acked(Duration(nanoseconds=int(timeout * 1e9)))
        assert acked, "the analyzer did not acknowledge the samples"

    def publish_for(self, seconds: float) -> None:
        start = time.monotonic()
        while (elapsed := time.monotonic() - start) < seconds:
            while self.sent < (elapsed + 0.01) * RATE:
                sample = topics.JointSample(self.sent * 1e-3, float(self.sent), 0.0, 0.0, 0.0, TAG)
                self.publisher.publish(topics.encode_state(sample))
                self.sent += 1
            time.sleep(0.005)


def recorded_numbers(bag) -> list[int]:
    """The q1 numbers of this test's recorded state samples, in bag order."""
    from rclpy.serialization import deserialize_message

    cls = topics.STATE.msg_class()
    samples = [
        topics.decode_state(deserialize_message(m.data, cls))
        for m in read_raw_messages(bag, [topics.STATE.name])
    ]
    return [int(s.q1) for s in samples if s.base_force == TAG]


def stop(proc: subprocess.Popen, sig: int) -> tuple[int, str]:
    """Send ``sig``; the exit code and the stderr (pipes drained, so the child never blocks
    on a full pipe)."""
    proc.send_signal(sig)
    try:
        _, err = proc.communicate(timeout=20)
        return proc.returncode, err
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_stop_signal_mid_run_leaves_a_valid_complete_bag(ros, tmp_path, no_shm_leftovers, sig):
    bag = tmp_path / "bag"
    proc = start_analyzer(ros, bag)
    try:
        publisher = StatePublisher(ros)
        publisher.wait_matched(20.0)
        publisher.publish_for(1.0)
        before_quiet = publisher.sent
        publisher.wait_delivered(20.0)
        time.sleep(0.5)  # the analyzer's callbacks write what its reader acknowledged
        publisher.publish_for(0.3)
    finally:
        code, err = stop(proc, sig)
    assert code == 0, err
    assert (bag / "metadata.yaml").is_file()
    numbers = recorded_numbers(bag)
    assert numbers == list(range(len(numbers)))  # in order, no hole
    assert before_quiet <= len(numbers) <= publisher.sent


def test_sigkill_mid_run_then_salvage_recovers_all_but_one_chunk(ros, tmp_path):
    bag = tmp_path / "bag"
    proc = start_analyzer(ros, bag)
    try:
        publisher = StatePublisher(ros)
        publisher.wait_matched(20.0)
        publisher.publish_for(2.0)
        publisher.wait_delivered(20.0)  # nothing left in flight in DDS when the kill comes
    finally:
        code, _ = stop(proc, signal.SIGKILL)
        clean_dead_shared_memory()  # the SIGKILLed analyzer left its segments
    assert code == -signal.SIGKILL
    with pytest.raises(BrokenBagError, match="vines bag salvage"):
        open_bag(bag)
    report = salvage_bag(bag, tmp_path / "salvaged")
    numbers = recorded_numbers(tmp_path / "salvaged")
    assert report.messages[topics.STATE.name] >= len(numbers)
    assert numbers == list(range(len(numbers)))
    record = len(_state_cdr()) + MCAP_MESSAGE_OVERHEAD
    per_chunk = DEFAULT_CHUNK_BYTES // record + 1
    in_flight = int(0.25 * RATE)  # acknowledged but not yet taken by a callback (generous)
    lost = publisher.sent - len(numbers)
    assert lost <= min(per_chunk, DEFAULT_FLUSH_PERIOD * RATE) + in_flight


def _state_cdr() -> bytes:
    from rclpy.serialization import serialize_message

    return serialize_message(topics.encode_state(topics.JointSample(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)))
