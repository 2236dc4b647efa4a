"""The body of every vines node process: init, spin until the node is finished, clean up."""

from __future__ import annotations

import math
import sys

from vines_msgs_py.errors import VinesError
from vines_ros.signals import raise_keyboard_interrupt_on_sigterm
from vines_ros.spinning import BATCH_S, make_executor, spin_until


def run_node_process(node_class, argv: list[str] | None = None, executor_kind: str = "events"):
    """Entry point body of a vines node process; returns the exit code.

    ``rclpy.init`` with the process's ``--ros-args`` (params files, ``-p name:=value``),
    ``node_class(context=ctx)``, spin with finite timeouts until ``node.finished``, then
    ``node.exit_code``; on SIGINT/SIGTERM (KeyboardInterrupt) the node is closed
    (``node.close()``) and destroyed, and the exit code is 0. A VinesError during set-up
    (bad scene, handshake timeout) prints one line and gives exit code 2.
    """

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


def declare_common_parameters(node) -> None:
    """The parameters every vines node takes (docs/interfaces.md, "Node parameters")."""
    node.declare_parameter("scene", "")
    node.declare_parameter("mode", "lockstep")
    node.declare_parameter("real_time_factor", 1.0)
    node.declare_parameter("wait_for", [""])  # a string array; "" entries are ignored
    node.declare_parameter("startup_timeout", 20.0)
