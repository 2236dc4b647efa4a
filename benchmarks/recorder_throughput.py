"""Recorder benchmarks: throughput (messages/s) and overhead on a lock-step run.

    .venv/bin/python -m benchmarks.recorder_throughput [--repeats 5]

1. Bag writer alone: pre-serialized samples messages (the samples of one control interval,
   :data:`SAMPLES_PER_MESSAGE` each: 1 kHz samples at a 100 Hz control rate) into
   ``BagWriter`` (zstd chunks on/off).
2. Over DDS in one process (EventsExecutor): a publisher sends N such samples messages in
   batches of 500 (it waits until each batch is drained, like lock-step pacing); the receiver
   is either a bare raw subscription that only counts, or the analyzer's :class:`Recorder`.
   The difference per message is the recorder's cost.
3. ``vines run --mode lockstep`` (the paper's experiment, one process) with and without
   ``--record``, interleaved, ``--repeats`` times each: wall time of the run, its ratio, and
   the gaps the recorder reports (must be none).

Medians over the repeats, measured side by side in one invocation; results go to
docs/benchmarks/recorder.md by hand.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from vines_msgs_py import topics, wire
from vines_ros.domain import pick_domain_id
from vines_ros.environment import apply_ros_environment
from vines_ros.qos import qos
from vines_ros.spinning import make_executor

N_MESSAGES = 20_000
BATCH = 500
SAMPLES_PER_MESSAGE = 10
"""Samples in one samples message: a 100 Hz control interval at 1 kHz."""


def samples_messages(n: int) -> list[bytes]:
    """``n`` serialized samples messages of consecutive 1 kHz samples (as the plant sends)."""
    k = SAMPLES_PER_MESSAGE
    messages = []
    for i in range(n):
        t = (i * k + np.arange(k)) * 1e-3
        columns = [
            t,
            1e-3 * t,
            np.full(k, 0.1),
            np.full(k, -1e-3),
            np.full(k, 0.2),
            np.full(k, 3.0),
        ]
        messages.append(wire.samples_bytes("bench", columns))
    return messages


def writer_rate(compress: bool, n: int = N_MESSAGES) -> float:
    """Messages/s into BagWriter (serialized bytes in, bag closed at the end)."""
    from vines_ros.bag import BagWriter

    data = samples_messages(n)
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        with BagWriter(Path(tmp) / "bag", compress=compress) as writer:
            connection = writer.add_topic(topics.SAMPLES.name, topics.SAMPLES.type_name)
            for k, raw in enumerate(data):
                writer.write(connection, k + 1, raw)
        return n / (time.perf_counter() - start)


def dds_rate(with_recorder: bool, messages: list) -> tuple[float, int]:
    """(messages/s end to end, messages lost) in one process over DDS."""
    import rclpy

    from vines_ros.recorder import Recorder

    context = rclpy.Context()
    rclpy.init(context=context, domain_id=pick_domain_id())
    executor = make_executor(context, "events")
    receiver = rclpy.create_node("receiver", context=context)
    sender = rclpy.create_node("sender", context=context)
    received = [0]
    with tempfile.TemporaryDirectory() as tmp:
        if with_recorder:
            recorder = Recorder(receiver, Path(tmp) / "bag", [topics.SAMPLES])
            count = recorder.counts[topics.SAMPLES.name]

            def total() -> int:
                return count.received
        else:
            recorder = None
            receiver.create_subscription(
                topics.SAMPLES.msg_class(),
                topics.SAMPLES.name,
                lambda _: received.__setitem__(0, received[0] + 1),
                qos(topics.SAMPLES),
                raw=True,
            )

            def total() -> int:
                return received[0]

        publisher = sender.create_publisher(
            topics.SAMPLES.msg_class(), topics.SAMPLES.name, qos(topics.SAMPLES)
        )
        executor.add_node(receiver)
        executor.add_node(sender)
        while publisher.get_subscription_count() == 0:
            executor.spin_once(timeout_sec=0.01)
        start = time.perf_counter()
        deadline = time.monotonic() + 120.0
        for first in range(0, len(messages), BATCH):
            for msg in messages[first : first + BATCH]:
                publisher.publish(msg)
            sent = min(first + BATCH, len(messages))
            while total() < sent and time.monotonic() < deadline:
                executor.spin_once(timeout_sec=0.01)
        elapsed = time.perf_counter() - start
        lost = len(messages) - total()
        if recorder is not None:
            recorder.close()
    executor.shutdown(timeout_sec=1.0)
    receiver.destroy_node()
    sender.destroy_node()
    rclpy.shutdown(context=context)
    return len(messages) / elapsed, lost


WITHOUT_BAG_WRITES = (
    "import sys; from vines_ros.bag import BagWriter; "
    "BagWriter.write = lambda self, connection, log_time, data: None; "
    "from vines_cli.main import main; sys.exit(main(sys.argv[1:]))"
)
"""``vines`` with the analyzer's subscriptions and callbacks but no bag writing."""


