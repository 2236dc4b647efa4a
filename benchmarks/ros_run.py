"""ROS 2 benchmarks of `vines run` (results: docs/benchmarks/ros.md).

Side by side in one run, each case repeated ``--repeat`` times (medians): the default
experiment (lock + release + decay) headless (the closed loop of ``vines simulate``), over
ROS in lock-step in one process (EventsExecutor and SingleThreadedExecutor) and with one
process per node; the plant -> PLL -> plant round trip of every lock-step control interval;
and in real-time mode at 1 kHz the lateness of every tick (one process and processes),
also repeated and interleaved.

    .venv/bin/python -m benchmarks.ros_run [--repeat 3] [--realtime-duration 10]
"""

from __future__ import annotations

import argparse
import statistics

from vines_experiment.closed_loop import run_scene_loop
from vines_experiment.scene import DEFAULT_SCENE, load_scene
from vines_ros.environment import apply_ros_environment
from vines_ros.launcher import RunPlan, run_in_process, run_processes


def headless(scene) -> dict:
    result = run_scene_loop(scene)
    return {"sim": result.t_end - scene.t0, "wall": result.wall_time_s, "total": result.wall_time_s}


def over_ros(plan: RunPlan, how: str) -> dict:
    if how == "processes":
        result = run_processes(plan, timeout=300)
    else:
        result = run_in_process(plan, executor_kind=how, timeout=300)
    end = result.ends["plant"].fields
    row = {"sim": result.sim_time_s, "wall": result.plant_wall_time_s, "total": result.wall_time_s}
    if "round_trip_p50" in end:
        row["rt50"], row["rt99"] = end["round_trip_p50"], end["round_trip_p99"]
    late = result.plant("late_ticks")
    if late:
        row["late"] = late[-1].fields
    return row


def median(rows: list[dict], key: str) -> float:
    return statistics.median(row[key] for row in rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--realtime-duration", type=float, default=10.0)
    args = parser.parse_args()
    apply_ros_environment()
    scene = load_scene(DEFAULT_SCENE)
    plan = RunPlan(scene, nodes=("plant", "pll"))

    cases = {
        "headless (`vines simulate` loop)": lambda: headless(scene),
        "lock-step, one process, EventsExecutor": lambda: over_ros(plan, "events"),
        "lock-step, one process, SingleThreadedExecutor": lambda: over_ros(plan, "single"),
        "lock-step, one process per node (`--processes`)": lambda: over_ros(plan, "processes"),
    }
    rows: dict[str, list[dict]] = {name: [] for name in cases}
    for _ in range(args.repeat):  # interleaved, so that machine load hits every case alike
        for name, case in cases.items():
            rows[name].append(case())

    base = median(rows["headless (`vines simulate` loop)"], "wall")
    print(f"Default experiment ({DEFAULT_SCENE}), medians of {args.repeat} interleaved runs\n")
    print(
        "| case | sim time [s] | wall [s] | real-time factor | wall / headless "
        "| wall incl. start-up [s] | round trip p50 / p99 [ms] |"
    )
    print("|---|---|---|---|---|---|---|")
    for name, case_rows in rows.items():
        sim, wall, total = (median(case_rows, k) for k in ("sim", "wall", "total"))
        trip = (
            f"{median(case_rows, 'rt50') * 1e3:.3f} / {median(case_rows, 'rt99') * 1e3:.3f}"
            if "rt50" in case_rows[0]
            else "-"
        )
        print(
            f"| {name} | {sim:.2f} | {wall:.3f} | {sim / wall:.1f} | {wall / base:.1f} "
            f"| {total:.2f} | {trip} |"
        )

    realtime = load_scene(DEFAULT_SCENE, [f"duration={args.realtime_duration}"])
    rt_plan = RunPlan(realtime, mode="realtime", nodes=("plant", "pll"))
    print(
        f"\nReal-time mode, 1 kHz ticks, {args.realtime_duration:g} s of the default experiment, "
        f"medians of {args.repeat} interleaved runs (worst p99 in brackets)\n"
    )
    print("| case | ticks | late (> 1 ms) | lateness p50 [ms] | p99 [ms] | max [ms] |")
    print("|---|---|---|---|---|---|")
    realtime_cases = {"one process, EventsExecutor": "events", "`--processes`": "processes"}
    late_rows: dict[str, list[dict]] = {name: [] for name in realtime_cases}
    for _ in range(args.repeat):
        for name, how in realtime_cases.items():
            late_rows[name].append(over_ros(rt_plan, how)["late"])
    for name, runs in late_rows.items():
        worst = max(run["lateness_p99"] for run in runs)
        print(f"| {name} | {median(runs, 'ticks'):.0f} | {median(runs, 'count'):.0f} "
              f"| {median(runs, 'lateness_p50') * 1e3:.3f} "
              f"| {median(runs, 'lateness_p99') * 1e3:.3f} ({worst * 1e3:.3f}) "
              f"| {median(runs, 'lateness_max') * 1e3:.3f} |")  # fmt: skip


if __name__ == "__main__":
    main()
