"""Stop signals and kills never leave a bag that lies (recorder.py, node_base.py, bag/,
salvage.py, bagcheck.py).

* SIGTERM or SIGINT to the analyzer process: the bag is closed and passes ``vines bag check``.
* SIGKILL: the bag is unfinished; ``vines bag salvage`` recovers all but the documented tail
  (at most one chunk) and says what it could not recover.
* A stop signal to a random node of ``vines run --processes --record`` at a random instant:
  the run stops, and its bag passes ``vines bag check`` (or, had the analyzer been killed,
  salvage recovers it). The outcome counts are printed (``pytest -s``)."""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from vines_msgs_py import topics, wire
from vines_ros.bag import (
    DEFAULT_CHUNK_BYTES,
    BrokenBagError,
    open_bag,
    read_raw_messages,
)
from vines_ros.bagcheck import check_bag
from vines_ros.qos import qos
from vines_ros.recorder import DEFAULT_FLUSH_PERIOD
from vines_ros.salvage import salvage_bag
from vines_ros.shm import clean_dead_shared_memory

pytestmark = [pytest.mark.ros]

RATE = 2000.0
"""Samples messages per second the test publishes (paced, well below the recorder's speed)."""
PER_MESSAGE = 5
"""Samples in each of the test's samples messages (a control interval's worth)."""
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
            "-p",
            f"run_id:={RUN_ID}",
        ],
        env=ros.env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


TAG = random.SystemRandom().uniform(1.0, 2.0)
"""Marks this test's samples (base_force): another test run on the same domain id must not
be mistaken for a hole or a duplicate."""
RUN_ID = "signals-test"
"""The run id the analyzer accepts (its run guard drops messages without it)."""


class SamplesPublisher:
    """Publishes samples messages at :data:`RATE`, message k holding the :data:`PER_MESSAGE`
    samples numbered by q1 = k * PER_MESSAGE + i, tagged with :data:`TAG` (base_force)."""

    def __init__(self, ros) -> None:
        import rclpy

        node = ros.add(rclpy.create_node("numbered_samples", context=ros.context))
        self.publisher = node.create_publisher(
            topics.SAMPLES.msg_class(), topics.SAMPLES.name, qos(topics.SAMPLES)
        )
        self.sent = 0  # messages

    def wait_matched(self, timeout: float) -> None:
        deadline = time.monotonic() + timeout
        while self.publisher.get_subscription_count() == 0:
            assert time.monotonic() < deadline, "the analyzer never subscribed"
            time.sleep(0.02)

    def wait_delivered(self, timeout: float) -> None:
        """Every message so far acknowledged by the analyzer's reader (reliable QoS)."""
        from rclpy.duration import Duration

        acked = self.publisher.wait_for_all_acked(Duration(nanoseconds=int(timeout * 1e9)))
        assert acked, "the analyzer did not acknowledge the samples"

    def publish_for(self, seconds: float) -> None:
        start = time.monotonic()
        while (elapsed := time.monotonic() - start) < seconds:
            while self.sent < (elapsed + 0.01) * RATE:
                self.publisher.publish(numbered_samples(self.sent))
                self.sent += 1
            time.sleep(0.005)


def numbered_samples(k: int) -> bytes:
    """The serialized samples message number ``k`` of :class:`SamplesPublisher`."""
    numbers = np.arange(k * PER_MESSAGE, (k + 1) * PER_MESSAGE, dtype=float)
    zeros = np.zeros(PER_MESSAGE)
    columns = [numbers * 1e-3, numbers, zeros, zeros, zeros, np.full(PER_MESSAGE, TAG)]
    return wire.samples_bytes(RUN_ID, columns)


