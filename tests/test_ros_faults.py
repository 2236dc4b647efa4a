"""Faults and intruders: foreign publishers on every topic, nodes that die or stall, a killed
``vines run``, two runs on one domain. Every outcome is clean and loud (issue 12)."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path

import pytest
from conftest import kill_session, processes_in_session, vines_command

from vines_experiment.closed_loop import run_scene_loop
from vines_experiment.scene import load_scene
from vines_msgs_py import topics
from vines_msgs_py.excitation import ExcitationSegment
from vines_ros.launcher import RunPlan, RunResult, make_monitor, run_in_process
from vines_ros.shm import clean_dead_shared_memory

pytestmark = pytest.mark.ros

SHORT = ["duration=1.5"]
INTRUDER = "intruder"


def intruder_messages() -> dict[topics.Topic, list]:
    """What a stranger on the domain might publish on each topic the rig listens to: empty
    or malformed messages, and well-formed ones carrying another run id (an ``end`` record,
    a command 72x the PLL's amplitude at the current instant, a measurement, samples)."""
    Array = topics.COMMAND.msg_class()
    loud = [ExcitationSegment(0.0, 0.05, 0.0, 6.0)]
    sample = topics.JointSample(0.0, 1.0, 0.0, 0.0, 0.0, 0.0)
    forged_end = topics.encode_record(topics.END_EVENT, topics.end_fields({"x": 1}))
    return {
        topics.COMMAND: [
            Array(),
            topics.tag_run(topics.encode_command(0.0, loud), INTRUDER),
            topics.encode_command(0.0, loud),  # the empty run id of an encoder
        ],
        topics.PLANT_EVENTS: [Array(), topics.tag_run(forged_end, INTRUDER), forged_end],
        topics.PLL_EVENTS: [topics.tag_run(forged_end, INTRUDER)],
        topics.MEASUREMENT: [topics.tag_run(topics.encode_state(sample), INTRUDER)],
        topics.SAMPLES: [topics.tag_run(topics.encode_samples([sample, sample]), INTRUDER)],
    }


def add_intruder(ros, period: float = 0.01):
    """A node that publishes every intruder message every ``period`` s of wall time (a
    flood much faster than this can make keep-last readers drop the run's own messages: a
    denial of service that run ids do not prevent, docs/interfaces.md)."""
    from rclpy.clock import Clock, ClockType
    from rclpy.node import Node

    from vines_ros.qos import qos

    node = ros.add(Node("intruder", context=ros.context))
    messages = intruder_messages()
    publishers = {t: node.create_publisher(t.msg_class(), t.name, qos(t)) for t in messages}
    sent = {"count": 0}

    def publish_all() -> None:
        for topic, msgs in messages.items():
            for msg in msgs:
                publishers[topic].publish(msg)
        sent["count"] += 1

    node.create_timer(period, publish_all, clock=Clock(clock_type=ClockType.STEADY_TIME))
    return sent


def test_intruders_are_ignored_and_counted(ros):
    """A lock-step run with a stranger publishing on every topic equals the headless run;
    each node counts what it dropped."""
    scene = load_scene("paper_experiment", SHORT)
    sent = add_intruder(ros)
    plan = RunPlan(scene, nodes=("plant", "pll"))
    result = run_in_process(plan, context=ros.context, executor=ros.executor, timeout=60)
    reference = run_scene_loop(scene)

    assert sent["count"] > 10
    impacts = result.plant("impact")
    expected = [e for e in reference.plant_events if e.type == "impact"]
    assert [r.fields["t"] for r in impacts] == [e.t for e in expected]
    assert result.sim_time_s == reference.t_end  # the forged end records ended nothing
    rejected = result.rejected_by_node()
    assert rejected["plant"][topics.COMMAND.name] > 0
    assert rejected["pll"][topics.MEASUREMENT.name] > 0
    assert rejected["pll"][topics.PLANT_EVENTS.name] > 0
    assert rejected["monitor"][topics.PLANT_EVENTS.name] > 0
    assert rejected["monitor"][topics.PLL_EVENTS.name] > 0


def test_intruders_never_reach_the_bag(ros, tmp_path):
    """Recorded with a stranger on the domain: the bag holds exactly the run's own messages
    (every samples message the plant published, none of the intruder's); the rest is counted."""
    from vines_ros.bag import read_raw_messages, read_run

    scene = load_scene("paper_experiment", SHORT)
    add_intruder(ros)
    plan = RunPlan(scene, nodes=("plant", "pll", "analyzer"), record_dir=tmp_path / "bag")
    result = run_in_process(plan, context=ros.context, executor=ros.executor, timeout=60)
    analyzer = result.analyzer_summary
    assert analyzer["gaps"] == {}
    published = topics.published_counts(result.ends["plant"])
    recorded = list(read_raw_messages(tmp_path / "bag", [topics.SAMPLES.name]))
    assert len(recorded) == published[topics.SAMPLES.name] > 100
    # every sample of the scene's grid, none of the intruder's (q1 = 1 m)
    samples = read_run(tmp_path / "bag").samples
    n = round(scene.duration * scene.sample_rate) + 1
    assert [s.t for s in samples] == [scene.t0 + k / scene.sample_rate for k in range(n)]
    assert n > 1000 and all(s.q1 != 1.0 for s in samples)
    for topic in (topics.SAMPLES, topics.COMMAND, topics.PLANT_EVENTS, topics.MEASUREMENT):
        assert analyzer["rejected"][topic.name] > 0, topic.name


def test_a_run_without_answers_stalls_loudly(ros):
    """Lock-step plant whose controller never answers: it fails after stall_timeout."""
    from vines_ros.plant_node import PlantNode
    from vines_ros.qos import qos

    scene = load_scene("paper_experiment", SHORT)
    plan = RunPlan(scene, nodes=("plant", "pll"))
    params = {**plan.parameters("plant"), "stall_timeout": 0.5, "wait_for": [""]}
    from rclpy.node import Node
    from rclpy.parameter import Parameter

    mute = ros.add(Node("mute_pll", context=ros.context))  # a command publisher, silent
    mute.create_publisher(topics.COMMAND.msg_class(), topics.COMMAND.name, qos(topics.COMMAND))
    plant = ros.add(
        PlantNode([Parameter(k, value=v) for k, v in params.items()], context=ros.context)
    )
    start = time.monotonic()
    assert ros.spin_until(lambda: plant.finished, 10.0)
    assert plant.exit_code == 2
    assert time.monotonic() - start < 5.0


def spawn_run(ros, *args: str) -> subprocess.Popen:
    command = vines_command("run", "--processes", *args)
    return subprocess.Popen(
        [*command, "--domain-id", str(ros.domain_id)],
        env=ros.env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )


def child_pid(session_id: int, module: str) -> int:
    for pid in processes_in_session(session_id):
        try:
            if module in Path(f"/proc/{pid}/cmdline").read_bytes().decode():
                return pid
        except OSError:
            continue
    raise AssertionError(f"no {module} process in session {session_id}")


def watch(ros) -> RunResult:
    result = RunResult()
    ros.add(make_monitor(ros.context, result, None, watch_clock=False))
    return result


@pytest.mark.slow
@pytest.mark.parametrize(
    "role, sig",
    [("pll", signal.SIGTERM), ("pll", signal.SIGKILL), ("analyzer", signal.SIGTERM)],
)
def test_a_node_that_dies_ends_the_run_loudly(ros, tmp_path, role, sig):
    """A node stopped by a signal mid-run (lock-step: without the PLL the plant would wait
    forever; without the recorder the data is lost): the run ends within seconds, naming it,
    with exit code 1; nothing is left running. A recorder stopped early leaves a bag that is
    intact but says that the run in it is incomplete."""
    result = watch(ros)
    bag = tmp_path / "bag"
    proc = spawn_run(ros, "--set", "duration=60.0", "--timeout", "120", "--record", str(bag))
    try:
        assert ros.spin_until(lambda: len(result.plant_events) > 100, 30.0), "never started"
        os.kill(child_pid(proc.pid, f"vines_ros.{role}_node"), sig)
        start = time.monotonic()
        _, err = proc.communicate(timeout=30)
        elapsed = time.monotonic() - start
        deadline = time.monotonic() + 10
        while processes_in_session(proc.pid) and time.monotonic() < deadline:
            time.sleep(0.1)
        orphans = processes_in_session(proc.pid)
    finally:
        kill_session(proc.pid)
        proc.wait(timeout=10)
        clean_dead_shared_memory()
    assert proc.returncode == 1, err
    assert "Traceback" not in err, err
    (line,) = [x for x in err.splitlines() if x.startswith("vines run: error:")]
    assert role in line and "ended before the run did" in line
    assert signal.Signals(sig).name in line
    assert elapsed < 15.0
    assert orphans == []
    if role == "analyzer":
        from vines_ros.bagcheck import check_bag

        check = check_bag(bag)
        assert check.intact and check.run_complete is False and not check.good


@pytest.mark.slow
def test_children_die_with_a_killed_vines_run(ros):
    result = watch(ros)
    proc = spawn_run(ros, "--mode", "realtime", "--set", "duration=60.0")
    try:
        assert ros.spin_until(lambda: len(result.plant_events) > 50, 30.0), "never started"
        children = [p for p in processes_in_session(proc.pid) if p != proc.pid]
        assert len(children) == 2
        proc.kill()
        proc.wait(timeout=10)
        deadline = time.monotonic() + 10
        while processes_in_session(proc.pid) and time.monotonic() < deadline:
            time.sleep(0.1)
        orphans = processes_in_session(proc.pid)
        # the plant's teardown switched the drive off at a zero crossing before it went
        ros.spin_until(lambda: bool(result.plant("teardown")), 5.0)
    finally:
        kill_session(proc.pid)
        clean_dead_shared_memory()  # the SIGKILLed launcher's own segments
    assert orphans == []
    (teardown,) = result.plant("teardown")
    segments = [
        ExcitationSegment(*(r.fields[f"segment.{k}"] for k in topics.SEGMENT_FIELDS))
        for r in result.plant("excitation")
    ]
    assert segments[-1].amplitude == 0.0
    assert segments[-1].t_start == teardown.fields["switch_off"]
    driving = next(s for s in reversed(segments) if s.amplitude != 0.0)
    assert abs(driving.value(teardown.fields["switch_off"])) <= 1e-9 * driving.amplitude


def test_a_second_run_on_a_reserved_domain_is_refused(tmp_path):
    """An explicit domain id held by another run: one line, exit 2, nothing started."""
    from vines_ros.domain import reserve_domain_id

    with reserve_domain_id() as held:
        env = {k: v for k, v in os.environ.items() if k != "VINES_DOMAIN_RESERVED"}
        for how in (["--domain-id", str(held.domain_id)], []):
            run_env = env if how else {**env, "ROS_DOMAIN_ID": str(held.domain_id)}
            done = subprocess.run(
                [*vines_command("run", "--set", "duration=0.1"), *how],
                env=run_env,
                capture_output=True,
                text=True,
                timeout=60,
            )
            assert done.returncode == 2
            lines = done.stderr.strip().splitlines()
            assert len(lines) == 1 and "in use by another vines run" in lines[0]


@pytest.mark.parametrize(
    "args, env, message",
    [
        ([], {"ROS_DOMAIN_ID": "abc"}, "$ROS_DOMAIN_ID must be an integer"),
        (["--domain-id", "233"], {}, "--domain-id must lie in 0-232"),
        (["--domain-id", "x"], {}, "--domain-id must be an integer"),
        (["--record", ""], {}, "--record needs a directory path"),
        (["--timeout", "nan"], {}, "--timeout must be finite"),
        (["--timeout", "0"], {}, "--timeout must be > 0"),
        (["--watchdog-timeout", "nan"], {}, "--watchdog-timeout must be finite"),
        (["--watchdog-timeout", "-1"], {}, "--watchdog-timeout must be >= 0"),
        (["--real-time-factor", "inf"], {}, "--real-time-factor must be finite"),
        (["--realtime-priority", "100"], {}, "--realtime-priority must lie in 0-99"),
    ],
)
def test_bad_run_arguments_are_one_line_and_exit_2(args, env, message, monkeypatch, capsys):
    from vines_cli.main import main

    for name, value in env.items():
        monkeypatch.setenv(name, value)
    assert main(["run", "--set", "duration=0.1", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err


def test_domain_zero_is_honoured(monkeypatch):
    from vines_cli.run import reserve_run_domain

    monkeypatch.delenv("ROS_DOMAIN_ID", raising=False)
    with reserve_run_domain("0") as reservation:
        assert reservation.domain_id == 0
    monkeypatch.setenv("ROS_DOMAIN_ID", "0")
    with reserve_run_domain(None) as reservation:
        assert reservation.domain_id == 0
