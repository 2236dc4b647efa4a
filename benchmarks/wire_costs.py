"""Per-message costs of the per-step messages: a message object built and serialized by rclpy
against the bytes of ``vines_msgs_py.wire``, and the decoding of raw bytes (rclpy's
deserializer, the CDR views, the layout-caching decoders). Medians of interleaved rounds
(results: docs/benchmarks.md, "Recorded run and replay").

    .venv/bin/python -m benchmarks.wire_costs [--repeat 7] [--n 5000]
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import numpy as np
from rclpy.serialization import deserialize_message, serialize_message

from vines_msgs_py import topics, wire
from vines_ros.bag.cdr_views import (
    ArrayDecoder,
    JointStateDecoder,
    decode_float64_multi_array,
    decode_joint_state,
)

RUN = "0123456789abcdef"
SAMPLE = topics.JointSample(1.25, 1e-3, 0.1, -2e-3, 0.2, 3.0)
EVENT = {"t": 1.0, "segment.t_start": 1.0, "segment.amplitude": 1e-4, "segment.phase": 0.3,
         "segment.omega": 55.0}  # fmt: skip
SEGMENTS = [topics.SegmentRecord(1.0, 1e-4, 0.3, 55.0)]
COLUMNS = [np.linspace(1.0, 1.009, 10)] + [np.full(10, 0.5) for _ in range(5)]


def cases() -> dict[str, Callable[[], object]]:
    record = wire.record_bytes(RUN, "excitation", EVENT)
    state = wire.state_bytes(RUN, SAMPLE)
    array_decoder, state_decoder = ArrayDecoder(), JointStateDecoder()
    array_class, state_class = topics.PLANT_EVENTS.msg_class(), topics.MEASUREMENT.msg_class()
    return {
        "record: object + rclpy": lambda: serialize_message(
            topics.tag_run(topics.encode_record("excitation", EVENT), RUN)
        ),
        "record: wire": lambda: wire.record_bytes(RUN, "excitation", EVENT),
        "command: object + rclpy": lambda: serialize_message(
            topics.tag_run(topics.encode_command(1.0, SEGMENTS, "driving"), RUN)
        ),
        "command: wire": lambda: wire.command_bytes(RUN, 1.0, SEGMENTS, "driving"),
        "measurement: object + rclpy": lambda: serialize_message(
            topics.tag_run(topics.encode_state(SAMPLE), RUN)
        ),
        "measurement: wire": lambda: wire.state_bytes(RUN, SAMPLE),
        "10 samples: 10 JointState objects + rclpy": lambda: [
            serialize_message(topics.tag_run(topics.encode_state(SAMPLE), RUN)) for _ in range(10)
        ],
        "10 samples: one wire samples message": lambda: wire.samples_bytes(RUN, COLUMNS),
        "decode record: rclpy deserialize": lambda: deserialize_message(record, array_class),
        "decode record: CDR view": lambda: decode_float64_multi_array(record),
        "decode record: ArrayDecoder": lambda: array_decoder(record),
        "decode measurement: rclpy deserialize": lambda: deserialize_message(state, state_class),
        "decode measurement: CDR view": lambda: decode_joint_state(state),
        "decode measurement: JointStateDecoder": lambda: state_decoder(state),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7)
    parser.add_argument("--n", type=int, default=5000, help="calls per timing")
    args = parser.parse_args()
    timings: dict[str, list[float]] = {}
    funcs = cases()
    for _ in range(args.repeat):
        for name, func in funcs.items():
            start = time.perf_counter()
            for _ in range(args.n):
                func()
            timings.setdefault(name, []).append((time.perf_counter() - start) / args.n)
    print("| message | µs per call (median) | min |")
    print("|---|---|---|")
    for name, values in timings.items():
        print(f"| {name} | {statistics.median(values) * 1e6:.1f} | {min(values) * 1e6:.1f} |")


if __name__ == "__main__":
    main()
