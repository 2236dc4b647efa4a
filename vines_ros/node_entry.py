"""The console entry points of the nodes (``vines-plant``, ``vines-pll``, ``vines-analyzer``).

A node's module imports rclpy, numpy and the cores (about half a second) before its
``main`` installs the stop-signal handling; a Ctrl-C in that time would end the process
with a traceback (or, inside rclpy's C extension, with an ImportError that blames the
installation). Here the import runs under a SIGINT handler that notes the signal: then it is
one line on stderr and exit code 130.
"""

from __future__ import annotations

import importlib
import signal
import sys


def _start(module: str, prog: str) -> int:
    interrupted: list[int] = []

    def on_sigint(signum, frame) -> None:
        interrupted.append(signum)
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGINT, on_sigint)
    try:
        node = importlib.import_module(module)
    except BaseException:
        if not interrupted:
            raise
        print(f"{prog}: interrupted while starting", file=sys.stderr)
        return 130
    finally:
        signal.signal(signal.SIGINT, previous)
    return int(node.main())


def plant() -> int:
    return _start("vines_ros.plant_node", "vines-plant")


def pll() -> int:
    return _start("vines_ros.pll_node", "vines-pll")


def analyzer() -> int:
    return _start("vines_ros.analyzer_node", "vines-analyzer")
