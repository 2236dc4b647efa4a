"""Speed of the plant alone (docs/benchmarks/plant.md): us per impact, us per sample, RTF.

Cases (a) and (b) of benchmarks.plant_cases, medians of interleaved repeats on one core:
- no samples: wall time / impacts = us per impact (all event work included);
- 1 kHz samples in one call, and in 1 ms control steps (the closed-loop pattern): real-time
  factor = simulated time / wall time;
- 100 kHz samples: (time - time without samples) / samples = us per sample;
- solve_ivp DOP853 at rtol 1e-10 on the same case, side by side, for the ratio;
- a contact-free free decay (b = 1 m) of 10 s and 1000 s: the cost does not grow with
  simulated time.

    .venv/bin/python -m benchmarks.plant_speed [--repeat 7]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from benchmarks.plant_cases import cases, run_solve_ivp
from vines_msgs_py.params import RigParameters
from vines_msgs_py.state import PlantState
from vines_rig_sim.plant import ImpactPlant


def plant_run(case, sample_rate: float = 0.0, control_step: float = 0.0) -> int:
    """One run; returns the number of impacts."""
    plant = ImpactPlant(case.rig, PlantState(*case.state))
    if case.amplitude:
        plant.add_segment(case.segment)
    impacts = 0
    if control_step:
        steps = round(case.duration / control_step)
        per_step = max(1, round(sample_rate * control_step))
        for n in range(1, steps + 1):
            t_n = n * control_step
            times = t_n - control_step * (np.arange(per_step)[::-1] / per_step)
            plant.advance_to(t_n, times)
            impacts += sum(e.type == "impact" for e in plant.pop_events())
        return impacts
    times = np.arange(round(case.duration * sample_rate) + 1) / sample_rate if sample_rate else None
    plant.advance_to(case.duration, times)
    return sum(e.type == "impact" for e in plant.pop_events())


def medians(runs: dict, repeat: int) -> dict:
    """Median wall time of each run, the runs interleaved."""
    times = {name: [] for name in runs}
    for _ in range(repeat):
        for name, run in runs.items():
            start = time.perf_counter()
            run()
            times[name].append(time.perf_counter() - start)
    return {name: statistics.median(t) for name, t in times.items()}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args(argv)
    print(
        "| case | impacts | us/impact | us/sample | RTF 1 kHz (one call) "
        "| RTF 1 kHz (1 ms steps) | DOP853 rtol 1e-10 [s] | plant [s] | ratio |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for case in cases():
        impacts = plant_run(case)
        runs = {
            "none": lambda c=case: plant_run(c),
            "1k": lambda c=case: plant_run(c, 1000.0),
            "1k_steps": lambda c=case: plant_run(c, 1000.0, 1e-3),
            "100k": lambda c=case: plant_run(c, 1e5),
            "dop853": lambda c=case: run_solve_ivp(c, "DOP853", 1e-10),
        }
        t = medians(runs, args.repeat)
        n_100k = round(case.duration * 1e5) + 1
        print(
            f"| {case.name} | {impacts} | {1e6 * t['none'] / impacts:.1f} | "
            f"{1e6 * (t['100k'] - t['none']) / n_100k:.3f} | {case.duration / t['1k']:.0f} | "
            f"{case.duration / t['1k_steps']:.0f} | {t['dop853']:.3f} | {t['1k']:.4f} | "
            f"{t['dop853'] / t['1k']:.0f}x |",
            flush=True,
        )
    wide = RigParameters(b=1.0)
    for duration in (10.0, 1000.0):

        def free(duration=duration):
            plant = ImpactPlant(wide, PlantState(0.01, 0.0, 0.0, 0.0))
            plant.advance_to(duration)

        (seconds,) = medians({"free": free}, args.repeat).values()
        print(
            f"contact-free free decay, {duration:g} s simulated, no samples: {1e6 * seconds:.0f} us"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
