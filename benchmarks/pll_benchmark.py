"""PLL benchmarks on the Table 1 rig from the Fig. 9 initial conditions (docs/benchmarks/pll.md).

1. lock/settle time and residual phase error: default gains, Table 2 preset (normalized and raw
   product detector), and the default gains for G in {0.96, 1.0, 1.1, 1.3, 1.6, 2.0};
2. gain independence of the settled sigma: K_p x {1/4, 1, 4}, phasor vs product detectors;
3. stepped-G backbone points (vines backbone-steps) with both phase references;
4. wall time of the whole default experiment headless (lock + settle + release + decay to
   inactivity), median of repeated runs, with and without 1 kHz output samples;
5. plots: docs/benchmarks/pll_default_run.png and docs/benchmarks/backbone_steps.png.

    .venv/bin/python benchmarks/pll_benchmark.py [--repeat 7] [--plots docs/benchmarks]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import vines_theory as theory
from vines_cli.backbone_steps import plot_points
from vines_experiment.backbone_steps import stepped_backbone
from vines_experiment.closed_loop import pll_scene, run_scene_loop
from vines_experiment.end_rule import EndSettings
from vines_experiment.regime import impact_regime
from vines_msgs_py.params import FIG9_NORMALIZED_STATE, TABLE1
from vines_msgs_py.state import PlantState
from vines_pll_node.config import preset

RIG = TABLE1
FIG9 = PlantState(*RIG.from_normalized_state(*FIG9_NORMALIZED_STATE))
PERIOD = 2.0 * math.pi / RIG.omega0
PRODUCT_GAIN = 0.5 * RIG.epsilon * 1.1 * math.sqrt(0.2007)  # (1/2) eps G C at the G = 1.1 lock


def run(G=1.1, duration=120.0, sample_rate=0.0, name="default", decay_duration=None, **settings):
    end = EndSettings() if decay_duration is None else EndSettings(decay_duration=decay_duration)
    scene = pll_scene(RIG, FIG9, preset(name, **settings), G, duration, sample_rate, end=end)
    return run_scene_loop(scene)


def _times(result) -> str:
    lock, settle = result.event("lock"), result.event("settle")
    fail = result.event("cannot_lock")
    cells = []
    for event in (lock, settle):
        cells.append(f"{event.t / PERIOD:.1f} ({event.t:.2f} s)" if event else "-")
    cells.append(f"{settle.phase_error:.2e}" if settle else "-")
    cells.append(f"{settle.C2:.5f}" if settle else "-")
    cells.append(f"{settle.sigma_c:.5f}" if settle else "-")
    if settle:
        T = 2.0 * math.pi / (RIG.omega0 * settle.Omega_c)
        cells.append(impact_regime(result.plant_events, settle.t - 20 * T, settle.t, T))
    else:
        cells.append(fail.reason if fail else "")
    return " | ".join(cells)


def lock_table() -> None:
    print("\n### Lock and settle (periods of the linear oscillator, simulated seconds)\n")
    print("| case | lock | settle | residual phase error [rad] | C~ | sigma_c | regime / note |")
    print("|---|---|---|---|---|---|---|")
    long = {"lock_timeout": 200.0, "settle_timeout": 250.0}
    cases = [
        ("default, G = 1.1", run()),
        ("table2 (normalized detector), G = 1.1", run(name="table2", duration=300.0, **long)),
        (
            "table2 gains, raw product (83), G = 1.1",
            run(name="table2", duration=300.0, detector="product", **long),
        ),
    ]
    for G in (0.96, 1.0, 1.3, 1.6, 2.0):
        cases.append((f"default, G = {G}", run(G=G)))
    for name, result in cases:
        print(f"| {name} | {_times(result)} |")


def gain_table() -> None:
    print("\n### Gain independence of the settled state (settle tolerance 1e-4), G = 1.1\n")
    print("| detector | K_p factor | lock [periods] | sigma_c | C~ | phase error | outcome |")
    print("|---|---|---|---|---|---|---|")
    base = preset("default")
    tight = {"settle_tolerance": 1e-4, "settle_timeout": 80.0, "decay_duration": 0.0}
    for detector, scale in (("phasor", 1.0), ("product_normalized", 1.0), ("product", None)):
        scale = scale if scale is not None else 0.5 / PRODUCT_GAIN
        for factor in (0.25, 1.0, 4.0):
            result = run(
                duration=90.0,
                detector=detector,
                K_p=base.K_p * factor * scale,
                K_I=base.K_I * scale,
                **tight,
            )
            lock, settle, fail = (result.event(k) for k in ("lock", "settle", "cannot_lock"))
            lock_cell = f"{lock.t / PERIOD:.1f}" if lock else "-"
            if settle:
                cells = (
                    f"{settle.sigma_c:.6f} | {settle.C2:.6f} | {settle.phase_error:.2e} | settled"
                )
            else:
                cells = f"- | - | - | {fail.reason if fail else 'no settle'}"
            print(f"| {detector} | {factor} | {lock_cell} | {cells} |")


def backbone_table(plots: str | None) -> None:
    print("\n### Stepped-G backbone points (vines backbone-steps, settle tolerance 3e-5)\n")
    print("| reference | G | regime | C~ | C~ (64) | sigma_c | sigma (66) at C~ | settle [s] |")
    print("|---|---|---|---|---|---|---|---|")
    results = {}
    for reference in ("displacement", "force"):
        points = stepped_backbone(RIG, phase_reference=reference)
        results[reference] = points
        for p in points:
            if p.status != "settled":
                print(f"| {reference} | {p.G} | cannot lock: {p.reason} | | | | | |")
                continue
            print(
                f"| {reference} | {p.G} | {p.regime} | {p.C2:.5f} | {p.C2_theory:.5f} | "
                f"{p.sigma_c:.5f} | {p.sigma_theory:.5f} | {p.settle_time:.1f} |"
            )
    if plots:
        print(f"\n(plot: {plot_points(results, RIG, plots)})")


def wall_time_table(repeat: int) -> None:
    print(f"\n### Wall time of the default experiment headless (median of {repeat})\n")
    print(
        "| output | simulated [s] | stop | control steps | impacts | wall median [s] | min | max |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for sample_rate in (0.0, 1000.0):
        walls, result = [], None
        for _ in range(repeat):
            start = time.perf_counter()
            result = run(sample_rate=sample_rate)
            walls.append(time.perf_counter() - start)
        impacts = sum(e.type == "impact" for e in result.plant_events)
        print(
            f"| {'none' if sample_rate == 0 else '1 kHz samples'} | {result.t_end:.2f} | "
            f"{result.stop_reason} | {result.control_steps} | {impacts} | "
            f"{statistics.median(walls):.3f} | {min(walls):.3f} | {max(walls):.3f} |"
        )


def plot_default_run(directory: str) -> str:
    from pathlib import Path

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    result = run(sample_rate=1000.0)
    rows = result.pll_rows
    t = np.array([r[0] for r in rows])
    fig, axes = plt.subplots(4, 1, figsize=(7.0, 8.0), sharex=True)
    s = result.samples
    v = (s.q1 + RIG.epsilon * s.q2) / RIG.b
    axes[0].plot(s.t, v, lw=0.4)
    axes[0].set_ylabel("v")
    axes[1].semilogy(t, np.abs([r[4] for r in rows]) + 1e-9, lw=0.7)
    axes[1].axhline(math.radians(1.0), color="k", ls=":", lw=1)
    axes[1].set_ylabel("|phase error| [rad]")
    axes[2].plot(t, [r[3] for r in rows], lw=0.7)
    C2 = float(theory.resonance_amplitude(1.1, RIG.R, RIG.lam, "right"))
    axes[2].axhline(float(theory.backbone_sigma(C2, RIG.R, "right")), color="k", ls=":", lw=1)
    axes[2].set_ylabel("sigma_c")
    axes[3].plot(t, np.square([r[5] for r in rows]), lw=0.7)
    axes[3].axhline(C2, color="k", ls=":", lw=1)
    axes[3].set_ylabel("C~ (fundamental)")
    axes[3].set_xlabel("t [s]")
    for event in result.pll_events:
        for ax in axes:
            ax.axvline(event.t, color="C3", lw=0.6, alpha=0.6)
    axes[0].set_title("default experiment: lock, settle, release (red lines); dotted: theory")
    fig.tight_layout()
    out = Path(directory) / "pll_default_run.png"
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return str(out)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7)
    parser.add_argument("--plots", default=None, help="directory for the PNGs")
    args = parser.parse_args()
    lock_table()
    gain_table()
    backbone_table(args.plots)
    wall_time_table(args.repeat)
    if args.plots:
        print(f"\n(plot: {plot_default_run(args.plots)})")


if __name__ == "__main__":
    main()
