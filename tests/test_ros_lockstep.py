"""Lock-step closed loop over ROS 2 in one process: same result as the headless loop."""

from __future__ import annotations

import argparse
import math

import pytest

from vines_cli.run import plan_for_scene
from vines_experiment.closed_loop import run_scene_loop
from vines_experiment.scene import load_scene
from vines_msgs_py import topics
from vines_msgs_py.excitation import ExcitationSegment
from vines_rig_sim.plant import ImpactPlant
from vines_ros.bag import open_bag, read_run
from vines_ros.launcher import RunPlan, run_in_process

pytestmark = pytest.mark.ros

FAST_SETTLE = ["pll.settle_tolerance=0.02", "end.decay_duration=0.5"]
"""The paper's experiment, shortened: settle at a looser tolerance, a short decay."""


def headless(scene):
    return run_scene_loop(scene)


def cli_args(**overrides) -> argparse.Namespace:
    """The ``vines run`` arguments plan_for_scene reads, with their defaults."""
    values = {"record": None, "mode": "lockstep", "real_time_factor": 1.0}
    return argparse.Namespace(
        **{**values, "watchdog_timeout": None, "realtime_priority": None, **overrides}
    )


def ros_run(ros, tmp_path, scene):
    """``vines run`` in this test's ROS world: the nodes ``plan_for_scene`` chooses."""
    plan = plan_for_scene(scene, cli_args())
    return run_in_process(plan, context=ros.context, executor=ros.executor, timeout=60)


def test_a_scene_starts_only_the_nodes_it_needs(tmp_path):
    pll = load_scene("paper_experiment")
    free = load_scene("paper_experiment", ["excitation={mode: free}", "pll="])
    assert plan_for_scene(pll, cli_args()).nodes == ("plant", "pll")
    assert plan_for_scene(free, cli_args()).nodes == ("plant",)  # free decay: no PLL
    recorded = plan_for_scene(free, cli_args(record=str(tmp_path / "bag")))
    assert recorded.nodes == ("plant", "analyzer")
    # without a recorder nobody waits for samples, so the plant serializes none
    assert topics.SAMPLES.name not in plan_for_scene(pll, cli_args()).wait_for("plant")
    assert recorded.wait_for("plant")[topics.SAMPLES.name] == 1


@pytest.mark.parametrize("ros", ["events", "single"], indirect=True)
def test_lockstep_locks_releases_at_zero_crossing_and_equals_headless(ros, tmp_path):
    scene = load_scene("paper_experiment", FAST_SETTLE)
    result = ros_run(ros, tmp_path, scene)
    reference = headless(scene)

    # the PLL locked and released, at the same control instants as without ROS
    for kind in ("lock", "settle", "release"):
        assert result.pll(kind) is not None, kind
        assert result.pll(kind).fields["t"] == reference.event(kind).t, kind
    assert result.pll("cannot_lock") is None

    # same impacts, bit for bit (same cores, same calls, float64 on the wire)
    impacts = result.plant("impact")
    expected = [e for e in reference.plant_events if e.type == "impact"]
    assert len(impacts) == len(expected) > 100
    for got, want in zip(impacts, expected, strict=True):
        assert got.fields["t"] == want.t
        assert got.fields["rel_vel_after"] == want.rel_vel_after
        assert got.fields["state.q1"] == want.state.q1
    assert result.sim_time_s == reference.t_end

    # one measurement and one command per control step; no sample built for nobody
    published = topics.published_counts(result.ends["plant"])
    assert published[topics.MEASUREMENT.name] == reference.control_steps
    assert (
        topics.published_counts(result.ends["pll"])[topics.COMMAND.name] == reference.control_steps
    )
    assert published[topics.SAMPLES.name] == published[topics.TRUE_SAMPLES.name] == 0

    # the drive is switched off exactly at a zero crossing of the segment it ends
    fields = ("t_start", "amplitude", "phase", "omega")
    segments = [
        ExcitationSegment(*(r.fields[f"segment.{k}"] for k in fields))
        for r in result.plant("excitation")
    ]
    release_time = result.pll("release").fields["t"]
    off = next(i for i, s in enumerate(segments) if s.amplitude == 0.0)
    assert segments[off].t_start == release_time
    driving = segments[off - 1]
    # between control instants, within half a period of the last drive segment
    rate = scene.pll.control_rate
    assert release_time != scene.t0 + round((release_time - scene.t0) * rate) / rate
    assert driving.t_start < release_time <= driving.t_start + math.pi / driving.omega
    assert abs(driving.value(release_time)) <= 1e-9 * driving.amplitude
    assert math.cos(driving.phase_at(release_time)) ** 2 == pytest.approx(1.0, abs=1e-12)


