"""What every vines node shares: parameters from the one schema, finishing with an exit code,
closing, and the process entry point (``main``) with ``--help`` and clean errors."""

from __future__ import annotations

import math
import sys
from typing import Any, ClassVar

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node

from vines_experiment.scene import Scene
from vines_msgs_py.errors import VinesError
from vines_msgs_py.settings import flatten, to_mapping
from vines_ros.environment import apply_ros_environment
from vines_ros.parameters import (
    SCENE_PARAMETER,
    check_names,
    describe,
    help_text,
    node_schema,
    scene_from,
    settings_from,
)
from vines_ros.run_guard import RunGuard
from vines_ros.signals import TEARDOWN, StopSignal, die_with_parent, stop_signals_raise
from vines_ros.spinning import BATCH_S, make_executor, spin_until


class VinesNode(Node):
    """A node whose parameters are its settings class plus (``WITH_SCENE``) the scene.

    Subclasses set ``NODE_NAME``, ``SETTINGS`` and ``SUMMARY``; after ``super().__init__`` they
    find ``self.settings`` and ``self.scene`` validated. They end by :meth:`finish` (or
    :meth:`fail`); :meth:`close` is called on every exit.
    """

    NODE_NAME: ClassVar[str]
    SETTINGS: ClassVar[type]
    WITH_SCENE: ClassVar[bool] = True
    SUMMARY: ClassVar[str] = ""

    def __init__(self, parameter_overrides=None, *, context=None) -> None:
        super().__init__(
            self.NODE_NAME,
            context=context,
            parameter_overrides=parameter_overrides or [],
            automatically_declare_parameters_from_overrides=True,
        )
        try:
            self._declare_schema()
        except VinesError:
            self.destroy_node()  # nothing half-made stays on the domain
            raise
        self.guard = RunGuard(self.settings.run_id, warn=self.get_logger().warning)
        self.finished = False
        self.exit_code = 0

    def _declare_schema(self) -> None:
        """Check the given parameters against the schema, validate them into ``settings`` and
        ``scene``, and declare every other setting of the schema with its validated value."""
        given = {name: p.value for name, p in self.get_parameters_by_prefix("").items()}
        entries = node_schema(self.SETTINGS, self.WITH_SCENE)
        check_names(given, entries, self.NODE_NAME)
        self.settings: Any = settings_from(given, self.SETTINGS)
        self.scene: Scene | None = scene_from(given) if self.WITH_SCENE else None
        values = flatten(to_mapping(self.settings))
        if self.scene is not None:
            values.update(self.scene.settings())
            values[SCENE_PARAMETER.key] = given.get("scene", SCENE_PARAMETER.default)
        for entry in entries:
            if entry.key not in given:
                value = values.get(entry.key)
                self.declare_parameter(
                    entry.key,
                    list(value) if isinstance(value, tuple) else value,
                    ParameterDescriptor(description=describe(entry), dynamic_typing=True),
                )

    def finish(self, exit_code: int = 0) -> None:
        self.exit_code = exit_code
        self.finished = True

    def fail(self, message: str) -> None:
        """Log one line and finish with exit code 2."""
        self.get_logger().error(message)
        self.finish(2)

    def close(self) -> None:
        """Flush and release what the node holds (called on every exit)."""

    @classmethod
    def help(cls) -> str:
        return help_text(cls.NODE_NAME, cls.SUMMARY, node_schema(cls.SETTINGS, cls.WITH_SCENE))

    @classmethod
    def main(cls, argv: list[str] | None = None, executor_kind: str = "events") -> int:
        """The node's process: ``rclpy.init`` with ``--ros-args``, spin with finite timeouts
        until the node is finished, return its exit code. SIGINT/SIGTERM stop it cleanly
        (the bag is closed) with exit code 128 + the signal's number; a bad parameter or
        argument is one line on stderr and exit code 2. Started by ``vines run --processes``,
        the node gets SIGTERM when that process dies (:func:`die_with_parent`)."""
        import rclpy
        from rclpy.executors import ExternalShutdownException
        from rclpy.utilities import remove_ros_args

        argv = list(sys.argv if argv is None else argv)
        prog = cls.NODE_NAME.replace("_", "-")
        context = rclpy.Context()
        try:  # rcl parses --ros-args; its errors are RCLError, a RuntimeError
            extra = remove_ros_args(argv)[1:]
            if extra in (["-h"], ["--help"]):
                print(cls.help())
                return 0
            if extra:
                raise VinesError(f"unexpected arguments {extra} (see {prog} --help)")
            apply_ros_environment()  # loopback only, whoever started us ($ROS_DOMAIN_ID kept)
            rclpy.init(args=argv, context=context)
        except RuntimeError as exc:
            reason = " ".join(str(exc).split(", at ")[0].split())  # without rcl's source paths
            print(f"{prog}: error: bad --ros-args: {reason}", file=sys.stderr)
            return 2
        except VinesError as exc:
            print(f"{prog}: error: {exc}", file=sys.stderr)
            return 2
        with stop_signals_raise():
            die_with_parent()
            node = None
            executor = make_executor(context, executor_kind)
            try:
                node = cls(context=context)
                executor.add_node(node)
                spin_until(executor, lambda: node.finished or not context.ok(), math.inf, BATCH_S)
                return int(node.exit_code)
            except StopSignal as stop:
                return stop.exit_code  # stopped from outside: clean shutdown below
            except (KeyboardInterrupt, ExternalShutdownException):
                return 130
            except VinesError as exc:
                print(f"{prog}: error: {exc}", file=sys.stderr)
                return 2
            finally:
                with TEARDOWN:
                    if node is not None:
                        node.close()
                        executor.remove_node(node)
                        node.destroy_node()
                    executor.shutdown(timeout_sec=1.0)
                    if context.ok():
                        rclpy.shutdown(context=context)
