"""Every node of a run in this process, on one executor."""

from __future__ import annotations

import signal
import time

from vines_ros.domain import pick_domain_id
from vines_ros.environment import ros_environment_applied
from vines_ros.launcher.monitor import RunResult, RunStatusLine, _expected_ends, make_monitor
from vines_ros.launcher.plan import NODE_CLASSES, START_ORDER, RunFailedError, RunPlan, _node_module
from vines_ros.signals import TEARDOWN, stop_signals_raise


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
    domain_id = pick_domain_id() if domain_id is None else domain_id
    with stop_signals_raise(), ros_environment_applied(domain_id):
        context = rclpy.Context()
        rclpy.init(context=context, domain_id=domain_id)
        executor = make_executor(context, executor_kind)
        try:
            return _run_nodes(plan, context, executor, timeout, progress)
        finally:
            with TEARDOWN:  # a second Ctrl-C must not leave the context up
                executor.shutdown(timeout_sec=1.0)
                rclpy.shutdown(context=context)


def _run_nodes(plan, context, executor, timeout, progress) -> RunResult:
    from rclpy.parameter import Parameter

    from vines_ros.spinning import BATCH_S, spin_until

    result = RunResult()
    nodes = {}
    try:
        watch_clock = "pll" not in plan.nodes
        nodes["monitor"] = make_monitor(context, result, progress, watch_clock, False, plan.run_id)
        executor.add_node(nodes["monitor"])
        for role in START_ORDER:
            if role in plan.nodes:
                node_class = getattr(_node_module(role), NODE_CLASSES[role][1])
                overrides = [Parameter(k, value=v) for k, v in plan.parameters(role).items()]
                nodes[role] = node_class(parameter_overrides=overrides, context=context)
                executor.add_node(nodes[role])
        workers = {role: node for role, node in nodes.items() if role != "monitor"}
        plant = workers["plant"]
        start = time.perf_counter()

        def settled() -> bool:
            """A node failed, one ended before the plant did, or every node finished."""
            if any(n.exit_code for n in workers.values()) or not plant.finished:
                return any(n.finished for n in workers.values())
            return all(n.finished for n in workers.values())

        if not spin_until(executor, settled, timeout, BATCH_S):
            raise RunFailedError(f"the run did not finish within {timeout} s of wall time")
        failed = {role: n.exit_code for role, n in workers.items() if n.exit_code}
        if failed:
            raise RunFailedError(f"node(s) failed: {failed} (see the log above)")
        if not plant.finished:  # only the plant ends a run
            ended = [role for role, n in workers.items() if n.finished]
            raise RunFailedError(f"node(s) {ended} ended before the run did")
        result.wall_time_s = time.perf_counter() - start
        spin_until(executor, lambda: _expected_ends(plan) <= set(result.ends), 5.0)
        if "analyzer" in nodes:
            result.analyzer_summary = nodes["analyzer"].summary()
    except KeyboardInterrupt as stop:
        result.stop_signal = getattr(stop, "signum", signal.SIGINT)
    finally:
        with TEARDOWN:
            for role, node in reversed(nodes.items()):
                if role != "monitor":
                    node.close()
                executor.remove_node(node)
                node.destroy_node()
    return result
