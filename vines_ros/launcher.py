"""``vines run``: a scene over ROS 2, without launch files.

By default every node runs in this process on one executor (an EventsExecutor spun with
finite timeouts; ``--executor single`` for a SingleThreadedExecutor). ``--processes`` starts
each node as its own ``python -m <package>`` process with the venv's interpreter, the full
environment plus the vines ROS settings (localhost discovery, the Fast DDS profile, one
domain id) and a params file, and shuts them all down on the end of the scene, Ctrl-C or
SIGTERM. Only the nodes a scene needs are started: the PLL for ``excitation.mode: pll``, the
analyzer (recorder) with ``--record DIR``. Start-up handshake, topics and the analyzer's
contract: docs/interfaces.md.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from vines_experiment.scene import Scene
from vines_msgs_py import topics
from vines_msgs_py.errors import VinesError
from vines_ros.domain import pick_domain_id
from vines_ros.environment import ros_environment, ros_environment_applied
from vines_ros.handshake import format_wait_for
from vines_ros.qos import qos
from vines_ros.signals import sigterm_as_keyboard_interrupt

MODES = ("lockstep", "realtime")
NODE_CLASSES = {
    "plant": ("vines_ros.plant_node", "PlantNode"),
    "pll": ("vines_ros.pll_node", "PLLNode"),
    "analyzer": ("vines_ros.analyzer_node", "AnalyzerNode"),
}
"""node role -> (module, started with ``python -m`` in its own process; its node class)."""
START_ORDER = ("analyzer", "pll", "plant")
"""Subscribers first; the handshake makes the order a matter of speed, not correctness."""
SHUTDOWN_GRACE_S = 15.0
"""After the plant's end: how long the other nodes get to finish before SIGTERM."""
TERMINATE_GRACE_S = 5.0
"""After SIGTERM: how long a process gets before SIGKILL."""


class RunError(VinesError):
    """A ``vines run`` request cannot be carried out (a node failed, a timeout)."""


@dataclass
class RunPlan:
    """What one run starts: its nodes, their parameters and the start-up counts."""

    scene: Scene
    mode: str = "lockstep"
    real_time_factor: float = 1.0
    nodes: tuple[str, ...] = ("plant",)
    record_dir: Path | None = None
    watchdog_timeout: float | None = None
    startup_timeout: float = 20.0

    @property
    def sim_time(self) -> bool:
        return self.mode == "lockstep" or self.real_time_factor != 1.0

    def wait_for(self, role: str) -> dict[str, int]:
        """Minimum matched subscribers per published topic before ``role`` publishes.

        The run monitor subscribes to both events topics and the status; the PLL to the
        measurement, the plant's events and (sim time) ``/clock``; the plant to commands; the
        recorder to every topic, and in sim time its time source to ``/clock`` once more.
        """
        pll, rec = int("pll" in self.nodes), int("analyzer" in self.nodes)
        if role == "plant":
            counts = {
                topics.MEASUREMENT.name: pll + rec,
                topics.PLANT_EVENTS.name: 1 + pll + rec,
                topics.STATE.name: rec,
                topics.CLOCK.name: (pll + rec) * self.sim_time + rec,
                topics.DESCRIPTION.name: rec,
            }
        else:
            counts = {
                topics.COMMAND.name: 1 + rec,
                topics.PLL_EVENTS.name: 1 + rec,
                topics.PLL_STATUS.name: 1 + rec,
                topics.PLL_LOOP.name: rec,
            }
        return {topic: count for topic, count in counts.items() if count}

    def parameters(self, role: str) -> dict[str, object]:
        """ROS parameters of node ``role`` (docs/interfaces.md, "Node parameters")."""
        params: dict[str, object] = {
            "mode": self.mode,
            "real_time_factor": self.real_time_factor,
            "startup_timeout": self.startup_timeout,
            "use_sim_time": self.sim_time and role != "plant",  # the plant is the clock
        }
        if role in ("plant", "pll"):
            params["wait_for"] = format_wait_for(self.wait_for(role)) or [""]
        if role == "plant" and self.watchdog_timeout is not None:
            params["watchdog_timeout"] = self.watchdog_timeout
        if role == "analyzer":
            params["record_dir"] = str(self.record_dir)
        else:  # the validated scene itself, key by key: nothing to re-read
            params["scene"] = ""
            params.update(self.scene.settings())
        return params

    def write_params_file(self, path: Path) -> Path:
        """A ROS params file with one section per node."""
        import yaml

        document = {}
        for role in self.nodes:
            name = getattr(_node_module(role), NODE_CLASSES[role][1]).NODE_NAME
            document[name] = {"ros__parameters": self.parameters(role)}
        path.write_text(yaml.safe_dump(document, sort_keys=False))
        return path


def _node_module(role: str):
    import importlib

    module_name = NODE_CLASSES[role][0]
    try:
        return importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        if exc.name != module_name:
            raise
        raise RunError(f"the {role} node ({module_name}) is not available") from None


