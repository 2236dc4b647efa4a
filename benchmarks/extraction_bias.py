"""Bias of each frequency method, and residuals against (66) and the stepped-PLL backbone.

1. Synthetic decay with a known law (as in tests/test_extraction_synthetic.py): C̃ of the form
   (101) at the rig's rate ε α̃ from 1.8 to 0.08 (4-7 % amplitude loss per period),
   σ = -1.5 + 0.4 C̃; bias = σ̂ - σ(τ_peak) at every envelope peak.
2. Synthetic first-order decay on the SIM: C̃ from (97), σ from (66), from C̃_max down to
   C̃_min; bias split at 3 C̃_min (below, dσ/dτ reaches 0.25 per period).
3. Plant decays (default experiment: PLL at G = 1.1, release, free decay; and the Fig. 9 free
   decay): residuals of the active points against (66) and against the settled stepped-PLL
   points (vines_experiment.backbone_steps), and the NES damping.

    .venv/bin/python -m benchmarks.extraction_bias [--plots DIR]
"""

from __future__ import annotations

import argparse
import math

import numpy as np

import vines_theory as theory
from benchmarks.extraction_runs import default_experiment, free_decay, stepped_reference
from vines_decay_analyzer import estimators, synthetic_decay
from vines_decay_analyzer.extraction import extract_backbone
from vines_msgs_py.params import TABLE1

EPS, R, LAM = TABLE1.epsilon, TABLE1.R, TABLE1.lam
DTAU = TABLE1.omega0 / 1000.0
METHODS = tuple(estimators.FREQUENCY_METHODS)


def _fmt(x: float | None, spec: str = "+.2e") -> str:
    return "n/a" if x is None or not math.isfinite(x) else format(x, spec)


def linear_law():
    alpha = float(theory.alpha_tilde(R, LAM))
    rate, offset = EPS * alpha, float(theory.K_tilde(R)) / alpha
    tau = np.arange(0.0, math.log((1.8 - offset) / (0.08 - offset)) / rate, DTAU)
    return synthetic_decay.linear_law_decay(
        tau, epsilon=EPS, C2_0=1.8, rate=rate, offset=offset, sigma0=-1.5, sigma1=0.4
    )


def backbone_law():
    C2_0 = float(theory.C2_max(R))
    end = theory.active_phase_end(C2_0, R, LAM) / EPS
    return synthetic_decay.backbone_law_decay(np.arange(0.0, 0.999 * end, DTAU), TABLE1, C2_0)


def synthetic_bias_table(title: str, decay, split_C2: float | None) -> None:
    tau_peak, C2 = estimators.envelope_peaks(decay.tau, decay.v, decay.v_prime)
    print(f"\n### {title}\n")
    if split_C2 is None:
        print("| method | points | max abs bias | median bias |")
        print("|---|---|---|---|")
    else:
        print(f"| method | points | max abs bias, C̃ > {split_C2:.3g} | median | max abs, all |")
        print("|---|---|---|---|---|")
    for method in METHODS:
        Omega = estimators.instantaneous_frequency(
            method, decay.tau, decay.v, decay.v_prime, tau_peak
        )
        bias = (Omega - decay.Omega(tau_peak)) / EPS
        kept = np.isfinite(bias)
        label = f"{method} (pitfall)" if method in estimators.BIASED_BASELINES else method
        if split_C2 is None:
            print(
                f"| {label} | {kept.sum()}/{bias.size} | {np.max(np.abs(bias[kept])):.2e} "
                f"| {np.median(bias[kept]):+.2e} |"
            )
        else:
            upper = kept & (C2 > split_C2)
            print(
                f"| {label} | {kept.sum()}/{bias.size} | {np.max(np.abs(bias[upper])):.2e} "
                f"| {np.median(bias[upper]):+.2e} | {np.max(np.abs(bias[kept])):.2e} |"
            )


def plant_table(title: str, data, reference) -> None:
    print(f"\n### {title}\n")
    print(
        "| method | active pts | σ̂-σ(66) median | max abs | σ̂-σ_PLL median | max abs (n) "
        "| D_NES meas./theory |"
    )
    print("|---|---|---|---|---|---|---|")
    for method in METHODS:
        report = extract_backbone(data, method=method, reference_points=reference)
        s, ref = report.sigma_residual, report.reference.residual
        label = f"{method} (pitfall)" if method in estimators.BIASED_BASELINES else method
        print(
            f"| {label} | {s.count} | {_fmt(s.median, '+.4f')} | {_fmt(s.max, '.4f')} "
            f"| {_fmt(ref.median, '+.4f')} | {_fmt(ref.max, '.4f')} ({ref.count}) "
            f"| {_fmt(report.nes_damping_scale, '.3f')} |"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plots", metavar="DIR", help="write the default experiment's plots")
    args = parser.parse_args()

    synthetic_bias_table("Synthetic decay, σ = -1.5 + 0.4 C̃, rate ε α̃ (101)", linear_law(), None)
    synthetic_bias_table(
        "Synthetic first-order decay on the SIM: (97) and (66), from C̃_max",
        backbone_law(),
        3.0 * float(theory.C2_min(R)),
    )
    reference = stepped_reference()
    print("\nStepped-PLL reference (C̃, σ_c) and (66) at the same C̃:\n")
    print("| C̃ | σ_c (PLL) | σ (66) | σ_c - σ(66) |")
    print("|---|---|---|---|")
    for C2, sigma in reference:
        s66 = float(theory.backbone_sigma(C2, R, "right"))
        print(f"| {C2:.4f} | {sigma:+.4f} | {s66:+.4f} | {sigma - s66:+.4f} |")

    data, release = default_experiment()
    plant_table(
        f"Default experiment (PLL G = 1.1, release at t = {release:.4f} s)", data, reference
    )
    plant_table("Fig. 9 free decay (no PLL)", free_decay(10.0), reference)
    if args.plots:
        from vines_decay_analyzer.backbone_plots import write_plots

        report = extract_backbone(data, reference_points=reference)
        for path in write_plots(report, data, args.plots):
            print(f"wrote {path}")


if __name__ == "__main__":
    main()
