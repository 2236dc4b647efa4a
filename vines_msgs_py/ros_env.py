"""The ROS 2 environment every vines process runs in (localhost discovery, fast profile)."""

from __future__ import annotations

import math
import os
import random
import tempfile
from pathlib import Path

from vines_msgs_py.errors import VinesError

FASTDDS_PROFILE = Path(__file__).with_name("fastdds_profile.xml")
DOMAIN_ID_RANGE = (1, 101)
SHM = Path("/dev/shm")


def pick_domain_id(rng: random.Random | None = None) -> int:
    """A domain id in the safe range 1-101 (each run or test takes its own)."""
    return (rng or random.SystemRandom()).randint(*DOMAIN_ID_RANGE)


DOMAIN_LOCK_DIR = Path(tempfile.gettempdir()) / "vines-ros-domains"
"""One lock file per domain id: runs and tests on this machine never share a domain."""


class DomainReservation:
    """A domain id held by this process (an exclusive ``flock``) until :meth:`release`.

    Concurrent vines runs and test sessions on one machine (all on loopback discovery)
    would otherwise see each other's topics whenever their random ids collide. The lock
    file descriptor is not inherited by child processes; the lock dies with this process.
    """

    def __init__(self, domain_id: int, fd: int | None) -> None:
        self.domain_id = domain_id
        self._fd = fd

    def release(self) -> None:
        if self._fd is not None:
            os.close(self._fd)  # drops the lock
            self._fd = None

    def __enter__(self) -> DomainReservation:
        return self

    def __exit__(self, *exc_info) -> None:
        self.release()


def reserve_domain_id(rng: random.Random | None = None) -> DomainReservation:
    """A free domain id in 1-101, reserved machine-wide (random order; if every id is taken
    or the lock directory is unusable, an unreserved random id)."""
    import fcntl

    ids = list(range(DOMAIN_ID_RANGE[0], DOMAIN_ID_RANGE[1] + 1))
    (rng or random.SystemRandom()).shuffle(ids)
    try:
        if not DOMAIN_LOCK_DIR.is_dir():
            DOMAIN_LOCK_DIR.mkdir(exist_ok=True)
            DOMAIN_LOCK_DIR.chmod(0o1777)  # shared by every user, like /tmp itself
    except OSError:
        return DomainReservation(ids[0], None)
    for domain_id in ids:
        try:
            fd = os.open(DOMAIN_LOCK_DIR / f"{domain_id}.lock", os.O_CREAT | os.O_RDWR, 0o666)
        except OSError:
            continue
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)  # held by another run
            continue
        return DomainReservation(domain_id, fd)
    return DomainReservation(ids[0], None)


def ros_environment(
    domain_id: int | None = None, base: dict[str, str] | None = None
) -> dict[str, str]:
    """``base`` (default: os.environ) plus the variables vines requires for DDS traffic.

    Discovery stays on loopback (``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``) and the shipped
    Fast DDS profile (200 ms lease announcement) is loaded. ``domain_id`` sets ``ROS_DOMAIN_ID``.
    """
    env = dict(os.environ if base is None else base)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(FASTDDS_PROFILE.resolve())
    if domain_id is not None:
        env["ROS_DOMAIN_ID"] = str(domain_id)
    return env


def apply_ros_environment(domain_id: int | None = None) -> None:
    """Set the vines DDS environment in this process (before the first ``rclpy.init``)."""
    os.environ.update(ros_environment(domain_id, base={}))


# --- helpers shared by every vines node and by `vines run` ---------------------------
SPIN_TIMEOUT_S = 0.05
"""Every spin uses a finite timeout: EventsExecutor in rclpy 7.1.6 hangs without one."""
BATCH_S = 0.01
"""Native spin time between checks of a node's or a run's end (see :func:`spin_until`)."""


def make_executor(context, kind: str = "events"):
    """A SingleThreadedExecutor (``"single"``) or an EventsExecutor (``"events"``).

    Never MultiThreadedExecutor (50-100x slower here). Callers must spin with finite
    timeouts only (:func:`spin_until`).
    """
    if kind == "single":
        from rclpy.executors import SingleThreadedExecutor

        return SingleThreadedExecutor(context=context)
    if kind == "events":
        from rclpy.experimental import EventsExecutor

        return EventsExecutor(context=context)
    raise ValueError(f"executor must be 'single' or 'events', got {kind!r}")


