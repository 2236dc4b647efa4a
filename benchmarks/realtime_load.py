"""Real-time ticks under load: the plant's tick lateness in real-time mode at 1 kHz with one
CPU-bound process beside it, with and without SCHED_FIFO (results: docs/benchmarks.md,
"Real-time steps under load").

Cases, interleaved and repeated (medians of the per-run figures): nodes in one process and
one process per node, each with the plant's default ``realtime_priority`` (SCHED_FIFO 20)
and with ``realtime_priority: 0`` (the default policy); with a busy loop
(``while True: pass``, started just before the run and killed after it) and without.

    .venv/bin/python -m benchmarks.realtime_load [--repeat 3] [--duration 10]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys

from vines_experiment.scene import DEFAULT_SCENE, load_scene
from vines_ros.environment import apply_ros_environment
from vines_ros.launcher import RunPlan, run_in_process, run_processes

BUSY_LOOP = [sys.executable, "-c", "while True: pass"]
HEADER = "| neighbour | nodes | scheduling | late ticks | lateness p50 [ms] | p99 [ms] | max [ms] |"


def run(duration: float, processes: bool, priority: int, busy: bool) -> dict[str, float]:
    """One real-time run of the default experiment; its late-ticks summary."""
    scene = load_scene(DEFAULT_SCENE, [f"duration={duration}"])
    plan = RunPlan(scene, mode="realtime", nodes=("plant", "pll"), realtime_priority=priority)
    neighbour = subprocess.Popen(BUSY_LOOP) if busy else None
    try:
        launch = run_processes if processes else run_in_process
        result = launch(plan, timeout=duration * 5 + 60)
    finally:
        if neighbour is not None:
            neighbour.kill()
            neighbour.wait()
    (late,) = result.plant("late_ticks")
    return {**late.fields, "late_fraction": late.fields["count"] / late.fields["ticks"]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--duration", type=float, default=10.0)
    args = parser.parse_args()
    apply_ros_environment()
    cases: dict[tuple[bool, bool, int], list[dict[str, float]]] = {
        (busy, processes, priority): []
        for busy in (False, True)
        for processes in (False, True)
        for priority in (20, 0)
    }
    for _ in range(args.repeat):
        for (busy, processes, priority), rows in cases.items():
            rows.append(run(args.duration, processes, priority, busy))
    print(f"{args.duration:g} s of the default experiment at 1 kHz, {args.repeat} runs each\n")
    print(HEADER)
    print("|---|---|---|---|---|---|---|")
    for (busy, processes, priority), rows in cases.items():

        def med(key: str, rows=rows) -> float:
            return statistics.median(r[key] for r in rows)

        print(
            f"| {'busy loop' if busy else 'none'} | {'processes' if processes else 'one process'} "
            f"| {'SCHED_FIFO 20' if priority else 'default'} | {100 * med('late_fraction'):.2f} % "
            f"| {1e3 * med('lateness_p50'):.3f} | {1e3 * med('lateness_p99'):.3f} "
            f"| {1e3 * med('lateness_max'):.2f} |"
        )


if __name__ == "__main__":
    main()
