"""``vines run``: a scene over ROS 2, without launch files.

By default every node runs in this process on one executor (an EventsExecutor spun with
finite timeouts; ``--executor single`` for a SingleThreadedExecutor): :mod:`.in_process`.
``--processes`` starts each node as its own ``python -m vines_ros.<node>`` process with the
venv's interpreter, the full environment plus the vines ROS settings (localhost discovery,
the Fast DDS profile, one domain id) and a params file holding the validated scene, and shuts
them all down on the end of the scene, Ctrl-C or SIGTERM: :mod:`.processes`. Only the nodes
a scene needs are started (:mod:`.plan`): the PLL for ``excitation.mode: pll``, the analyzer
(recorder) with ``--record DIR``. The run monitor (:mod:`.monitor`) collects what the nodes
report. Start-up handshake, topics and the analyzer's contract: docs/interfaces.md.
"""

from vines_ros.launcher.in_process import run_in_process
from vines_ros.launcher.monitor import RunResult, RunStatusLine, make_monitor
from vines_ros.launcher.plan import NODE_CLASSES, START_ORDER, RunError, RunFailedError, RunPlan
from vines_ros.launcher.processes import node_command, run_processes

__all__ = [
    "NODE_CLASSES",
    "START_ORDER",
    "RunError",
    "RunFailedError",
    "RunPlan",
    "RunResult",
    "RunStatusLine",
    "make_monitor",
    "node_command",
    "run_in_process",
    "run_processes",
]