# --- what the run saw --------------------------------------------------------------------
@dataclass
class RunResult:
    """Every event record the run monitor received, the last PLL status, the end records."""

    plant_events: list[topics.Record] = field(default_factory=list)
    pll_events: list[topics.Record] = field(default_factory=list)
    ends: dict[str, topics.Record] = field(default_factory=dict)
    status: topics.Status | None = None
    wall_time_s: float = 0.0
    interrupted: bool = False
    analyzer_summary: dict | None = None

    def plant(self, kind: str) -> list[topics.Record]:
        return [r for r in self.plant_events if r.kind == kind]

    def pll(self, kind: str) -> topics.Record | None:
        return next((r for r in self.pll_events if r.kind == kind), None)

    @property
    def sim_time_s(self) -> float:
        end = self.ends.get("plant")
        return end.fields["t"] if end else math.nan

    @property
    def plant_wall_time_s(self) -> float:
        """Wall time of the plant from the end of the start-up handshake to its end."""
        end = self.ends.get("plant")
        return end.fields["wall_time_s"] if end else math.nan

    def summary(self) -> dict:
        lock, release, cannot = self.pll("lock"), self.pll("release"), self.pll("cannot_lock")
        late, watchdog = self.plant("late_ticks"), self.plant("watchdog")
        wall = self.plant_wall_time_s
        rtf = self.sim_time_s / wall if wall > 0.0 else None
        return {
            "impacts": len(self.plant("impact")),
            "lock_time": lock.fields["t"] if lock else None,
            "sigma_c_at_lock": lock.fields["sigma_c"] if lock else None,
            "release_time": release.fields["t"] if release else None,
            "cannot_lock": cannot is not None,
            "cannot_lock_reason": self.status.reason if cannot and self.status else None,
            "late_ticks": late[-1].fields if late else None,
            "watchdog": watchdog[0].fields if watchdog else None,
            "sim_time_s": self.sim_time_s,
            "wall_time_s": self.plant_wall_time_s,
            "total_wall_time_s": self.wall_time_s,
            "real_time_factor": rtf,
            "interrupted": self.interrupted,
            "analyzer": self.analyzer_summary,
        }


class RunStatusLine:
    """One status line on a TTY: phase, sim time, real-time factor (5 updates/s at most)."""

    def __init__(self, stream=None) -> None:
        self.stream = sys.stderr if stream is None else stream
        self.enabled = self.stream.isatty()
        self._start: tuple[float, float] | None = None  # (wall, sim) at the first report
        self._last = 0.0

    def __call__(self, phase: str, t: float) -> None:
        now = time.perf_counter()
        if self._start is None:
            self._start = (now, t)
        if not self.enabled or now - self._last < 0.2:
            return
        self._last = now
        phase = "decaying" if phase == "released" else phase
        wall0, t0 = self._start
        rtf = (t - t0) / (now - wall0) if now > wall0 else 0.0
        self.stream.write(f"\rvines run: {phase:<12} t = {t:9.3f} s   {rtf:7.1f}x real time ")
        self.stream.flush()

    def close(self) -> None:
        if self.enabled and self._last:
            self.stream.write("\n")


def make_monitor(
    context,
    result: RunResult,
    progress: RunStatusLine | None,
    watch_clock: bool,
    watch_backbone: bool = False,
):
    """The run monitor node: collects the events, the status (for progress) and, with
    ``watch_backbone``, the analyzer's live result."""
    from rclpy.node import Node

    node = Node("vines_run_monitor", context=context)

    def on_plant_event(msg) -> None:
        record = topics.decode_record(msg)
        if record.kind == topics.END_EVENT:
            result.ends["plant"] = record
        else:
            result.plant_events.append(record)

    def on_pll_event(msg) -> None:
        record = topics.decode_record(msg)
        if record.kind == topics.END_EVENT:
            result.ends["pll"] = record
        else:
            result.pll_events.append(record)

    def on_status(msg) -> None:
        result.status = topics.decode_status(msg)
        if progress is not None:
            progress(result.status.phase, result.status.values["t"])

    def on_clock(msg) -> None:
        progress("decaying", topics.stamp_seconds(msg.clock))

    def on_backbone(msg) -> None:
        result.analyzer_summary = {"backbone": json.loads(msg.data)}

    subscriptions = [
        (topics.PLANT_EVENTS, on_plant_event),
        (topics.PLL_EVENTS, on_pll_event),
        (topics.PLL_STATUS, on_status),
    ]
    if watch_clock and progress is not None and progress.enabled:
        subscriptions.append((topics.CLOCK, on_clock))
    if watch_backbone:  # the analyzer runs in its own process: its result comes by topic
        subscriptions.append((topics.BACKBONE, on_backbone))
    for topic, callback in subscriptions:
        node.create_subscription(topic.msg_class(), topic.name, callback, qos(topic))
    return node


def _expected_ends(plan: RunPlan) -> set[str]:
    return {role for role in plan.nodes if role in ("plant", "pll")}


