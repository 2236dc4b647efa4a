"""The existence bound of the 2-IPP phase resonance: the smallest G the PLL can lock at."""

from __future__ import annotations

import functools
import math
from collections.abc import Callable

from vines_msgs_py.params import RigParameters
from vines_theory import closed_form as theory

GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0


def golden_minimum(f: Callable[[float], float], lo: float, hi: float, xatol: float) -> float:
    """The minimizer of a unimodal ``f`` on [lo, hi] to within ``xatol`` (golden section)."""
    a, b = lo, hi
    c, d = b - GOLDEN * (b - a), a + GOLDEN * (b - a)
    fc, fd = f(c), f(d)
    while b - a > xatol:
        if fc <= fd:
            b, d, fd = d, c, fc
            c = b - GOLDEN * (b - a)
            fc = f(c)
        else:
            a, c, fc = c, d, fd
            d = a + GOLDEN * (b - a)
            fd = f(d)
    return c if fc <= fd else d


@functools.lru_cache(maxsize=32)  # pure in the (frozen) rig; every PLL construction needs it
def existence_bound(rig: RigParameters) -> tuple[float, float]:
    """Smallest G with a phase resonance (63)-(64) on the right branch of the SIM, and its sigma.

    Along the right branch (B >= B_min) the resonant forcing is
    G(B) = (lam C~(B) + (4/pi) R B^2)/sqrt(C~(B)) (62)-(64). Where its minimum has sigma < 0
    (Table 1) it equals the border G_min(sigma) of (55) at that sigma; with sigma > 0 it lies
    above it. Below it the PLL cannot reach a 2-IPP resonance.
    A grid brackets the minimum, a golden-section search refines it (no scipy: this runs at
    the start of every PLL run, docs/benchmarks.md "Start-up").
    """
    R, lam = rig.R, rig.lam
    b_min = float(theory.B_min(R))

    def forcing(B: float) -> float:
        C2 = R * R * B * B + (1.0 - math.pi * B / 2.0) ** 2  # the SIM (41)
        if C2 <= 0.0:  # the SIM touches C~ = 0 at B_min only for R = 0 (r = 1): G -> 0 there
            return math.inf
        return (lam * C2 + 4.0 / math.pi * R * B * B) / math.sqrt(C2)

    grid = [b_min * (1.0 + 0.01 * k) for k in range(301)]
    k = min(range(len(grid)), key=lambda i: forcing(grid[i]))
    lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
    B = min((golden_minimum(forcing, lo, hi, xatol=1e-12), lo, hi), key=forcing)  # lo: B_min
    # at the fold B_min (the minimum on the branch's end) rounding may put C~ below C~_min
    C2 = max(float(theory.sim_C2(B, R)), float(theory.C2_min(R)))
    return forcing(B), float(theory.backbone_sigma(C2, R, "right"))
