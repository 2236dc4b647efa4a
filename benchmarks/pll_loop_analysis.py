"""Linearized loop-gain analysis of the PLL on the Table 1 rig (docs/pll.md, "Loop design").

Small-signal model at the phase resonance, in tau = omega0 t, one control period dtau:

- plant phase: phi' = (Omega - Omega_R) - a phi, a = eps lam_eff/2, lam_eff = G/sqrt(C~) (the
  damping that (62) balances at resonance), discretized exactly with Omega held (ZOH);
- detector: e = -K_d phi averaged over one VCO period (trapezoid weights of PhasorDetector),
  K_d = 1/2 for the normalized detectors, (1/2) eps G C for the raw product (83);
- low-pass (85)-(86) ZOH and strictly causal, PI (87) with the ZOH integrator, VCO (89).

Prints crossover frequency, phase margin, the slowest closed-loop pole (as periods per e-fold)
and the frequency ripple the raw product detector's 2 Omega term leaves after the low-pass.

    .venv/bin/python benchmarks/pll_loop_analysis.py
"""

from __future__ import annotations

import math

import numpy as np

import vines_theory as theory
from vines_msgs_py.params import TABLE1
from vines_pll_node.config import PLLConfig, preset


def window_weights(period: float, dtau: float) -> np.ndarray:
    """FIR weights (newest first) of the one-period average of a piecewise-linear signal."""
    n_full = int(period // dtau)
    frac = period / dtau - n_full
    weights = np.zeros(n_full + 2)
    weights[:n_full] += 0.5
    weights[1 : n_full + 1] += 0.5  # trapezoids over the n_full whole intervals
    # partial interval [tau_n - T, tau_{n - n_full}] of length frac dtau, linear interpolant
    weights[n_full] += frac - 0.5 * frac * frac
    weights[n_full + 1] += 0.5 * frac * frac
    return weights * dtau / period


def loop_polynomials(config: PLLConfig, a: float, K_d: float, Omega: float, dtau: float):
    """Numerator and denominator (in z, highest power first) of the open loop L(z)."""
    weights = window_weights(2.0 * math.pi / Omega, dtau)
    w_num = weights  # W(z) = sum w_k z^-k = (sum w_k z^(m-k)) / z^m
    w_den = np.zeros(len(weights))
    w_den[0] = 1.0
    a_l = math.exp(-config.Omega_L * dtau)
    lpf_num, lpf_den = [1.0 - a_l], [1.0, -a_l]
    pi_num, pi_den = [config.K_p, config.K_I * dtau - config.K_p], [1.0, -1.0]
    a_p = math.exp(-a * dtau)
    plant_num, plant_den = [(1.0 - a_p) / a], [1.0, -a_p]
    num = K_d * np.polymul(np.polymul(w_num, lpf_num), np.polymul(pi_num, plant_num))
    den = np.polymul(np.polymul(w_den, lpf_den), np.polymul(pi_den, plant_den))
    return num, den


def analyse(config: PLLConfig, G: float, detector_gain: float) -> dict[str, float]:
    rig = TABLE1
    C2 = float(theory.resonance_amplitude(G, rig.R, rig.lam, "right"))
    sigma = float(theory.backbone_sigma(C2, rig.R, "right"))
    Omega = 1.0 + rig.epsilon * sigma
    a = 0.5 * rig.epsilon * G / math.sqrt(C2)
    dtau = rig.omega0 / config.control_rate
    num, den = loop_polynomials(config, a, detector_gain, Omega, dtau)
    omegas = np.logspace(-5, math.log10(math.pi / dtau), 20000)
    z = np.exp(1j * omegas * dtau)
    L = np.polyval(num, z) / np.polyval(den, z)
    gain = np.abs(L)
    result = {"G": G, "C2": C2, "sigma_R": sigma, "a": a, "K_d": detector_gain}
    above = np.nonzero(gain >= 1.0)[0]
    if len(above) == 0:
        result.update(crossover=math.nan, phase_margin_deg=math.nan)
    else:
        k = above[-1]
        result["crossover"] = float(omegas[k])
        result["phase_margin_deg"] = float(180.0 + np.degrees(np.angle(L[k])))
    poles = np.roots(np.polyadd(den, np.concatenate([np.zeros(len(den) - len(num)), num])))
    slowest = poles[np.argmax(np.abs(poles))]
    rate = -math.log(abs(slowest)) / dtau  # e-fold rate per tau
    result["slowest_pole_periods"] = 1.0 / rate / (2.0 * math.pi)
    result["max_pole_modulus"] = float(np.max(np.abs(poles)))
    return result


def product_ripple(config: PLLConfig, G: float) -> float:
    """Frequency ripple amplitude [normalized] the raw product detector leaves in Omega_c."""
    rig = TABLE1
    C2 = float(theory.resonance_amplitude(G, rig.R, rig.lam, "right"))
    Omega = 1.0 + rig.epsilon * float(theory.backbone_sigma(C2, rig.R, "right"))
    ripple = 0.5 * rig.epsilon * G * math.sqrt(C2)  # amplitude of the 2 Omega term of (83)
    lpf = config.Omega_L / abs(2j * Omega + config.Omega_L)
    return ripple * lpf * abs(config.K_p + config.K_I / (2j * Omega))


def main() -> None:
    G = 1.1
    rig = TABLE1
    C2 = float(theory.resonance_amplitude(G, rig.R, rig.lam, "right"))
    product_gain = 0.5 * rig.epsilon * G * math.sqrt(C2)
    cases = [
        ("default, phasor", preset("default"), 0.5),
        ("table2, normalized", preset("table2"), 0.5),
        ("table2, raw product (83)", preset("table2"), product_gain),
    ]
    print(f"Table 1 rig, G = {G}: theory C~ = {C2:.4f}, product detector gain {product_gain:.3e}")
    header = "case                         crossover[1/tau]  PM[deg]  slowest pole[periods]"
    print(header)
    for name, config, K_d in cases:
        r = analyse(config, G, K_d)
        print(
            f"{name:28s} {r['crossover']:16.4g} {r['phase_margin_deg']:8.1f} "
            f"{r['slowest_pole_periods']:16.4g}"
        )
    print(f"plant pole a = eps lam_eff/2 = {analyse(preset('default'), G, 0.5)['a']:.4g} 1/tau")
    default = preset("default")
    scaled = PLLConfig(K_p=default.K_p * 0.5 / product_gain, K_I=default.K_I * 0.5 / product_gain)
    ripple = product_ripple(scaled, G)
    print(
        "raw product (83) with the default loop bandwidth: Omega_c ripple "
        f"{ripple:.3e} (sigma ripple {ripple / rig.epsilon:.3g})"
    )
    variants = [
        (f"gains x{f}", PLLConfig(K_p=default.K_p * f, K_I=default.K_I * f))
        for f in (0.25, 0.5, 1.0, 2.0, 4.0)
    ]
    variants.append(("K_p x4 only", PLLConfig(K_p=4.0 * default.K_p, K_I=default.K_I)))
    for label, config in variants:
        r = analyse(config, G, 0.5)
        print(
            f"  {label:12s}: crossover {r['crossover']:.4g}, "
            f"PM {r['phase_margin_deg']:.1f} deg, "
            f"slowest pole {r['slowest_pole_periods']:.3g} periods"
        )


if __name__ == "__main__":
    main()
