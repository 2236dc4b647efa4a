"""Shared fixtures: an isolated ROS 2 world per test, and checks for leftovers.

``ros`` gives each test its own rclpy Context on its own domain id (reserved machine-wide,
``vines_ros.domain.reserve_domain_id``: concurrent test sessions never share one) with one executor
(SingleThreadedExecutor by default, ``@pytest.mark.parametrize("ros", ["events"],
indirect=True)`` for an EventsExecutor), spun only with finite timeouts, and tears it all
down. The DDS environment (localhost discovery, the vines Fast DDS profile) is set for the
whole session before any rclpy.init, and inherited by child processes.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import pytest
from hypothesis import settings

from vines_ros.domain import reserve_domain_id
from vines_ros.environment import apply_ros_environment
from vines_ros.shm import orphan_shm_ports
from vines_ros.spinning import spin_until

REPO = Path(__file__).resolve().parents[1]
SHM = Path("/dev/shm")

apply_ros_environment()
settings.register_profile("ci", derandomize=True, database=None)
if os.environ.get("CI"):
    settings.load_profile("ci")  # CI replays the same examples on every run
os.environ.setdefault("PYTHONFAULTHANDLER", "1")
ROS_TEST_TIMEOUT_S = 120
"""Hard limit of a ``ros`` test: a native deadlock ends the run with stack dumps, never hangs."""


def pytest_sessionfinish(session, exitstatus) -> None:
    """Leave nothing in /dev/shm, whatever the tests killed."""
    from vines_ros.shm import clean_dead_shared_memory

    clean_dead_shared_memory()


def pytest_collection_modifyitems(items) -> None:
    for item in items:
        if item.get_closest_marker("ros") and not item.get_closest_marker("timeout"):
            item.add_marker(pytest.mark.timeout(ROS_TEST_TIMEOUT_S, method="thread"))


@dataclass
class RosWorld:
    """One test's ROS world: context, domain id, executor and the nodes it owns."""

    context: object
    domain_id: int
    executor: object
    nodes: list = field(default_factory=list)

    def add(self, node):
        """Register ``node`` with the executor; it is destroyed at teardown."""
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def spin_until(self, done, timeout: float) -> bool:
        return spin_until(self.executor, done, timeout)

    def env(self) -> dict[str, str]:
        """The environment for child processes that must join this world."""
        from vines_ros.domain import RESERVED_BY_CALLER
        from vines_ros.environment import ros_environment

        return {**ros_environment(self.domain_id), RESERVED_BY_CALLER: str(self.domain_id)}


@pytest.fixture
def ros(request):
    import rclpy

    from vines_ros.spinning import make_executor

    kind = getattr(request, "param", "single")
    reservation = reserve_domain_id()  # no other test or run on this machine shares it
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=reservation.domain_id)
    world = RosWorld(context, reservation.domain_id, make_executor(context, kind))
    try:
        yield world
    finally:
        try:
            for node in reversed(world.nodes):
                close = getattr(node, "close", None)
                if close is not None:
                    close()
                world.executor.remove_node(node)
                node.destroy_node()
            world.executor.shutdown(timeout_sec=1.0)
        finally:
            rclpy.shutdown(context=context)
            reservation.release()


def zombie_shm_segments() -> set[str]:
    """Fast DDS shared-memory files whose owner is dead (their ``_el`` lock is free), plus
    port segments that outlived every user (no ``_el`` file, mapped by no live process).

    The first is the test ``fastdds shm clean`` applies; a live owner holds the lock.
    """
    zombies = orphan_shm_ports()
    for lock_file in SHM.glob("fastrtps_*_el"):
        try:
            fd = os.open(lock_file, os.O_RDONLY)
        except OSError:
            continue
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            continue  # held by a live process
        else:
            fcntl.flock(fd, fcntl.LOCK_UN)
            zombies.add(lock_file.name[: -len("_el")])
        finally:
            os.close(fd)
    return zombies


@pytest.fixture
def no_shm_leftovers():
    """Fail if the test leaves new dead Fast DDS segments in /dev/shm."""
    before = zombie_shm_segments()
    yield
    leaked = zombie_shm_segments() - before
    assert not leaked, f"stale Fast DDS shared memory left behind: {sorted(leaked)}"


def vines_command(*args: str) -> list[str]:
    """``python -m vines_cli ARGS`` with the venv's interpreter."""
    return [sys.executable, "-m", "vines_cli", *args]


def kill_session(session_id: int) -> None:
    """SIGKILL every live process of a session (a test's clean-up after a failure: children
    of ``vines run --processes`` run in their own process groups, not in its group)."""
    import signal

    for pid in processes_in_session(session_id):
        with contextlib.suppress(ProcessLookupError):
            os.kill(pid, signal.SIGKILL)


def processes_in_session(session_id: int) -> list[int]:
    """Live processes of a session: start a command with ``start_new_session=True`` and,
    after it exited, this lists whatever it orphaned (orphans keep the session id)."""
    out = subprocess.run(["ps", "-eo", "pid=,sid=,stat="], capture_output=True, text=True)
    alive = []
    for row in out.stdout.strip().splitlines():
        pid, sid, stat = row.split()[:3]
        if int(sid) == session_id and not stat.startswith("Z"):
            alive.append(int(pid))
    return alive