# --- one process, one executor -------------------------------------------------------------
def run_in_process(
    plan: RunPlan,
    *,
    executor_kind: str = "events",
    timeout: float = 600.0,
    progress: RunStatusLine | None = None,
    domain_id: int | None = None,
    context=None,
    executor=None,
) -> RunResult:
    """Every node of ``plan`` plus the run monitor in this process on one executor.

    With ``context`` and ``executor`` given (e.g. a test's), they are used and left alive;
    otherwise a fresh Context on its own domain id and an executor are made and shut down.
    """
    import rclpy

    from vines_ros.spinning import make_executor

    if context is not None:
        return _run_nodes(plan, context, executor, timeout, progress)
    domain_id = domain_id or pick_domain_id()
    with sigterm_as_keyboard_interrupt(), ros_environment_applied(domain_id):
        context = rclpy.Context()
        rclpy.init(context=context, domain_id=domain_id)
        executor = make_executor(context, executor_kind)
        try:
            return _run_nodes(plan, context, executor, timeout, progress)
        finally:
            executor.shutdown(timeout_sec=1.0)
            rclpy.shutdown(context=context)


def _run_nodes(plan, context, executor, timeout, progress) -> RunResult:
    from rclpy.parameter import Parameter

    from vines_ros.spinning import BATCH_S, spin_until

    result = RunResult()
    nodes = {}
    try:
        nodes["monitor"] = make_monitor(context, result, progress, "pll" not in plan.nodes)
        executor.add_node(nodes["monitor"])
        for role in START_ORDER:
            if role in plan.nodes:
                node_class = getattr(_node_module(role), NODE_CLASSES[role][1])
                overrides = [Parameter(k, value=v) for k, v in plan.parameters(role).items()]
                nodes[role] = node_class(parameter_overrides=overrides, context=context)
                executor.add_node(nodes[role])
        workers = [node for role, node in nodes.items() if role != "monitor"]
        start = time.perf_counter()

        def done() -> bool:
            return all(n.finished for n in workers) or any(n.exit_code for n in workers)

        if not spin_until(executor, done, timeout, BATCH_S):
            raise RunError(f"the run did not finish within {timeout} s of wall time")
        result.wall_time_s = time.perf_counter() - start
        failed = {role: n.exit_code for role, n in nodes.items() if getattr(n, "exit_code", 0)}
        if failed:
            raise RunError(f"node(s) failed: {failed} (see the log above)")
        spin_until(executor, lambda: _expected_ends(plan) <= set(result.ends), 5.0)
        if "analyzer" in nodes:
            result.analyzer_summary = nodes["analyzer"].summary()
    except KeyboardInterrupt:
        result.interrupted = True
    finally:
        for role, node in reversed(nodes.items()):
            if role != "monitor":
                node.close()
            executor.remove_node(node)
            node.destroy_node()
    return result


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
    """Every node as its own process; the run monitor in this one."""
    domain_id = domain_id or pick_domain_id()
    with (
        sigterm_as_keyboard_interrupt(),
        ros_environment_applied(domain_id),
        tempfile.TemporaryDirectory(prefix="vines-run-") as params_dir,
    ):
        return _run_processes(plan, timeout, progress, domain_id, Path(params_dir))


def _run_processes(plan, timeout, progress, domain_id, params_dir: Path) -> RunResult:
    import rclpy

    from vines_ros.shm import clean_dead_shared_memory
    from vines_ros.spinning import make_executor, spin_until

    params_file = plan.write_params_file(params_dir / "params.yaml")
    result = RunResult()
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id)
    executor = make_executor(context, "events")
    with_analyzer = "analyzer" in plan.nodes
    monitor = make_monitor(context, result, progress, "pll" not in plan.nodes, with_analyzer)
    executor.add_node(monitor)
    children: dict[str, subprocess.Popen] = {}
    killed: list[str] = []
    try:
        env = ros_environment(domain_id)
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
            failed = {role: code for role, code in codes.items() if code not in (None, 0)}
            if failed:
                raise RunError(f"node process(es) failed: {failed} (see the log above)")
            if all(code == 0 for code in codes.values()):
                break
            if codes["plant"] == 0 and grace_deadline == math.inf:
                grace_deadline = time.monotonic() + SHUTDOWN_GRACE_S
            if time.monotonic() > min(deadline, grace_deadline):
                raise RunError(
                    "the run did not finish in time: "
                    f"{[r for r, c in children.items() if c.poll() is None]} still running"
                )
        result.wall_time_s = time.perf_counter() - start
        spin_until(executor, lambda: _expected_ends(plan) <= set(result.ends), 5.0)
        if with_analyzer:
            spin_until(executor, lambda: result.analyzer_summary is not None, 5.0)
    except KeyboardInterrupt:
        result.interrupted = True
    finally:
        killed = _stop_processes(children)
        executor.remove_node(monitor)
        monitor.destroy_node()
        executor.shutdown(timeout_sec=1.0)
        rclpy.shutdown(context=context)
        if killed:  # a SIGKILLed process leaves its shared memory behind
            clean_dead_shared_memory()
    return result
