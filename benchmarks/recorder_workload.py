"""A recorded run without the plant and PLL nodes: the headless closed loop, as messages.

:func:`run_messages` turns a :func:`vines_experiment.closed_loop.run_scene_loop` result into the
messages the plant and PLL nodes publish for it (docs/interfaces.md: description, the samples
of each control interval in one message, plant and PLL events, each node's ``end`` with its
counts), encoded with ``vines_msgs_py.topics``. :class:`RunPublisher` publishes them over ROS
in time order, paced like a lock-step run (it waits until the subscribers have drained each
batch), so that the real recorder in :class:`~vines_ros.analyzer_node.AnalyzerNode` records
them.

Used by the recorder tests and benchmarks and by ``benchmarks/make_sample_bag.py``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict
from typing import Any

import numpy as np

from vines_experiment.closed_loop import ClosedLoopResult, pll_scene, run_scene_loop
from vines_experiment.end_rule import EndSettings
from vines_msgs_py import topics
from vines_msgs_py.params import TABLE1, RigParameters
from vines_msgs_py.state import PlantState, Samples
from vines_pll_node.config import PLLConfig
from vines_ros.publishing import CountingPublisher
from vines_ros.qos import qos

WORKLOAD_RUN_ID = "workload"
"""The run id of the workload's messages when the description names none (docs/interfaces.md:
every message carries its run's id; an analyzer without one adopts the description's)."""
DEFAULT_G = 1.1
"""The paper's experiment: Table 1 rig, PLL at G = 1.1 from the Fig. 9 initial conditions."""
FIG9_INITIAL = {"v": 1.3501, "w": -0.6667, "v_prime": 0.0602, "w_prime": 0.0602}
"""Normalized initial state of Fig. 9, on the SIM (from rest no impact ever happens, ERRATA)."""


def default_run(
    decay_duration: float = 3.0, sample_rate: float = 1000.0, rig: RigParameters = TABLE1
) -> tuple[ClosedLoopResult, dict[str, Any]]:
    """The default experiment headless (lock, settle, release, ``decay_duration`` s decay)."""
    config = PLLConfig()
    initial = PlantState(*rig.from_normalized_state(**FIG9_INITIAL))
    end = EndSettings(decay_duration=decay_duration)
    result = run_scene_loop(pll_scene(rig, initial, config, DEFAULT_G, 200.0, sample_rate, end=end))
    description = {
        "rig": rig.as_dict(),
        "scene": {
            "initial": {"normalized": FIG9_INITIAL},
            "excitation": {"mode": "pll", "G": DEFAULT_G},
            "end": {"decay_duration": decay_duration},
            "output": {"sample_rate": sample_rate},
            "duration": 200.0,
        },
        "mode": "lockstep",
        "real_time_factor": 1.0,
        "control_period": 1.0 / config.control_rate,
        "t0": 0.0,
        "nodes": ["plant", "pll", "analyzer"],
        "run_id": WORKLOAD_RUN_ID,
    }
    return result, description


def _record(kind: str, event: Any) -> Any:
    return topics.encode_record(kind, topics.flatten_fields(asdict(event)))


def control_intervals(t: np.ndarray, t0: float, control_period: float) -> list[slice]:
    """The samples (times ``t``, increasing) of each message as the plant publishes them: the
    sample at ``t0`` alone, then those of each control interval (t_{n-1}, t_n] with
    t_n = t0 + n * control_period (the plant's expression); intervals without a sample
    publish none."""
    t = np.asarray(t, dtype=float)
    if t.size == 0:
        return []
    n_last = int(np.ceil((t[-1] - t0) / control_period)) + 1
    instants = t0 + np.arange(n_last + 1) * control_period
    interval = np.searchsorted(instants, t, side="left")  # first n with t_n >= t
    starts = np.flatnonzero(np.diff(interval, prepend=interval[0] - 1))
    stops = [*starts[1:], t.size]
    return [slice(int(a), int(b)) for a, b in zip(starts, stops, strict=True)]