def lockstep_run(record_dir: Path | None, write_bag: bool = True) -> dict:
    entry = ["-m", "vines_cli"] if write_bag else ["-c", WITHOUT_BAG_WRITES]
    command = [sys.executable, *entry, "run", "--mode", "lockstep", "--json"]
    if record_dir is not None:
        command += ["--record", str(record_dir)]
    proc = subprocess.run(command, capture_output=True, text=True, timeout=600)
    if proc.returncode != 0:
        raise SystemExit(f"vines run failed:\n{proc.stderr}")
    return json.loads(proc.stdout)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    apply_ros_environment()

    print(f"1. BagWriter alone, samples messages of {SAMPLES_PER_MESSAGE} samples [msg/s]")
    for compress in (False, True):
        rates = [writer_rate(compress) for _ in range(args.repeats)]
        label = "zstd chunks" if compress else "uncompressed"
        print(f"   {label:13s} median {statistics.median(rates):9.0f}  (runs: {len(rates)})")

    print(f"2. over DDS in one process, {N_MESSAGES} samples messages in batches of {BATCH}")
    messages = samples_messages(N_MESSAGES)
    bare, recorded, lost = [], [], 0
    for _ in range(args.repeats):
        bare.append(dds_rate(False, messages)[0])
        rate, lost_now = dds_rate(True, messages)
        recorded.append(rate)
        lost += lost_now
    bare_rate, recorded_rate = statistics.median(bare), statistics.median(recorded)
    per_message_us = 1e6 * (1.0 / recorded_rate - 1.0 / bare_rate)
    print(f"   bare raw subscription median {bare_rate:9.0f} msg/s")
    print(f"   Recorder              median {recorded_rate:9.0f} msg/s, lost {lost}")
    print(f"   recorder cost per message {per_message_us:.1f} us")

    print("3. vines run --mode lockstep (paper experiment, one process) [s wall]")
    plain, subscribed, recorded_runs = [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.repeats):
            plain.append(lockstep_run(None))
            subscribed.append(lockstep_run(Path(tmp) / f"nowrite{k}", write_bag=False))
            recorded_runs.append(lockstep_run(Path(tmp) / f"bag{k}"))
    walls = [
        statistics.median(run["wall_time_s"] for run in runs)
        for runs in (plain, subscribed, recorded_runs)
    ]
    messages = statistics.median(
        sum(c["received"] for c in run["analyzer"]["messages"].values()) for run in recorded_runs
    )
    gaps = [run["analyzer"]["gaps"] for run in recorded_runs if run["analyzer"]["gaps"]]
    print(f"   no --record                          median {walls[0]:.2f} s")
    print(
        f"   --record, bag writes disabled        median {walls[1]:.2f} s"
        f"  ({walls[1] / walls[0]:.2f}x: publishing + DDS + callbacks)"
    )
    print(
        f"   --record                             median {walls[2]:.2f} s"
        f"  ({walls[2] / walls[0]:.2f}x; bag writing {walls[2] / walls[1]:.2f}x)"
    )
    print(
        f"   {messages:.0f} messages recorded, {messages / walls[2]:.0f} msg/s;"
        f" gaps: {gaps or 'none'}"
    )


if __name__ == "__main__":
    main()
