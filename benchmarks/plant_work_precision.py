"""Work-precision of the plant against solve_ivp and Moreau-Jean (docs/benchmarks/plant.md).

Error = max impact-time error and max sampled-q1 error (1 kHz) against an mpmath reference at
40 digits (benchmarks.plant_reference), which is checked against itself at 30 digits. Where
/usr/bin/python3 has Debian's python3-siconos, benchmarks/plant_siconos.py adds Siconos' rows
(one run each, in that interpreter; its JSON output is read back here).

    .venv/bin/python -m benchmarks.plant_work_precision \
        [--quick] [--plot docs/benchmarks/plant_work_precision.png]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks.plant_cases import (
    Result,
    cases,
    impact_time_error,
    run_moreau_jean,
    run_solve_ivp,
    run_vines,
)
from benchmarks.plant_reference import precision_gap, simulate

TOLERANCES = {
    "RK45": (1e-3, 1e-6, 1e-8, 1e-10),
    "DOP853": (1e-3, 1e-6, 1e-8, 1e-10, 1e-12),
    "LSODA": (1e-3, 1e-6, 1e-8, 1e-10, 1e-12),
}
MOREAU_JEAN_STEPS = (1e-3, 1e-4, 1e-5)
SICONOS_PYTHON = "/usr/bin/python3"
SICONOS_SCRIPT = Path(__file__).with_name("plant_siconos.py")


def siconos_runs(case_list) -> dict[str, list[tuple[str, str, float, Result]]]:
    """Per case name: (method, setting, seconds, result) of Siconos, or {} if unavailable."""
    probe = subprocess.run([SICONOS_PYTHON, "-c", "import siconos.kernel"], capture_output=True)
    if probe.returncode != 0:
        print(f"Siconos not importable by {SICONOS_PYTHON}: no Siconos rows")
        return {}
    specs = [
        {
            "name": c.name,
            **{key: getattr(c.rig, key) for key in ("M", "c", "k", "m", "b", "r")},
            "state": list(c.state),
            "amplitude": c.amplitude,
            "omega": c.omega,
            "duration": c.duration,
            "sample_period": 1.0 / c.sample_rate,
        }
        for c in case_list
    ]
    with tempfile.TemporaryDirectory() as tmp:
        cases_json, out_json = Path(tmp, "cases.json"), Path(tmp, "siconos.json")
        cases_json.write_text(json.dumps(specs))
        command = [SICONOS_PYTHON, str(SICONOS_SCRIPT), str(cases_json), str(out_json)]
        subprocess.run(command, check=True)
        results = json.loads(out_json.read_text())["results"]
    runs: dict[str, list] = {}
    for row in results:
        result = Result(np.array(row["impact_times"]), np.array(row["q1"]))
        runs.setdefault(row["case"], []).append(
            (row["method"], row["setting"], row["seconds"], result)
        )
    return runs


def timed(run, repeat: int):
    """(median wall time, result); slow runs (> 1 s) are timed once."""
    start = time.perf_counter()
    result = run()
    times = [time.perf_counter() - start]
    while len(times) < repeat and times[0] < 1.0:
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return statistics.median(times), result


def reference_for(case):
    args = (case.rig, case.state, case.amplitude, 0.0, case.omega, case.duration)
    times = list(case.sample_times())
    high = simulate(*args, times, dps=40)
    low = simulate(*args, times, dps=30)
    ref_times = np.array([float(t) for t in high.impact_times])
    ref_q1 = np.array([float(q) for q in high.q1])
    return ref_times, ref_q1, precision_gap(low, high)


def conditioning(case) -> tuple[float, float]:
    """Largest change of impact times and sampled q1 when one initial value moves by eps b
    (positions; q2 towards the cavity centre) or eps b omega0 (velocities): the floor below
    which no float64 computation of the case can be held."""
    base = run_vines(case)
    rig = case.rig
    inward = 1.0 if case.state[0] - case.state[2] >= 0.0 else -1.0
    nudges = (rig.b, rig.b * rig.omega0, inward * rig.b, rig.b * rig.omega0)
    worst_t = worst_q = 0.0
    for index, nudge in enumerate(nudges):
        state = list(case.state)
        state[index] += sys.float_info.epsilon * nudge
        moved = run_vines(dataclasses.replace(case, state=tuple(state)))
        if len(moved.impact_times) == len(base.impact_times):
            worst_t = max(worst_t, float(np.max(np.abs(moved.impact_times - base.impact_times))))
        worst_q = max(worst_q, float(np.max(np.abs(moved.q1 - base.q1))))
    return worst_t, worst_q


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="cases shortened 10x")
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--plot", metavar="PNG", help="write the work-precision plot")
    args = parser.parse_args(argv)
    rows = []
    case_list = cases(0.1 if args.quick else 1.0)
    siconos = siconos_runs(case_list)
    for case in case_list:
        ref_times, ref_q1, (gap_t, gap_q) = reference_for(case)
        cond_t, cond_q = conditioning(case)
        print(
            f"{case.name}: {len(ref_times)} impacts; reference 30 vs 40 digits: "
            f"impact times {gap_t:.1e} s, q1 {gap_q:.1e} m; an initial value moved by eps b (w0) "
            f"moves impact times by {cond_t:.1e} s, q1 by {cond_q:.1e} m"
        )
        runs = [("vines plant", "exact", lambda c=case: run_vines(c))]
        for method, tolerances in TOLERANCES.items():
            for rtol in tolerances:
                runs.append(
                    (
                        f"solve_ivp {method}",
                        f"rtol {rtol:.0e}",
                        lambda c=case, m=method, t=rtol: run_solve_ivp(c, m, t),
                    )
                )
        for h in MOREAU_JEAN_STEPS:
            runs.append(
                ("Moreau-Jean theta=1/2", f"h {h:.0e} s", lambda c=case, h=h: run_moreau_jean(c, h))
            )
        timed_runs = [(method, setting, *timed(run, args.repeat)) for method, setting, run in runs]
        for method, setting, seconds, result in timed_runs + siconos.get(case.name, []):
            dt = impact_time_error(ref_times, result.impact_times)
            dq = float(np.nanmax(np.abs(result.q1 - ref_q1)))
            rows.append((case.name, method, setting, seconds, len(result.impact_times), dt, dq))
            print(
                f"| {case.name} | {method} | {setting} | {seconds:.4g} | "
                f"{len(result.impact_times)} / {len(ref_times)} | {dt:.2e} | {dq:.2e} |",
                flush=True,
            )
    if args.plot:
        plot(rows, args.plot)
    return 0


def plot(rows, path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(dict.fromkeys(r[0] for r in rows))
    methods = list(dict.fromkeys(r[1] for r in rows))
    fig, axes = plt.subplots(2, len(names), figsize=(6 * len(names), 8), squeeze=False)
    for col, name in enumerate(names):
        for method in methods:
            pts = [r for r in rows if r[0] == name and r[1] == method]
            marker = "*" if method == "vines plant" else "o-"
            for row_index, error_index in ((0, 5), (1, 6)):
                ax = axes[row_index][col]
                errors = [max(r[error_index], 1e-19) for r in pts]
                ax.loglog(
                    [r[3] for r in pts],
                    errors,
                    marker,
                    label=method,
                    markersize=14 if method == "vines plant" else 5,
                )
        axes[0][col].set_title(name)
        axes[0][col].set_ylabel("max impact-time error [s]")
        axes[1][col].set_ylabel("max sampled q1 error [m]")
        axes[1][col].set_xlabel("run time [s]")
    axes[0][0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    print(f"wrote {path}")


if __name__ == "__main__":
    raise SystemExit(main())
