"""Every node of a run as its own process (``python -m vines_ros.<node>``); the run monitor
in this one."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from vines_ros.domain import pick_domain_id
from vines_ros.environment import ros_environment, ros_environment_applied
from vines_ros.launcher.monitor import RunResult, RunStatusLine, _expected_ends, make_monitor
from vines_ros.launcher.plan import NODE_CLASSES, START_ORDER, RunFailedError, RunPlan
from vines_ros.signals import PARENT_PID_VARIABLE, TEARDOWN, stop_signals_raise

SHUTDOWN_GRACE_S = 15.0
"""After the plant's end: how long the other nodes get to finish before SIGTERM."""


TERMINATE_GRACE_S = 5.0
"""After SIGTERM: how long a process gets before SIGKILL."""


# --- one process per node -----------------------------------------------------------------
def node_command(role: str, params_file: Path) -> list[str]:
    """``python -m <package> --ros-args --params-file FILE`` with this interpreter."""
    module = NODE_CLASSES[role][0]
    return [
        sys.executable, "-m", module,
        "--ros-args", "--params-file", str(params_file), "--log-level", "warn",
    ]  # fmt: skip


def _stop_processes(children: dict[str, subprocess.Popen]) -> list[str]:
    """SIGTERM every live child, SIGKILL what is still alive after the grace time."""
    for child in children.values():
        if child.poll() is None:
            child.terminate()
    killed = []
    deadline = time.monotonic() + TERMINATE_GRACE_S
    for role, child in children.items():
        try:
            child.wait(timeout=max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            child.kill()
            child.wait()
            killed.append(role)
    return killed


def run_processes(
    plan: RunPlan,
    *,
    timeout: float = 600.0,
    progress: RunStatusLine | None = None,
    domain_id: int | None = None,
) -> RunResult:
    """Every node as its own process; the run monitor in this one.

    A node that ends before the run does (any exit code, any signal), or fails, ends the run
    with a :class:`RunError` naming it; the others are stopped (SIGTERM, then SIGKILL), the
    shared memory of dead processes is cleaned, and every child gets SIGTERM if this process
    dies (``die_with_parent``)."""
    domain_id = pick_domain_id() if domain_id is None else domain_id
    with (
        stop_signals_raise(),
        ros_environment_applied(domain_id),
        tempfile.TemporaryDirectory(prefix="vines-run-") as params_dir,
    ):
        return _run_processes(plan, timeout, progress, domain_id, Path(params_dir))


def exit_description(code: int) -> str:
    """A child's return code in words (a negative code is the signal that killed it)."""
    if code < 0:
        return f"killed by {signal.Signals(-code).name}"
    if code > 128 and code - 128 in signal.valid_signals():
        return f"stopped by {signal.Signals(code - 128).name} (exit code {code})"
    return f"exit code {code}"


def ended_early(codes: dict[str, int | None], plant_ended: bool) -> dict[str, int]:
    """Children that ended when they should not have: with a non-zero code, or with 0
    before the plant's ``end`` record arrived (only the plant ends a run)."""
    return {
        role: code
        for role, code in codes.items()
        if code is not None and (code != 0 or (role != "plant" and not plant_ended))
    }


def _run_processes(plan, timeout, progress, domain_id, params_dir: Path) -> RunResult:
    import rclpy

    from vines_ros.spinning import make_executor, spin_until

    params_file = plan.write_params_file(params_dir / "params.yaml")
    result = RunResult()
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id)
    executor = make_executor(context, "events")
    with_analyzer = "analyzer" in plan.nodes
    monitor = make_monitor(
        context, result, progress, "pll" not in plan.nodes, with_analyzer, plan.run_id
    )
    executor.add_node(monitor)
    children: dict[str, subprocess.Popen] = {}
    try:
        env = {**ros_environment(domain_id), PARENT_PID_VARIABLE: str(os.getpid())}
        for role in START_ORDER:
            if role in plan.nodes:
                children[role] = subprocess.Popen(
                    node_command(role, params_file),
                    env=env,
                    stdin=subprocess.DEVNULL,
                    process_group=0,  # Ctrl-C reaches this process only; it stops the others
                )
        start = time.perf_counter()
        deadline, grace_deadline = time.monotonic() + timeout, math.inf
        while True:
            spin_until(executor, lambda: False, 0.05, batch=0.05)
            codes = {role: child.poll() for role, child in children.items()}
            if any(code is not None for code in codes.values()):  # the plant's end record
                spin_until(executor, lambda: "plant" in result.ends, 1.0)  # may be in flight
            early = ended_early(codes, "plant" in result.ends)
            if early:
                ended = ", ".join(f"{r} ({exit_description(c)})" for r, c in early.items())
                lost = " The bag is incomplete." if "analyzer" in early else ""
                raise RunFailedError(f"node(s) ended before the run did: {ended}.{lost}")
            if all(code == 0 for code in codes.values()):
                break
            if codes["plant"] == 0 and grace_deadline == math.inf:
                grace_deadline = time.monotonic() + SHUTDOWN_GRACE_S
            if time.monotonic() > min(deadline, grace_deadline):
                raise RunFailedError(
                    "the run did not finish in time: "
                    f"{[r for r, c in children.items() if c.poll() is None]} still running"
                )
        result.wall_time_s = time.perf_counter() - start
        spin_until(executor, lambda: _expected_ends(plan) <= set(result.ends), 5.0)
        if with_analyzer:
            spin_until(executor, lambda: result.analyzer_summary is not None, 5.0)
    except KeyboardInterrupt as stop:
        result.stop_signal = getattr(stop, "signum", signal.SIGINT)
    finally:
        with TEARDOWN:
            _teardown(children, executor, monitor, context)
    return result


def _teardown(children, executor, monitor, context) -> None:
    """Stop the children, then the monitor; remove what dead processes left in /dev/shm."""
    import rclpy

    from vines_ros.shm import clean_dead_shared_memory

    _stop_processes(children)
    executor.remove_node(monitor)
    monitor.destroy_node()
    executor.shutdown(timeout_sec=1.0)
    rclpy.shutdown(context=context)
    if any(child.returncode != 0 for child in children.values()):
        clean_dead_shared_memory()  # a process that died may leave its segments behind