def test_cannot_lock_over_ros(ros, tmp_path):
    scene = load_scene("pll_cannot_lock", ["duration=20.0"])
    result = ros_run(ros, tmp_path, scene)
    reference = headless(scene)
    summary = result.summary()
    assert summary["cannot_lock"] and reference.event("cannot_lock") is not None
    assert summary["lock_time"] is None
    assert summary["cannot_lock_reason"]
    assert result.pll("cannot_lock").fields["t"] == reference.event("cannot_lock").t


def test_record_hook_starts_the_analyzer_before_the_plant_publishes(ros, tmp_path):
    scene = load_scene("paper_experiment", [*FAST_SETTLE, "output.sample_rate=200.0"])
    path = scene
    bag = tmp_path / "bag"
    plan = RunPlan(path, nodes=("plant", "pll", "analyzer"), record_dir=bag)
    result = run_in_process(plan, context=ros.context, executor=ros.executor, timeout=60)
    recording = result.analyzer_summary
    assert (bag / "metadata.yaml").is_file()
    assert not recording["gaps"]  # the handshake: nothing published before it subscribed
    counts = recording["messages"]
    published = topics.published_counts(result.ends["plant"])
    for topic, count in published.items():
        assert counts[topic]["received"] == count, topic
    # one samples message per control interval and one for t0, every sample in them
    intervals = round((result.sim_time_s - scene.t0) * scene.pll.control_rate)
    assert counts[topics.SAMPLES.name]["received"] == 1 + intervals
    samples = round((result.sim_time_s - scene.t0) * scene.sample_rate) + 1  # t0 included
    times = read_run(bag).sample_values()[:, 0]
    assert times.tolist() == [scene.t0 + k / scene.sample_rate for k in range(samples)]
    assert recording["backbone"]["points"]


def test_free_decay_starts_no_pll_and_equals_the_headless_plant(ros, tmp_path):
    scene = load_scene(
        "paper_experiment",
        ["excitation={mode: free}", "pll=", "duration=2.0", "output.sample_rate=0"],
    )
    result = ros_run(ros, tmp_path, scene)
    assert "pll" not in result.ends and result.pll_events == []
    plant = ImpactPlant(scene.rig, scene.initial_state, scene.t0)
    plant.advance_to(scene.t0 + scene.duration)  # one call: the flow does not depend on steps
    expected = [e for e in plant.pop_events() if e.type == "impact"]
    impacts = result.plant("impact")
    assert len(impacts) == len(expected) > 10
    assert [r.fields["t"] for r in impacts] == [e.t for e in expected]
    assert result.sim_time_s == scene.t0 + scene.duration
    published = topics.published_counts(result.ends["plant"])
    assert published[topics.CLOCK.name] == 0  # nobody follows /clock: none is built
    assert published[topics.MEASUREMENT.name] == 0  # no controller: no lock-step token


def test_a_recorded_free_decay_publishes_the_measurement_at_every_control_instant(ros, tmp_path):
    """Without a PLL nobody needs the lock-step token, but the recorder subscribes to the
    control-rate JointState (live plots): the plant then publishes it after every control
    interval, the state at t_n, beside the samples."""
    scene = load_scene("paper_experiment", ["excitation={mode: free}", "pll=", "duration=1.0"])
    bag = tmp_path / "bag"
    plan = RunPlan(scene, nodes=("plant", "analyzer"), record_dir=bag)
    result = run_in_process(plan, context=ros.context, executor=ros.executor, timeout=60)
    assert not result.analyzer_summary["gaps"]
    reader = open_bag(bag)
    try:
        measurements = [
            topics.decode_state(reader.deserialize(raw, c.msgtype))
            for c, _, raw in reader.messages()
            if c.topic == topics.MEASUREMENT.name
        ]
    finally:
        reader.close()
    run = read_run(bag)
    control_period = run.description["control_period"]  # the plant's grid, without a PLL
    n = round(scene.duration / control_period)
    assert topics.published_counts(result.ends["plant"])[topics.MEASUREMENT.name] == n
    expected_t = [scene.t0 + k * control_period for k in range(1, n + 1)]
    assert [m.t for m in measurements] == pytest.approx(expected_t, rel=0, abs=1e-9)
    values = run.sample_values()
    on_instants = {round(row[0] * scene.sample_rate): row for row in values}
    for m in measurements:  # the samples at the control instants are the same states
        row = on_instants[round(m.t * scene.sample_rate)]
        assert m.q1 == pytest.approx(row[1], rel=1e-12, abs=1e-15)
        assert m.q2 == pytest.approx(row[3], rel=1e-12, abs=1e-15)
