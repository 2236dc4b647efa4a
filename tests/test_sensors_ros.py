"""The measurement chain over ROS 2 lock-step (docs/sensors.md): the same seed gives the same
noise as the headless run, bit for bit (so the same impacts and PLL events), and the bag holds
the measured samples on /vines/plant/samples and the exact ones on /vines/plant/true_samples,
one message per control interval each."""

from __future__ import annotations

import numpy as np
import pytest

from vines_experiment.closed_loop import PLLController, closed_loop_step
from vines_experiment.plant_driver import PlantDriver
from vines_experiment.scene import load_scene
from vines_msgs_py import topics
from vines_msgs_py.state import Samples
from vines_ros.bag import open_bag, read_run
from vines_ros.launcher import RunPlan, run_in_process

pytestmark = [pytest.mark.ros, pytest.mark.slow]

OVERRIDES = ["pll.settle_tolerance=0.02", "end.decay_duration=0.5", "output.sample_rate=200.0"]
COLUMNS = ("q1", "q1_dot", "q2", "q2_dot")


class Recording:
    """The controller of a headless run that keeps the measurements it is given."""

    def __init__(self, scene):
        self.inner = PLLController(scene)
        self.control_period = self.inner.control_period
        self.measurements = []

    def command(self, n, state):
        self.measurements.append(state)
        return self.inner.command(n, state)


def headless(scene):
    """closed_loop_step until the end rule: measured and exact samples, measurements, events,
    and the number of samples of each step that had any (one message each over ROS)."""
    controller = Recording(scene)
    driver = PlantDriver(scene, controller.control_period)
    measured, truth, events, n = [], [], [], 0
    while True:
        step = closed_loop_step(driver, controller, n)
        measured.append(step.interval.samples)
        truth.append(step.interval.ground_truth)
        events.extend(step.interval.events)
        if step.command is None or step.end_reason:
            break
        n += 1
    blocks = [len(part) for part in measured if len(part)]
    return (Samples.concatenate(measured), Samples.concatenate(truth), controller, events, blocks)


def states(reader, topic):
    return [
        topics.decode_state(reader.deserialize(raw, c.msgtype))
        for c, _, raw in reader.messages()
        if c.topic == topic.name
    ]


def sample_blocks(reader, topic) -> list[list[topics.JointSample]]:
    """The samples of each message of a samples topic, in bag order."""
    return [
        topics.decode_samples(reader.deserialize(raw, c.msgtype))
        for c, _, raw in reader.messages()
        if c.topic == topic.name
    ]


def test_lockstep_noisy_run_equals_headless_and_records_the_ground_truth(ros, tmp_path):
    scene = load_scene("paper_experiment_lab", [*OVERRIDES, "sensors.seed=7"])
    bag = tmp_path / "bag"
    plan = RunPlan(scene, nodes=("plant", "pll", "analyzer"), record_dir=bag)
    result = run_in_process(plan, context=ros.context, executor=ros.executor, timeout=90)
    measured, truth, controller, events, blocks = headless(scene)
    pll = controller.inner.pll

    # the same noise: the same PLL decisions and the same impacts, bit for bit
    for kind in ("lock", "settle", "release"):
        assert result.pll(kind).fields["t"] == next(e.t for e in pll.events if e.type == kind)
    impacts = [e for e in events if e.type == "impact"]
    assert len(result.plant("impact")) == len(impacts) > 100
    for got, want in zip(result.plant("impact"), impacts, strict=True):
        assert (got.fields["t"], got.fields["state.q1"]) == (want.t, want.state.q1)

    reader = open_bag(bag)
    try:
        measured_blocks = sample_blocks(reader, topics.SAMPLES)
        truth_blocks = sample_blocks(reader, topics.TRUE_SAMPLES)
        measurement = states(reader, topics.MEASUREMENT)
    finally:
        reader.close()
    # one message per control interval (the first: the sample at t0 alone), as the steps
    assert [len(b) for b in measured_blocks] == [len(b) for b in truth_blocks] == blocks
    assert blocks[0] == 1 and sum(blocks) == len(measured) > 1000
    state = [s for block in measured_blocks for s in block]
    ground_truth = [s for block in truth_blocks for s in block]
    for name in COLUMNS:
        assert [getattr(s, name) for s in state] == getattr(measured, name).tolist(), name
        assert [getattr(s, name) for s in ground_truth] == getattr(truth, name).tolist(), name
        assert [getattr(s, name) for s in measurement] == [
            getattr(m, name) for m in controller.measurements
        ], name
    # the exact grid times, the same in both (same run id)
    assert [s.t for s in state] == [s.t for s in ground_truth] == measured.t.tolist()
    assert [s.base_force for s in state] == [s.base_force for s in ground_truth]
    assert not np.array_equal(measured.q1, truth.q1)
    published = topics.published_counts(result.ends["plant"])
    assert published[topics.TRUE_SAMPLES.name] == published[topics.SAMPLES.name] == len(blocks)
    run = read_run(bag)  # what --score extracts its reference from
    assert run.ground_truth_data().q1.tolist() == truth.q1.tolist()
    assert run.decay_data().q1.tolist() == measured.q1.tolist()
    assert not result.analyzer_summary["gaps"]


def test_an_exact_scene_publishes_no_ground_truth(ros, tmp_path):
    scene = load_scene("paper_experiment", [*OVERRIDES, "duration=1.0"])
    plan = RunPlan(scene, nodes=("plant", "pll", "analyzer"), record_dir=tmp_path / "bag")
    result = run_in_process(plan, context=ros.context, executor=ros.executor, timeout=60)
    published = topics.published_counts(result.ends["plant"])
    assert published[topics.TRUE_SAMPLES.name] == 0 < published[topics.SAMPLES.name]