def spin_until(executor, done, timeout: float, batch: float | None = None) -> bool:
    """Spin ``executor`` with finite timeouts until ``done()`` or ``timeout`` s of wall time.

    Without ``batch``: ``spin_once`` calls, ``done()`` checked after every callback. With
    ``batch`` (s): the executor runs natively for up to ``batch`` s between checks (an
    EventsExecutor then pays one Python round trip per batch, not per callback: several
    times faster for a busy loop). Never blocks longer than ``SPIN_TIMEOUT_S`` or ``batch``
    in one native call. Returns ``done()``.
    """
    import time

    from rclpy.task import Future

    never = Future()
    deadline = time.monotonic() + timeout
    while not done():
        remaining = deadline - time.monotonic()
        if remaining <= 0.0:
            return bool(done())
        if batch is None:
            executor.spin_once(timeout_sec=min(SPIN_TIMEOUT_S, remaining))
        else:
            executor.spin_until_future_complete(never, timeout_sec=min(batch, remaining))
    return True


def parse_wait_for(entries) -> dict[str, int]:
    """``["/vines/plant/state=2", ...]`` -> {topic: minimum matched subscribers}."""
    counts: dict[str, int] = {}
    for entry in entries or ():
        topic, sep, count = str(entry).rpartition("=")
        if not sep or not topic.startswith("/") or not count.isdigit():
            raise ValueError(f"wait_for entry must look like '/topic=count', got {entry!r}")
        counts[topic] = int(count)
    return counts


def format_wait_for(counts: dict[str, int]) -> list[str]:
    return [f"{topic}={count}" for topic, count in counts.items() if count > 0]


def clean_dead_shared_memory() -> None:
    """Remove the Fast DDS shared-memory files of dead processes (~0.2 s).

    ``fastdds shm clean`` removes segments whose ``_el`` lock is free. A port segment can also
    outlive every process with no ``_el`` file at all (its last user was SIGKILLed after the
    owner exited); such a file, mapped by no live process, is removed too with its mutex.
    Live participants' files are never touched."""
    import subprocess
    import sys

    fastdds = Path(sys.executable).with_name("fastdds")
    subprocess.run([str(fastdds), "shm", "clean"], capture_output=True, check=False, timeout=30)
    for name in orphan_shm_ports():
        (SHM / name).unlink(missing_ok=True)
        (SHM / f"sem.{name}_mutex").unlink(missing_ok=True)


def orphan_shm_ports() -> set[str]:
    """Fast DDS port segments with no ``_el`` lock that no live process has mapped."""
    mapped = _mapped_shm_names()
    return {
        port.name
        for port in SHM.glob("fastrtps_port*")
        if not port.name.endswith("_el")
        and port.name not in mapped
        and not (SHM / f"{port.name}_el").exists()
    }


def _mapped_shm_names() -> set[str]:
    """Names of the /dev/shm files that some live process has mapped or open."""
    names: set[str] = set()
    for proc in Path("/proc").glob("[0-9]*"):
        try:
            maps = (proc / "maps").read_text()
        except OSError:
            continue  # exited meanwhile, or not ours to read
        names.update(
            line.rsplit("/dev/shm/", 1)[1].split()[0]
            for line in maps.splitlines()
            if "/dev/shm/" in line
        )
        try:
            names.update(
                Path(os.readlink(fd)).name
                for fd in (proc / "fd").iterdir()
                if os.readlink(fd).startswith("/dev/shm/")
            )
        except OSError:
            continue
    return names


def raise_keyboard_interrupt_on_sigterm() -> None:
    """Make SIGTERM behave like Ctrl-C (KeyboardInterrupt in the main thread).

    rclpy installs no signal handlers for a non-default Context; vines spins with finite
    timeouts, so the exception is raised within one spin timeout and ``finally`` blocks run
    (a recorder closes its bag)."""
    import signal

    def handler(signum, frame):
        raise KeyboardInterrupt(f"signal {signum}")

    signal.signal(signal.SIGTERM, handler)


def run_node_process(node_class, argv: list[str] | None = None, executor_kind: str = "events"):
    """Entry point body of a vines node process; returns the exit code.

    ``rclpy.init`` with the process's ``--ros-args`` (params files, ``-p name:=value``),
    ``node_class(context=ctx)``, spin with finite timeouts until ``node.finished``, then
    ``node.exit_code``; on SIGINT/SIGTERM (KeyboardInterrupt) the node is closed
    (``node.close()``) and destroyed, and the exit code is 0. A VinesError during set-up
    (bad scene, handshake timeout) prints one line and gives exit code 2.
    """
    import sys

    import rclpy
    from rclpy.executors import ExternalShutdownException

    argv = sys.argv if argv is None else argv
    raise_keyboard_interrupt_on_sigterm()
    context = rclpy.Context()
    rclpy.init(args=argv, context=context)
    node = None
    executor = make_executor(context, executor_kind)
    try:
        node = node_class(context=context)
        executor.add_node(node)
        spin_until(executor, lambda: node.finished or not context.ok(), math.inf, BATCH_S)
        return int(getattr(node, "exit_code", 0))
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0  # stopped from outside: clean shutdown below
    except VinesError as exc:
        print(f"{getattr(node_class, 'NODE_NAME', 'vines')}: error: {exc}", file=sys.stderr)
        return 2
    finally:
        if node is not None:
            node.close()
            executor.remove_node(node)
            node.destroy_node()
        executor.shutdown(timeout_sec=1.0)
        if context.ok():
            rclpy.shutdown(context=context)


