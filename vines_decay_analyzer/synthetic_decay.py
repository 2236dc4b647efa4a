"""Synthetic free decays with a known amplitude and frequency law (tests and benchmarks).

v(τ) = C(τ) sin φ(τ) with φ' = Ω(τ) = 1 + ε σ(C̃(τ)), and the exact derivative
v' = C' sin φ + C Ω cos φ. Two laws:

- :func:`linear_law_decay`: C̃ = (C̃0 - K) e^{-k τ} + K and σ = σ0 + σ1 C̃, in closed form;
- :func:`backbone_law_decay`: C̃ from the free flow on the SIM (97) and σ from the corrected
  backbone (66), integrated together with the phase by DOP853 at rtol 1e-12.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

import vines_theory as theory
from vines_msgs_py.params import RigParameters

Array = NDArray[np.float64]


@dataclass(frozen=True)
class SyntheticDecay:
    """Sampled v, v' on τ and the exact laws C̃(τ), Ω(τ) behind them."""

    tau: Array
    v: Array
    v_prime: Array
    C2: Callable[[Array], Array]
    Omega: Callable[[Array], Array]


def linear_law_decay(
    tau: Array,
    *,
    epsilon: float,
    C2_0: float,
    rate: float,
    offset: float,
    sigma0: float,
    sigma1: float,
    phase0: float = 0.3,
) -> SyntheticDecay:
    """C̃ = (C̃0 - K) e^{-k τ} + K (the form of (101)), σ = σ0 + σ1 C̃, phase in closed form."""
    A = C2_0 - offset

    def C2(x):
        return A * np.exp(-rate * x) + offset

    def Omega(x):
        return 1.0 + epsilon * (sigma0 + sigma1 * C2(x))

    integral_C2 = A * (1.0 - np.exp(-rate * tau)) / rate + offset * tau
    phi = phase0 + tau + epsilon * (sigma0 * tau + sigma1 * integral_C2)
    C = np.sqrt(C2(tau))
    C_prime = -rate * A * np.exp(-rate * tau) / (2.0 * C)
    v = C * np.sin(phi)
    v_prime = C_prime * np.sin(phi) + C * Omega(tau) * np.cos(phi)
    return SyntheticDecay(tau, v, v_prime, C2, Omega)


def backbone_law_decay(tau: Array, rig: RigParameters, C2_0: float, phase0: float = 0.3):
    """The first-order free decay on the SIM: D1 C̃ from (97), Ω = 1 + ε σ_R(C̃) (66).

    ``tau`` starts at 0 and must end before the flow reaches C̃_min (where (97) stops).
    """
    from scipy.integrate import solve_ivp

    eps, R, lam = rig.epsilon, rig.R, rig.lam
    k = theory.k_coefficients(R, lam)
    c2_min = float(theory.C2_min(R))

    def slow_rate(C2):
        return -eps * (k["k1"] * C2 + k["k2"] * np.sqrt(np.maximum(C2 - c2_min, 0.0)) + k["k3"])

    def Omega_of(C2):
        return 1.0 + eps * np.asarray(theory.backbone_sigma(C2, R, "right"))

    end = theory.active_phase_end(C2_0, R, lam) / eps
    if tau[0] != 0.0 or tau[-1] >= end:
        raise ValueError(f"tau must run from 0 to below {end:.6g}, where (97) reaches C2_min")

    def rhs(_t, y):
        return [slow_rate(y[0]), Omega_of(y[0])]

    solution = solve_ivp(
        rhs,
        (0.0, float(tau[-1])),
        [C2_0, phase0],
        method="DOP853",
        dense_output=True,
        rtol=1e-12,
        atol=1e-14,
    )
    C2_t, phi = solution.sol(tau)
    C = np.sqrt(C2_t)
    C_prime = slow_rate(C2_t) / (2.0 * C)
    Omega_t = Omega_of(C2_t)
    v = C * np.sin(phi)
    v_prime = C_prime * np.sin(phi) + C * Omega_t * np.cos(phi)

    def C2(x):
        return solution.sol(x)[0]

    def Omega(x):
        return Omega_of(C2(x))

    return SyntheticDecay(tau, v, v_prime, C2, Omega)


def envelope_loss_per_period(decay: SyntheticDecay, tau: float) -> float:
    """Relative loss of the amplitude C over one period starting at ``tau``."""
    period = 2.0 * math.pi / float(decay.Omega(np.array([tau]))[0])
    start, end = decay.C2(np.array([tau, tau + period]))
    return 1.0 - math.sqrt(end / start)


def as_decay_data(decay: SyntheticDecay, rig: RigParameters):
    """The decay as :class:`~vines_decay_analyzer.extraction.DecayData` released at t[0].

    Particle and primary mass move together (w = 0), so v = (1 + ε) q1/b; no impacts.
    """
    from vines_decay_analyzer.extraction import DecayData

    scale = rig.b / (1.0 + rig.epsilon)
    q, q_dot = scale * decay.v, scale * rig.omega0 * decay.v_prime
    t = decay.tau / rig.omega0
    return DecayData(rig, t, q, q_dot, q, q_dot, np.zeros_like(t), release_time=float(t[0]))
