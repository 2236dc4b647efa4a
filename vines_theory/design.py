"""Design rules for the VI NES, Steps 1-3 of Sec. 6, Eqs. (117)-(123), with ERRATA item 12.

Given the LO (M, c, k), the desired operating range q1_min < q1 < q1_max of the primary mass
and the desired damping ratio D_d = D_LO-NES, choose R (hence r), the half cavity width b and
the particle mass m.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

from vines_msgs_py.checks import bounded_number
from vines_msgs_py.errors import VinesError
from vines_msgs_py.params import (
    EPSILON_SMALL_LIMIT,
    RANGES,
    TABLE1,
    ParameterError,
    RigParameters,
)
from vines_theory import closed_form as theory


class DesignError(VinesError, ValueError):
    """The design request cannot be met (the message gives the reason)."""


@dataclass(frozen=True)
class DesignResult:
    """Outcome of :func:`design_nes`; lengths in m, masses in kg, rates in 1/s."""

    R_opt: float  # restitution parameter used (the optimum of Step 1 unless R was given)
    r_opt: float  # coefficient of restitution (119)
    b_min: float  # lower bound of (120), exclusive
    b_max: float  # upper bound of (120), inclusive
    b: float  # recommended half cavity width: b_max (the only admissible value if degenerate)
    b_degenerate: bool  # True when xi(R) equals the ratio and (120) is the single point b_max
    epsilon: float  # mass ratio (122)
    m: float  # particle mass (123)
    D_LO: float  # damping ratio of the LO alone (114)
    D_NES: float  # damping ratio the NES must add (121)
    D_LO_NES: float  # = the desired damping (113)
    C2_min: float  # activation threshold C̃_min(R) (48)
    C2_max: float  # upper stability border C̃_max(R) (56)
    q1_activation: float  # b sqrt(C̃_min): below this amplitude the NES is inactive (117)
    q1_upper_border: float  # b sqrt(C̃_max): upper stability border of the SIM (117)
    alpha: float  # slow-time decay rate α̃ (102)
    decay_rate: float  # envelope decay rate of q1, α̃ ε ω0 / 2 = D_LO-NES ω0 (112)
    warnings: list[str] = field(default_factory=list)

    def rig(self, M: float, c: float, k: float) -> RigParameters:
        """The designed rig (with the recommended b)."""
        return RigParameters(M=M, c=c, k=k, m=self.m, b=self.b, r=self.r_opt)

    def as_dict(self) -> dict:
        return asdict(self)


Q1_RANGE = RANGES["b"]
"""Allowed range of q1_min and q1_max [m]: that of the cavity b they design (b is a multiple
of them), which keeps the ratio, hence R_opt and C2_min, far from underflow."""


def _positive(name: str, value: float) -> float:
    value = float(value)
    if not math.isfinite(value) or value <= 0.0:
        raise DesignError(f"{name} must be a finite number > 0, got {value}")
    return value


def _amplitude(name: str, value: float) -> float:
    value = _positive(name, value)
    return bounded_number(name, value, DesignError, Q1_RANGE[0], maximum=Q1_RANGE[1], unit="m")


def design_nes(
    q1_max: float,
    q1_min: float,
    damping: float,
    rig_lo: tuple[float, float, float] = (TABLE1.M, TABLE1.c, TABLE1.k),
    R: float | None = None,
) -> DesignResult:
    """NES design for the operating range (q1_min, q1_max) [m] and damping ratio ``damping``.

    ``rig_lo`` is the LO (M [kg], c [N s/m], k [N/m]), Table 1 by default. Step 1: R_opt with
    ξ(R_opt) = q1_max/q1_min (118). Equality makes both bounds of (120) equal (ERRATA 12): b is
    then the single value q1_min/sqrt(C̃_min) and ``b_degenerate`` is set. Passing ``R`` < R_opt
    instead gives a non-empty b interval. Step 3: ε from (121)/(122), m = ε M (123).
    """
    q1_max, q1_min = _amplitude("q1_max", q1_max), _amplitude("q1_min", q1_min)
    damping = _positive("damping", damping)
    if damping >= 1.0:  # a damping ratio of 1 is critical: nothing left to oscillate
        raise DesignError(f"damping must be a ratio below 1 (critical damping), got {damping}")
    try:
        lo = RigParameters(M=rig_lo[0], c=rig_lo[1], k=rig_lo[2])
    except ParameterError as exc:
        raise DesignError(f"LO parameters: {exc}") from None
    if q1_min >= q1_max:
        raise DesignError(f"q1_min = {q1_min} m must be smaller than q1_max = {q1_max} m")
    notes: list[str] = []

    # Step 1: restitution (116), (118), (119)
    ratio = q1_max / q1_min
    if ratio <= theory.XI_MIN:
        R_opt = 1.0
        notes.append(
            f"q1_max/q1_min = {ratio:.4g} <= xi_min = {theory.XI_MIN:.4g}: Step 1 falls back to "
            "R -> 1 (r -> 0), a plastic impact for which the 2-impacts-per-period analysis is "
            "invalid; widen the operating range"
        )
    else:
        R_opt = float(theory.R_from_xi(ratio))
    if R is not None:
        R = float(R)
        if not 0.0 < R <= R_opt:
            raise DesignError(
                f"R must lie in (0, R_opt = {R_opt:.6g}] so that xi(R) >= q1_max/q1_min, got {R}"
            )
        R_opt = R
    c2_min, c2_max = float(theory.C2_min(R_opt)), float(theory.C2_max(R_opt))

    # Step 2: cavity (117), (120)
    b_max = q1_min / math.sqrt(c2_min)
    b_min = q1_max / math.sqrt(c2_max)
    degenerate = b_min >= b_max * (1.0 - 1e-9)
    if degenerate:
        b_min = b_max
        notes.append(
            f"xi(R_opt) equals q1_max/q1_min, so the b interval of (120) degenerates to the single "
            f"value b = q1_min/sqrt(C2_min) = {b_max:.6g} m (ERRATA 12); choose R < R_opt "
            "for a range of b"
        )

    # Step 3: particle mass (113)-(115), (121)-(123)
    d_lo = lo.c / (2.0 * math.sqrt(lo.k * lo.M))
    d_nes = damping - d_lo
    if d_nes <= 0.0:
        raise DesignError(
            f"desired damping {damping:.6g} must exceed the LO's own damping D_LO = {d_lo:.6g}: "
            "no NES is needed for it"
        )
    epsilon = d_nes * math.pi / 2.0 * (R_opt**2 + math.pi**2 / 4.0) / R_opt
    if epsilon > EPSILON_SMALL_LIMIT:
        notes.append(
            f"mass ratio eps = {epsilon:.4g} > {EPSILON_SMALL_LIMIT}: the first-order analysis "
            "behind the design rules is not reliable; ask for less damping"
        )
    lam = lo.c / (epsilon * lo.M * lo.omega0)
    alpha = float(theory.alpha_tilde(R_opt, lam))
    return DesignResult(
        R_opt=R_opt,
        r_opt=float(theory.r_from_R(R_opt)),
        b_min=b_min,
        b_max=b_max,
        b=b_max,
        b_degenerate=degenerate,
        epsilon=epsilon,
        m=epsilon * lo.M,
        D_LO=d_lo,
        D_NES=d_nes,
        D_LO_NES=damping,
        C2_min=c2_min,
        C2_max=c2_max,
        q1_activation=b_max * math.sqrt(c2_min),
        q1_upper_border=b_max * math.sqrt(c2_max),
        alpha=alpha,
        decay_rate=0.5 * alpha * epsilon * lo.omega0,
        warnings=notes,
    )
