"""What one run starts: its nodes, their parameters (the validated scene, key by key) and the
start-up counts of the handshake."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from vines_experiment.scene import Scene
from vines_msgs_py import topics
from vines_msgs_py.errors import VinesError
from vines_ros.handshake import format_wait_for
from vines_ros.run_guard import new_run_id

NODE_CLASSES = {
    "plant": ("vines_ros.plant_node", "PlantNode"),
    "pll": ("vines_ros.pll_node", "PLLNode"),
    "analyzer": ("vines_ros.analyzer_node", "AnalyzerNode"),
}
"""node role -> (module, started with ``python -m`` in its own process; its node class)."""


START_ORDER = ("analyzer", "pll", "plant")
"""Subscribers first; the handshake makes the order a matter of speed, not correctness."""


class RunError(VinesError):
    """A ``vines run`` request that cannot be carried out (exit code 2, e.g. an existing bag
    directory) or a run that failed (:class:`RunFailedError`)."""


class RunFailedError(RunError):
    """A run that started and failed: a node failed or ended early, a timeout (exit 1)."""

    exit_code = 1


@dataclass
class RunPlan:
    """What one run starts: its nodes, their parameters and the start-up counts."""

    scene: Scene
    mode: str = "lockstep"
    real_time_factor: float = 1.0
    nodes: tuple[str, ...] = ("plant",)
    record_dir: Path | None = None
    watchdog_timeout: float | None = None
    realtime_priority: int | None = None
    """The plant's SCHED_FIFO priority in real time (None: the node's default; 0: none)."""
    startup_timeout: float = 20.0
    run_id: str = field(default_factory=new_run_id)
    """Carried by every message of the run; messages without it are dropped and counted."""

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
                topics.SAMPLES.name: rec,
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
            "run_id": self.run_id,
        }
        if role in ("plant", "pll"):
            params["wait_for"] = format_wait_for(self.wait_for(role)) or [""]
        if role == "plant" and self.watchdog_timeout is not None:
            params["watchdog_timeout"] = self.watchdog_timeout
        if role == "plant" and self.realtime_priority is not None:
            params["realtime_priority"] = self.realtime_priority
        if role == "analyzer":
            params["record_dir"] = str(self.record_dir)
        else:  # the validated scene itself, key by key: nothing to re-read
            params["scene"] = ""
            params.update(self.scene.settings())
        return params

    def write_params_file(self, path: Path) -> Path:
        """A ROS params file with one section per node. Every string is double-quoted: rcl
        types a plain scalar by its looks, so a run id such as ``3158280383298e52`` or a
        description ``1.5`` would arrive as a double."""
        import yaml

        class QuotedStrings(yaml.SafeDumper):
            pass

        def quoted(dumper: yaml.SafeDumper, text: str) -> yaml.ScalarNode:
            return dumper.represent_scalar("tag:yaml.org,2002:str", text, style='"')

        QuotedStrings.add_representer(str, quoted)
        document = {}
        for role in self.nodes:
            name = getattr(_node_module(role), NODE_CLASSES[role][1]).NODE_NAME
            document[name] = {"ros__parameters": self.parameters(role)}
        path.write_text(yaml.dump(document, Dumper=QuotedStrings, sort_keys=False))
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