def recorded_numbers(bag) -> list[int]:
    """The q1 numbers of this test's recorded samples, in bag order."""
    from rclpy.serialization import deserialize_message

    cls = topics.SAMPLES.msg_class()
    samples = [
        s
        for m in read_raw_messages(bag, [topics.SAMPLES.name])
        for s in topics.decode_samples(deserialize_message(m.data, cls))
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
        publisher = SamplesPublisher(ros)
        publisher.wait_matched(20.0)
        publisher.publish_for(1.0)
        before_quiet = publisher.sent
        publisher.wait_delivered(20.0)
        time.sleep(0.5)  # the analyzer's callbacks write what its reader acknowledged
        publisher.publish_for(0.3)
    finally:
        code, err = stop(proc, sig)
    assert code in (0, 128 + sig), err  # a clean stop (node_base: 128 + the signal's number)
    check = check_bag(bag)
    assert check.intact, check.problems
    numbers = recorded_numbers(bag)
    assert numbers == list(range(len(numbers)))  # in order, no hole
    assert len(numbers) % PER_MESSAGE == 0  # whole messages
    assert before_quiet * PER_MESSAGE <= len(numbers) <= publisher.sent * PER_MESSAGE


def test_sigkill_mid_run_then_salvage_recovers_all_but_one_chunk(ros, tmp_path):
    bag = tmp_path / "bag"
    proc = start_analyzer(ros, bag)
    try:
        publisher = SamplesPublisher(ros)
        publisher.wait_matched(20.0)
        publisher.publish_for(2.0)
        publisher.wait_delivered(20.0)  # nothing left in flight in DDS when the kill comes
    finally:
        code, _ = stop(proc, signal.SIGKILL)
        clean_dead_shared_memory()  # the SIGKILLed analyzer left its segments
    assert code == -signal.SIGKILL
    with pytest.raises(BrokenBagError, match="vines bag salvage"):
        open_bag(bag)
    assert not check_bag(bag).intact
    report = salvage_bag(bag, tmp_path / "salvaged")
    numbers = recorded_numbers(tmp_path / "salvaged")
    assert numbers == list(range(len(numbers)))
    assert len(numbers) % PER_MESSAGE == 0
    received = len(numbers) // PER_MESSAGE  # messages
    assert report.messages[topics.SAMPLES.name] >= received
    record = len(numbered_samples(0)) + MCAP_MESSAGE_OVERHEAD
    per_chunk = DEFAULT_CHUNK_BYTES // record + 1
    in_flight = int(0.25 * RATE)  # acknowledged but not yet taken by a callback (generous)
    lost = publisher.sent - received
    print(f"\nSIGKILL: {lost} of {publisher.sent} messages lost; salvage: {report.summary()}")
    assert lost <= min(per_chunk, DEFAULT_FLUSH_PERIOD * RATE) + in_flight
    assert "never closed" in report.summary()  # what the writer held in memory is named


# --- a signal to any node of a real run ----------------------------------------------------
ROLES = {"plant": "vines_ros.plant_node", "pll": "vines_ros.pll_node"}
ROLES["analyzer"] = "vines_ros.analyzer_node"


def node_processes(parent: int) -> dict[str, int]:
    """The node processes ``vines run --processes`` started: role -> pid (from /proc)."""
    found = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
            command = (entry / "cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        if int(stat.rsplit(")", 1)[1].split()[1]) != parent:
            continue
        for role, module in ROLES.items():
            if module.encode() in command:
                found[role] = int(entry.name)
    return found


def signal_trial(bag: Path, role: str, sig: int, rng: random.Random) -> str:
    """``vines run --processes --record bag`` with ``sig`` to the node ``role`` at a random
    instant once the bag exists (the handshake or the run itself); what became of the bag."""
    command = ["run", "--processes", "--record", str(bag), "--set", "duration=25"]
    run = subprocess.Popen(  # vines run reserves a free domain id itself
        [sys.executable, "-m", "vines_cli", *command],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline, children = time.monotonic() + 30.0, {}
        while time.monotonic() < deadline and run.poll() is None:
            children = node_processes(run.pid)
            if role in children and bag.exists():
                break
            time.sleep(0.02)
        time.sleep(rng.uniform(0.0, 2.0))  # the run lasts about 1.5 s of wall time
        if role in children:
            os.kill(children[role], sig)
        _, err = run.communicate(timeout=60)
    finally:
        if run.poll() is None:
            run.kill()
            run.communicate()
    name = f"{signal.Signals(sig).name} to {role}"
    if "Traceback" in err:  # stopped while importing, before its handlers: not the bag's matter
        name += " (in its start-up: a traceback)"
    if not bag.exists():  # the run stopped before the analyzer had created it
        return f"{name}: no bag (stopped before recording began)"
    check = check_bag(bag)
    if check.intact:
        return f"{name}: bag intact"
    report = salvage_bag(bag, bag.with_name(bag.name + "_salvaged"))
    assert report.dropped or report.unclosed_files, report.summary()
    return f"{name}: salvaged ({report.total} messages)"


def test_a_stop_signal_to_any_node_leaves_a_bag_that_checks_intact(tmp_path):
    rng = random.Random(int(os.environ.get("VINES_SIGNAL_SEED", "7")))
    outcomes: Counter[str] = Counter()
    signals = (signal.SIGTERM, signal.SIGINT)
    for trial in range(int(os.environ.get("VINES_SIGNAL_TRIALS", "3"))):
        role, sig = sorted(ROLES)[trial % 3], signals[trial // 3 % 2]  # each node in turn
        outcomes[signal_trial(tmp_path / f"bag{trial}", role, sig, rng)] += 1
    clean_dead_shared_memory()
    print(f"\nsignals to random nodes: {sum(outcomes.values())} trials")
    for outcome, count in sorted(outcomes.items()):
        print(f"  {count}  {outcome}")
    # SIGINT and SIGTERM are clean stops: nothing needs salvage
    assert not any("salvaged" in outcome for outcome in outcomes), outcomes
