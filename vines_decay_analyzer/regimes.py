"""Regime of each part of a decay, from the impact events and the SIM (Sec. 3.2.1, Fig. 10).

Per envelope peak i (time τ_i, squared amplitude C̃_i, frequency Ω_i) the window is the period
centred on it, [τ_i - π/Ω_i, τ_i + π/Ω_i). The regime is

- ``"inactive"`` if C̃_i < C̃_min (48): below the activation threshold no 2-IPP motion exists;
- ``"active"`` if the window holds exactly two impacts, one on each wall, half a period apart
  and with the same NES amplitude B (within ``symmetry_tolerance``, relative), and the point
  (B̄, C̃_i) lies on the SIM (41) within ``sim_tolerance`` (relative in C̃);
- ``"irregular"`` otherwise.

B is the NES amplitude of the flight after an impact: between impacts w - v = -(1 + ε) q̃2
exactly, and w - v = B Π(Ω τ + ψ) by (31), so the flight speed is |w' - v'| = B Ω, with
w' = rel_vel_after/(b ω0) and v' continuous at the impact.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

import vines_theory as theory
from vines_msgs_py.params import RigParameters

Array = NDArray[np.float64]

REGIMES = ("active", "irregular", "inactive")
SYMMETRY_TOLERANCE = 0.15
"""Default relative tolerance on the impact spacing (vs half a period) and on equal B."""
SIM_TOLERANCE = 0.15
"""Default relative tolerance of C̃ against the SIM C̃(B) (41) at the measured B."""


def flight_speed(
    rig: RigParameters, impact_t: Array, rel_vel_after: Array, t: Array, v_prime: Array
) -> Array:
    """Normalized flight speed |w'⁺ - v'| = B Ω after each impact (31)."""
    w_prime_after = rel_vel_after / (rig.b * rig.omega0)
    return np.abs(w_prime_after - np.interp(impact_t, t, v_prime))


def label_regimes(
    tau_peak: Array,
    Omega: Array,
    C2: Array,
    impact_tau: Array,
    impact_wall: Array,
    impact_speed: Array,
    R: float,
    symmetry_tolerance: float = SYMMETRY_TOLERANCE,
    sim_tolerance: float = SIM_TOLERANCE,
) -> tuple[list[str], Array]:
    """Regime per peak (module docstring) and the mean B of the impacts in its window (NaN
    when there are none); ``impact_speed`` from :func:`flight_speed`."""
    c2_min = float(theory.C2_min(R))
    half_period = math.pi / Omega
    lo = np.searchsorted(impact_tau, tau_peak - half_period, side="left")
    hi = np.searchsorted(impact_tau, tau_peak + half_period, side="left")
    regimes: list[str] = []
    B_mean = np.full(tau_peak.shape, np.nan)
    for i, (a, b) in enumerate(zip(lo, hi, strict=True)):
        B = impact_speed[a:b] / Omega[i]
        if b > a:
            B_mean[i] = float(np.mean(B))
        if C2[i] < c2_min:
            regimes.append("inactive")
        elif b - a == 2 and _on_the_sim_symmetric(
            impact_tau[a:b],
            impact_wall[a:b],
            B,
            half_period[i],
            C2[i],
            R,
            symmetry_tolerance,
            sim_tolerance,
        ):
            regimes.append("active")
        else:
            regimes.append("irregular")
    return regimes, B_mean


def _on_the_sim_symmetric(
    tau: Array,
    wall: Array,
    B: Array,
    half_period: float,
    C2: float,
    R: float,
    symmetry_tolerance: float,
    sim_tolerance: float,
) -> bool:
    """Two impacts on opposite walls, half a period apart, with equal B, and (B̄, C̃) on (41)."""
    if wall[0] == wall[1]:
        return False
    if abs((tau[1] - tau[0]) - half_period) > symmetry_tolerance * half_period:
        return False
    B_mean = 0.5 * (B[0] + B[1])
    if abs(B[1] - B[0]) > symmetry_tolerance * B_mean:
        return False
    return abs(C2 - float(theory.sim_C2(B_mean, R))) <= sim_tolerance * C2
