"""One process per node: discovery, lock-step across processes, shutdown, the watchdog."""

from __future__ import annotations

import json
import math
import signal
import subprocess
import time

import pytest
from conftest import kill_session, processes_in_session, vines_command

from vines_experiment.closed_loop import run_scene_loop
from vines_experiment.scene import load_scene
from vines_msgs_py.excitation import ExcitationSegment
from vines_ros.launcher import RunPlan, RunResult, make_monitor, node_command
from vines_ros.shm import clean_dead_shared_memory

pytestmark = [pytest.mark.ros, pytest.mark.slow]


def wait_gone(session_id: int, timeout: float = 10.0) -> list[int]:
    deadline = time.monotonic() + timeout
    while (alive := processes_in_session(session_id)) and time.monotonic() < deadline:
        time.sleep(0.1)
    return alive


def test_processes_lockstep_smoke(ros, no_shm_leftovers):
    command = vines_command("run", "--processes", "--set", "duration=3.0", "--json")
    proc = subprocess.Popen(
        [*command, "--timeout", "60", "--domain-id", str(ros.domain_id)],
        env=ros.env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        out, err = proc.communicate(timeout=90)
        orphans = wait_gone(proc.pid)  # before the clean-up below could hide them
    finally:
        kill_session(proc.pid)  # nothing, unless it hung
        proc.wait(timeout=10)
    assert proc.returncode == 0, err
    summary = json.loads(out.strip().splitlines()[-1])
    assert summary["sim_time_s"] == 3.0  # 300 lock-step control intervals
    scene = load_scene("paper_experiment", ["duration=3.0"])
    reference = run_scene_loop(scene)
    assert summary["impacts"] == sum(e.type == "impact" for e in reference.plant_events) > 0
    assert orphans == []


def test_sigterm_stops_every_process_cleanly(ros, no_shm_leftovers):
    result = RunResult()  # this test's monitor: it sees the run (same domain id) drive
    ros.add(make_monitor(ros.context, result, None, watch_clock=False))
    proc = subprocess.Popen(
        vines_command("run", "--processes", "--mode", "realtime", "--set", "duration=60.0"),
        env=ros.env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        # running: discovery done, the PLL drives the plant (~100 segments per second)
        assert ros.spin_until(lambda: len(result.plant_events) > 50, 30.0), "never started"
        assert len(processes_in_session(proc.pid)) == 3  # vines run, plant, PLL
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=30)
        orphans = wait_gone(proc.pid)
    finally:
        kill_session(proc.pid)  # nothing, unless something hung
        proc.wait(timeout=10)
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert "interrupted" in out
    assert "Traceback" not in err and "Exception" not in err  # stopped between callbacks
    assert orphans == []


def test_killed_pll_trips_the_watchdog_and_drive_stops_at_zero_crossing(ros, tmp_path):
    scene = load_scene("paper_experiment", ["duration=4.0"])
    plan = RunPlan(
        scene,
        mode="realtime",
        nodes=("plant", "pll"),
        watchdog_timeout=0.1,
    )
    params = plan.write_params_file(tmp_path / "params.yaml")
    result = RunResult()
    ros.add(make_monitor(ros.context, result, None, watch_clock=False))
    env = ros.env()
    pll = subprocess.Popen(node_command("pll", params), env=env, start_new_session=True)
    plant = subprocess.Popen(node_command("plant", params), env=env, start_new_session=True)
    try:
        assert ros.spin_until(lambda: len(result.plant("excitation")) > 100, 30.0)  # ~1 s driven
        pll.kill()
        pll.wait(timeout=10)
        assert ros.spin_until(lambda: "plant" in result.ends, 30.0)
        assert plant.wait(timeout=10) == 0
    finally:
        for child in (pll, plant):
            if child.poll() is None:
                child.kill()
                child.wait()
        clean_dead_shared_memory()  # the SIGKILLed PLL left its segments

    (trip,) = result.plant("watchdog")
    assert trip.fields["silence"] > 0.1
    fields = ("t_start", "amplitude", "phase", "omega")
    segments = [
        ExcitationSegment(*(r.fields[f"segment.{k}"] for k in fields))
        for r in result.plant("excitation")
    ]
    off = next(i for i, s in enumerate(segments) if s.amplitude == 0.0)
    assert segments[off].t_start == trip.fields["switch_off"] >= trip.fields["t"]
    assert all(s.amplitude == 0.0 for s in segments[off:])  # nothing restarts it
    driving = segments[off - 1]
    assert driving.amplitude > 0.0
    assert abs(driving.value(trip.fields["switch_off"])) <= 1e-9 * driving.amplitude
    assert trip.fields["switch_off"] - trip.fields["t"] <= 0.5 * (2 * math.pi / driving.omega)
