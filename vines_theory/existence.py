"""The existence bound of the 2-IPP phase resonance: the smallest G the PLL can lock at."""

from __future__ import annotations

import functools
import math

from vines_msgs_py.params import RigParameters
from vines_theory import closed_form as theory


@functools.lru_cache(maxsize=32)  # pure in the (frozen) rig; every PLL construction needs it
def existence_bound(rig: RigParameters) -> tuple[float, float]:
    """Smallest G with a phase resonance (63)-(64) on the right branch of the SIM, and its sigma.

    Along the right branch (B >= B_min) the resonant forcing is
    G(B) = (lam C~(B) + (4/pi) R B^2)/sqrt(C~(B)) (62)-(64); its minimum equals the existence
    bound G_min(sigma) of (55) at that sigma. Below it the PLL cannot reach a 2-IPP resonance.
    """
    R, lam = rig.R, rig.lam
    b_min = float(theory.B_min(R))

    def forcing(B: float) -> float:
        C2 = float(theory.sim_C2(B, R))
        if C2 <= 0.0:  # the SIM touches C~ = 0 at B_min only for R = 0 (r = 1): G -> 0 there
            return math.inf
        return (lam * C2 + 4.0 / math.pi * R * B * B) / math.sqrt(C2)

    grid = [b_min * (1.0 + 0.01 * k) for k in range(301)]
    k = min(range(len(grid)), key=lambda i: forcing(grid[i]))
    lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
    from scipy.optimize import minimize_scalar  # scipy only when a PLL is built

    best = minimize_scalar(forcing, bounds=(lo, hi), method="bounded", options={"xatol": 1e-12})
    C2 = float(theory.sim_C2(best.x, R))
    return float(best.fun), float(theory.backbone_sigma(C2, R, "right"))
