"""Extraction throughput: a 60 s decay sampled at 1 kHz (target: under 0.5 s, default method).

The decay is the Fig. 9 free decay from the plant core (60 000 samples; the NES is active for
the first ~4 s, the rest is the inactive tail, which is analysed too). Each method is timed
``REPEATS`` times, interleaved, after one warm-up call; medians are quoted.

    .venv/bin/python -m benchmarks.extraction_throughput
"""

from __future__ import annotations

import statistics
import time

from benchmarks.extraction_runs import free_decay
from vines_decay_analyzer.estimators import BIASED_BASELINES, FREQUENCY_METHODS
from vines_decay_analyzer.extraction import extract_backbone

DURATION = 60.0
REPEATS = 7
TARGET_S = 0.5


def main() -> None:
    data = free_decay(DURATION)
    methods = [m for m in FREQUENCY_METHODS if m not in BIASED_BASELINES]
    for method in methods:
        extract_backbone(data, method=method)  # warm-up: imports, caches
    times: dict[str, list[float]] = {m: [] for m in methods}
    points: dict[str, int] = {}
    for _ in range(REPEATS):
        for method in methods:
            start = time.perf_counter()
            report = extract_backbone(data, method=method)
            times[method].append(time.perf_counter() - start)
            points[method] = len(report.points)
    n = data.t.size
    print(f"decay: {DURATION:g} s at 1 kHz = {n} samples; median of {REPEATS} interleaved runs")
    print("| method | points | median time [s] | samples/s | vs default | target < 0.5 s |")
    print("|---|---|---|---|---|---|")
    base = statistics.median(times["default"])
    for method in methods:
        median = statistics.median(times[method])
        verdict = "met" if median < TARGET_S else "missed"
        print(
            f"| {method} | {points[method]} | {median:.3f} | {n / median:.3g} "
            f"| {median / base:.2f} | {verdict} |"
        )


if __name__ == "__main__":
    main()
