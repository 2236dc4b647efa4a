"""The impact pattern of a settled motion: the symmetric 2-IPP regime the paper analyses,
or what else the PLL locked on."""

from __future__ import annotations

import itertools

from vines_msgs_py.events import PlantEvent

SYMMETRY_TOLERANCE = 0.01
"""Relative tolerance on impact spacing (half a period) and speed for a symmetric 2-IPP motion."""


def impact_regime(events: list[PlantEvent], t_start: float, t_end: float, period: float) -> str:
    """Impact pattern in (t_start, t_end]: "symmetric 2-IPP" (the paper's regime: walls
    alternating, impacts half a period apart with equal speeds), "asymmetric 2-IPP",
    "<k> impacts per period" or "no impacts"."""
    impacts = [e for e in events if e.type == "impact" and t_start < e.t <= t_end]
    if not impacts:
        return "no impacts"
    per_period = len(impacts) * period / (t_end - t_start)
    if abs(per_period - 2.0) > 0.1:
        return f"{per_period:.2f} impacts per period"
    times = [e.t for e in impacts]
    spacing_ok = all(
        abs((b - a) / period - 0.5) <= 0.5 * SYMMETRY_TOLERANCE
        for a, b in itertools.pairwise(times)
    )
    alternating = all(a.wall == -b.wall for a, b in itertools.pairwise(impacts))
    speeds = [abs(e.rel_vel_before) for e in impacts]
    equal = max(speeds) - min(speeds) <= SYMMETRY_TOLERANCE * max(speeds)
    return "symmetric 2-IPP" if spacing_ok and alternating and equal else "asymmetric 2-IPP"