def run_messages(
    result: ClosedLoopResult,
    description: dict[str, Any],
    ground_truth: Samples | None = None,
) -> list[tuple[topics.Topic, Any]]:
    """(topic, message) in publication order; each node's ``end`` comes last. Every message
    carries the description's run id (:data:`WORKLOAD_RUN_ID` if it names none).

    The samples go out as the plant sends them: one :data:`topics.SAMPLES` message per
    control interval (:func:`control_intervals`) of the description's ``t0`` and
    ``control_period``, else of the run's PLL, else of the default PLL rate from t0 = 0.
    ``ground_truth`` (the exact states at the same times, for a scene with a measurement
    chain) adds a :data:`topics.TRUE_SAMPLES` message beside each samples message."""
    description = {"run_id": WORKLOAD_RUN_ID, **description}
    pll = getattr(result, "pll", None)
    t0 = float(description.get("t0", 0.0 if pll is None else pll.t0))
    default_period = 1.0 / PLLConfig().control_rate if pll is None else pll.Tc
    control_period = float(description.get("control_period", default_period))
    rig = RigParameters.from_mapping(description["rig"])
    timed: list[tuple[float, int, topics.Topic, Any]] = []
    segments = [e.segment for e in result.plant_events if e.type == "excitation"]
    starts = np.array([seg.t_start for seg in segments])
    samples = result.samples
    force = np.empty(len(samples.t))
    for i, t in enumerate(samples.t):
        k = int(np.searchsorted(starts, t, side="right")) - 1
        e_rate = segments[k].rate(t) if k >= 0 else 0.0
        force[i] = rig.k * samples.e[i] + rig.c * e_rate
    streams = [(topics.SAMPLES, samples)]
    if ground_truth is not None:
        if not np.array_equal(ground_truth.t, samples.t):
            raise ValueError("the ground truth must have the samples' times")
        streams.append((topics.TRUE_SAMPLES, ground_truth))
    for block in control_intervals(samples.t, t0, control_period):
        for order, (topic, values) in enumerate(streams, start=1):
            columns = [values.t, values.q1, values.q1_dot, values.q2, values.q2_dot, force]
            rows = np.column_stack([c[block] for c in columns])
            timed.append((float(samples.t[block.start]), order, topic, topics.encode_samples(rows)))
    for event in result.plant_events:
        timed.append((event.t, 0, topics.PLANT_EVENTS, _record(event.type, event)))
    for event in result.pll_events:
        timed.append((event.t, 0, topics.PLL_EVENTS, _record(event.type, event)))
    timed.sort(key=lambda item: (item[0], item[1]))
    messages = [(topics.DESCRIPTION, topics.encode_description(description))]
    messages += [(topic, msg) for _, _, topic, msg in timed]
    plant_topics = (topics.DESCRIPTION, *(topic for topic, _ in streams), topics.PLANT_EVENTS)
    for events_topic, node_topics in (
        (topics.PLANT_EVENTS, plant_topics),
        (topics.PLL_EVENTS, (topics.PLL_EVENTS,)),
    ):
        counts = {t.name: sum(1 for m in messages if m[0] == t) for t in node_topics}
        counts[events_topic.name] += 1  # the end event itself
        end = topics.encode_record(topics.END_EVENT, topics.end_fields(counts))
        messages.append((events_topic, end))
    return [(topic, topics.tag_run(msg, description["run_id"])) for topic, msg in messages]


class RunPublisher:
    """Publishes :func:`run_messages` from ``node``, ``batch`` messages at a time."""

    def __init__(self, node: Any, run_id: str = WORKLOAD_RUN_ID) -> None:
        from vines_ros.run_guard import RunGuard

        names = (
            topics.DESCRIPTION,
            topics.SAMPLES,
            topics.TRUE_SAMPLES,
            topics.PLANT_EVENTS,
            topics.PLL_EVENTS,
        )
        guard = RunGuard(run_id)  # the publishers tag what they send with its run id
        self.publishers = {t.name: CountingPublisher(node, t, guard) for t in names}

    def matched(self) -> bool:
        return all(p.publisher.get_subscription_count() > 0 for p in self.publishers.values())

    def publish(
        self,
        messages: list[tuple[topics.Topic, Any]],
        spin_once: Callable[[], None],
        received: Callable[[], int],
        batch: int = 200,
        timeout: float = 60.0,
    ) -> float:
        """Publish all, waiting after each batch until ``received()`` caught up; wall seconds."""
        start = time.perf_counter()
        deadline = time.monotonic() + timeout
        for first in range(0, len(messages), batch):
            for topic, msg in messages[first : first + batch]:
                self.publishers[topic.name].publish(msg)
            sent = min(first + batch, len(messages))
            while received() < sent:
                if time.monotonic() > deadline:
                    raise TimeoutError(f"subscribers received {received()} of {sent} messages")
                spin_once()
        return time.perf_counter() - start


def write_bag(
    messages: list[tuple[topics.Topic, Any]], path: Any, chunk_bytes: int = 64 * 1024
) -> None:
    """Write ``messages`` straight into a bag (no DDS), with the recorder's log times and
    clock (``sim``): for tests of the replay side."""
    from rclpy.serialization import serialize_message

    from vines_ros.bag import LOG_TIME_CLOCK_KEY, BagWriter
    from vines_ros.recorder import LogTimes, to_bag_qos

    log_time = LogTimes()
    clock = {LOG_TIME_CLOCK_KEY: "sim"}
    with BagWriter(path, chunk_bytes=chunk_bytes, custom_data=clock) as writer:
        connections = {}
        for topic, msg in messages:
            if topic.name not in connections:
                connections[topic.name] = writer.add_topic(
                    topic.name, topic.type_name, qos=[to_bag_qos(qos(topic))]
                )
            data = serialize_message(msg)
            writer.write(connections[topic.name], log_time(topic, data), data)