# --- publishing with counts, the start-up gate and the end of a node -----------------
class CountingPublisher:
    """A publisher for one :class:`vines_msgs_py.topics.Topic` that counts what it sent.

    ``wanted`` tells whether anybody is subscribed: nodes build and serialize a message
    only when it is (nothing serializes samples nobody subscribed to).
    """

    def __init__(self, node, topic) -> None:
        self.topic = topic
        self.publisher = node.create_publisher(topic.msg_class(), topic.name, topic.qos())
        self.count = 0

    @property
    def wanted(self) -> bool:
        return self.publisher.get_subscription_count() > 0

    def publish(self, msg) -> None:
        self.publisher.publish(msg)
        self.count += 1

    def wait_acked(self, timeout: float) -> bool:
        from rclpy.duration import Duration

        return self.publisher.wait_for_all_acked(Duration(nanoseconds=int(timeout * 1e9)))


class HandshakeError(VinesError, TimeoutError):
    """Discovery did not match the expected subscribers in time."""


class StartupGate:
    """The start-up handshake: open once every listed publisher has its matched subscribers.

    ``required`` maps topic names to minimum counts (the ``wait_for`` parameter); ``extra``
    are further (description, predicate) conditions (e.g. "a command publisher is matched").
    :meth:`is_open` raises :class:`HandshakeError` after ``timeout`` s of wall time.
    """

    def __init__(self, publishers, required: dict[str, int], timeout: float, extra=()) -> None:
        import time

        by_topic = {pub.topic.name: pub for pub in publishers}
        unknown = sorted(set(required) - set(by_topic))
        if unknown:
            raise HandshakeError(f"wait_for names topics this node does not publish: {unknown}")
        self._checks = [
            (f"{topic}: {{}} of {count} subscribers", by_topic[topic], count)
            for topic, count in required.items()
        ]
        self._extra = list(extra)
        self._deadline = time.monotonic() + timeout
        self._timeout = timeout
        self._open = False

    def _missing(self) -> list[str]:
        missing = []
        for text, pub, count in self._checks:
            matched = pub.publisher.get_subscription_count()
            if matched < count:
                missing.append(text.format(matched))
        missing += [text for text, predicate in self._extra if not predicate()]
        return missing

    def is_open(self) -> bool:
        import time

        if self._open:
            return True
        missing = self._missing()
        if not missing:
            self._open = True
        elif time.monotonic() > self._deadline:
            raise HandshakeError(
                f"start-up handshake timed out after {self._timeout} s: {'; '.join(missing)}"
            )
        return self._open


def publish_end(
    events: CountingPublisher, publishers, t: float, extra=None, ack_timeout: float = 2.0
) -> bool:
    """Publish the node's ``end`` event (time ``t``, ``extra`` fields, per-topic counts), then
    wait (finite) until every reliable publisher's data is acknowledged. Returns whether all
    were (a subscriber that died without unmatching makes this wait the full timeout)."""
    from vines_msgs_py import topics

    counts = {pub.topic.name: pub.count for pub in publishers if pub is not events}
    counts[events.topic.name] = events.count + 1  # the end event itself
    fields = {"t": t, **(extra or {}), **topics.end_fields(counts)}
    events.publish(topics.encode_record(topics.END_EVENT, fields))
    return all(pub.wait_acked(ack_timeout) for pub in publishers)


def declare_common_parameters(node) -> None:
    """The parameters every vines node takes (docs/interfaces.md, "Node parameters")."""
    node.declare_parameter("scene", "")
    node.declare_parameter("mode", "lockstep")
    node.declare_parameter("real_time_factor", 1.0)
    node.declare_parameter("wait_for", [""])  # a string array; "" entries are ignored
    node.declare_parameter("startup_timeout", 20.0)


def wait_for_parameter(node) -> dict[str, int]:
    return parse_wait_for(entry for entry in node.get_parameter("wait_for").value if entry)
