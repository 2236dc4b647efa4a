"""Real-time mode: a 1 kHz wall-clock tick that counts and reports its late ticks."""

from __future__ import annotations

import pytest

from vines_experiment.scene import load_scene
from vines_msgs_py import topics
from vines_ros.launcher import RunPlan, run_in_process

pytestmark = [pytest.mark.ros, pytest.mark.slow]

DURATION = 3.0
TICK = 1e-3  # the plant node's default tick_period


@pytest.mark.parametrize("ros", ["events"], indirect=True)
def test_realtime_1khz_runs_in_wall_time_and_reports_late_ticks(ros, tmp_path):
    scene = load_scene("paper_experiment", [f"duration={DURATION}"])
    plan = RunPlan(scene, mode="realtime", nodes=("plant", "pll"))
    result = run_in_process(plan, context=ros.context, executor=ros.executor, timeout=60)

    (late,) = result.plant("late_ticks")
    assert late.fields["ticks"] == round(DURATION / TICK)  # every tick handed out, none dropped
    assert 0 <= late.fields["count"] <= late.fields["ticks"]
    assert late.fields["tolerance"] == TICK
    assert 0.0 <= late.fields["lateness_p50"] <= late.fields["lateness_p99"]
    assert late.fields["lateness_p99"] <= late.fields["lateness_max"]
    # the count is that of the lateness distribution: none late iff the worst is in time,
    # and at most 1 % (+1) late when the 99th percentile is within the tolerance
    assert (late.fields["count"] == 0) == (late.fields["lateness_max"] <= TICK)
    if late.fields["lateness_p99"] <= TICK:
        assert late.fields["count"] <= 0.01 * late.fields["ticks"] + 1
    # plant time follows wall time: never ahead of it, not far behind on a loaded machine
    assert result.sim_time_s == DURATION
    assert DURATION <= result.plant_wall_time_s + TICK
    assert result.plant_wall_time_s < 2.0 * DURATION  # generous: a loaded 2-core machine
    assert not result.plant("watchdog")  # the PLL answered all along
    assert len(result.plant("excitation")) >= 0.9 * DURATION * scene.pll.control_rate


@pytest.mark.parametrize("ros", ["events"], indirect=True)
def test_sim_time_at_a_real_time_factor(ros, tmp_path):
    factor, duration = 2.0, 2.0
    scene = load_scene("paper_experiment", [f"duration={duration}"])
    path = scene
    plan = RunPlan(path, mode="realtime", real_time_factor=factor, nodes=("plant", "pll"))
    assert plan.sim_time and plan.parameters("pll")["use_sim_time"]
    assert not plan.parameters("plant")["use_sim_time"]  # the plant is the clock
    result = run_in_process(plan, context=ros.context, executor=ros.executor, timeout=60)

    assert result.sim_time_s == duration
    assert duration / factor <= result.plant_wall_time_s + TICK
    assert result.plant_wall_time_s < 2.0 * duration / factor + 0.5
    published = topics.published_counts(result.ends["plant"])
    assert published[topics.CLOCK.name] == round(duration / TICK)  # /clock at every tick
    (late,) = result.plant("late_ticks")
    assert late.fields["ticks"] == round(duration / TICK)
