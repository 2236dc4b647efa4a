"""Closed-form theory of the LO-VI NES (Secs. 3, 4 and 6 of the paper), corrected per ERRATA.

Notation: ``C2`` is the paper's C̃ = C² (squared amplitude of the barycenter v), ``B`` the NES
amplitude, ``R = (1-r)/(1+r)`` (40), ``lam`` = λ, ``sigma`` = σ with Ω = 1 + εσ (24), ``G`` the
normalized forcing level and ``tau1 = ε τ`` the slow time. ``branch`` selects the SIM branch:
``"right"`` is B > B_min, ``"left"`` is B < B_min.

Corrections applied by default (ERRATA items): (47) B(C̃) with sqrt(2/π B_min)·sqrt(C̃ - C̃_min)
[1]; k5 = (4/π) sqrt(2/π B_min) (1 - π B_min) [2]; A2 with +8σ and A1 with -(16/π)σ in (55)
[3, 4, 5]; K̃ with R² in (102) [6]; the sign of K̃ in (103) and (109) [7, 8]; (111) with -K̃ b²/α̃
inside and the sine outside the root [9]. ``*_as_printed`` variants exist only to show the typos.

Every function takes numpy arrays (broadcast) unless it says "scalar". Where a quantity does not
exist (a SIM point below C̃_min, a branch without resonance) the result is NaN, as documented.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from vines_msgs_py.errors import VinesError

Branch = Literal["right", "left"]
Array = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

PI = math.pi
XI_MIN = (PI**2 + 4.0) / (PI**2 - 4.0)
"""Minimum of ξ(R) on 0 < R <= 1, attained at R = 1 (116)."""
B_STAR = 2.0 * PI / (PI**2 - 4.0)
"""NES amplitude at the upper stability border C̃_max, the same for every R (ERRATA)."""


class TheoryError(VinesError, ValueError):
    """An argument of a theory function is outside its domain (the message names it)."""


# --- argument checks -------------------------------------------------------------------------
def _array(name: str, value: ArrayLike, lo: float = -math.inf, hi: float = math.inf) -> Array:
    """``value`` as a float array, all finite and within [lo, hi], else :class:`TheoryError`."""
    try:
        x = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise TheoryError(f"{name} must be a number or array of numbers, got {value!r}") from None
    bad = ~np.isfinite(x) | (x < lo) | (x > hi)
    if np.any(bad):
        first = x[bad].flat[0] if x.ndim else float(x)
        where = f" ({np.count_nonzero(bad)} of {x.size} values)" if x.ndim else ""
        rule = "be finite" if not np.isfinite(first) else f"lie in [{lo}, {hi}]"
        raise TheoryError(f"{name} must {rule}, got {first}{where}")
    return x


def _sign(branch: str) -> float:
    """+1 for the right branch (B > B_min), -1 for the left branch (B < B_min)."""
    if branch == "right":
        return 1.0
    if branch == "left":
        return -1.0
    raise TheoryError(f"branch must be 'right' or 'left', got {branch!r}")


def _out(x: Array) -> Array | float:
    return float(x) if np.ndim(x) == 0 else x


# --- restitution and the slow invariant manifold (SIM) ---------------------------------------
def R_from_r(r: ArrayLike) -> Array | float:
    """R = (1 - r)/(1 + r) for a coefficient of restitution r in [0, 1] (40)."""
    r = _array("r", r, 0.0, 1.0)
    return _out((1.0 - r) / (1.0 + r))


def r_from_R(R: ArrayLike) -> Array | float:
    """Inverse of (40), r = (1 - R)/(1 + R) for R in [0, 1] (119)."""
    R = _array("R", R, 0.0, 1.0)
    return _out((1.0 - R) / (1.0 + R))


def _sim_scale(R: Array) -> Array:
    """R² + π²/4, the curvature of the SIM: C̃ - C̃_min = (R² + π²/4)(B - B_min)²."""
    return R**2 + PI**2 / 4.0


def B_min(R: ArrayLike) -> Array | float:
    """NES amplitude at the SIM minimum, B_min = (π/2)/(R² + π²/4) (48)."""
    R = _array("R", R, 0.0, 1.0)
    return _out((PI / 2.0) / _sim_scale(R))


def C2_min(R: ArrayLike) -> Array | float:
    """Activation threshold C̃_min = R²/(R² + π²/4) (48), lower stability border (56)."""
    R = _array("R", R, 0.0, 1.0)
    return _out(R**2 / _sim_scale(R))


def C2_max(R: ArrayLike) -> Array | float:
    """Upper stability border C̃_max = (R² π² + 4)/(π²/2 - 2)² (56); equals C̃(B*) of (41)."""
    R = _array("R", R, 0.0, 1.0)
    return _out((R**2 * PI**2 + 4.0) / (PI**2 / 2.0 - 2.0) ** 2)


def sim_C2(B: ArrayLike, R: ArrayLike) -> Array | float:
    """The SIM, C̃ = R² B² + (1 - π B/2)² (41)."""
    B = _array("B", B, 0.0)
    R = _array("R", R, 0.0, 1.0)
    return _out(R**2 * B**2 + (1.0 - PI * B / 2.0) ** 2)


def sim_B(C2: ArrayLike, R: ArrayLike, branch: Branch = "right") -> Array | float:
    """NES amplitude on the SIM, B = B_min ± sqrt(2/π B_min) sqrt(C̃ - C̃_min) (47, corrected).

    ``+`` on the right branch, ``-`` on the left; NaN where C̃ < C̃_min (no SIM point), and on the
    left branch also where B would be negative (C̃ > 1).
    """
    sign = _sign(branch)
    C2 = _array("C2", C2, 0.0)
    R = _array("R", R, 0.0, 1.0)
    b_min = (PI / 2.0) / _sim_scale(R)
    excess = C2 - R**2 / _sim_scale(R)
    with np.errstate(invalid="ignore"):
        B = b_min + sign * np.sqrt(2.0 / PI * b_min) * np.sqrt(excess)
    B = np.where((excess >= 0.0) & (B >= 0.0), B, np.nan)
    return _out(B)


def sim_B_as_printed(C2: ArrayLike, R: ArrayLike, branch: Branch = "right") -> Array | float:
    """(47) exactly as printed, sqrt(π/2 B_min) sqrt(C² - C²_min): wrong factor (ERRATA 1)."""
    sign = _sign(branch)
    C2 = _array("C2", C2, 0.0)
    R = _array("R", R, 0.0, 1.0)
    b_min = (PI / 2.0) / _sim_scale(R)
    with np.errstate(invalid="ignore"):
        B = b_min + sign * np.sqrt(PI / 2.0 * b_min) * np.sqrt(C2 - R**2 / _sim_scale(R))
    return _out(B)


def _dC2_dB(B: Array, R: Array) -> Array:
    """Slope of the SIM (41), dC̃/dB = 2 (R² + π²/4)(B - B_min)."""
    return 2.0 * R**2 * B - PI * (1.0 - PI * B / 2.0)


# --- slow flow on the SIM, Eq. (49) ----------------------------------------------------------
def slow_flow(
    C2: ArrayLike,
    gamma: ArrayLike,
    R: ArrayLike,
    lam: ArrayLike,
    G: ArrayLike,
    sigma: ArrayLike,
    branch: Branch = "right",
) -> tuple[Array | float, Array | float]:
    """Right-hand side (D1 C̃, D1 γ) of the slow flow on the SIM (49), B = B(C̃) from (47)."""
    B = np.asarray(sim_B(C2, R, branch))
    C2, gamma = np.asarray(C2, float), _array("gamma", gamma)
    R, lam = np.asarray(R, float), _array("lam", lam, 0.0)
    G, sigma = _array("G", G, 0.0), _array("sigma", sigma)
    root = np.sqrt(C2)
    dC2 = -lam * C2 - 4.0 / PI * R * B**2 - G * root * np.sin(gamma)
    dgamma = 2.0 / PI * B * (1.0 - PI * B / 2.0) / C2 - G * np.cos(gamma) / (2.0 * root) - sigma
    return _out(dC2), _out(dgamma)


def slow_flow_jacobian(
    C2: ArrayLike,
    gamma: ArrayLike,
    R: ArrayLike,
    lam: ArrayLike,
    G: ArrayLike,
    sigma: ArrayLike,
    branch: Branch = "right",
) -> Array:
    """Jacobian d(D1 C̃, D1 γ)/d(C̃, γ) of (49) along the SIM; shape (..., 2, 2).

    dB/dC̃ = 1/(dC̃/dB) from (41); it diverges at the fold B = B_min, where the entries are inf.
    """
    B = np.asarray(sim_B(C2, R, branch))
    C2, gamma = np.asarray(C2, float), _array("gamma", gamma)
    R, lam = np.asarray(R, float), _array("lam", lam, 0.0)
    G, sigma = _array("G", G, 0.0), _array("sigma", sigma)
    with np.errstate(divide="ignore"):
        dB = 1.0 / _dC2_dB(B, R)
    root = np.sqrt(C2)
    j11 = -lam - 8.0 / PI * R * B * dB - G * np.sin(gamma) / (2.0 * root)
    j12 = -G * root * np.cos(gamma)
    j21 = (
        2.0 / PI * dB * (1.0 - PI * B) / C2
        - 2.0 / PI * B * (1.0 - PI * B / 2.0) / C2**2
        + G * np.cos(gamma) / (4.0 * root**3)
    )
    j22 = G * np.sin(gamma) / (2.0 * root)
    j11, j12, j21, j22, _ = np.broadcast_arrays(j11, j12, j21, j22, sigma)
    return np.stack([np.stack([j11, j12], axis=-1), np.stack([j21, j22], axis=-1)], axis=-2)


def is_stable(jacobian: ArrayLike) -> Array | bool:
    """Both eigenvalues of each 2x2 matrix in the open left half-plane (trace < 0, det > 0).

    False where an entry is not finite (the fold B = B_min of :func:`slow_flow_jacobian`).
    """
    jacobian = np.asarray(jacobian, dtype=float)
    with np.errstate(invalid="ignore"):
        trace = jacobian[..., 0, 0] + jacobian[..., 1, 1]
        det = jacobian[..., 0, 0] * jacobian[..., 1, 1] - jacobian[..., 0, 1] * jacobian[..., 1, 0]
    finite = np.all(np.isfinite(jacobian), axis=(-2, -1))
    stable = finite & (trace < 0.0) & (det > 0.0)
    return bool(stable) if stable.ndim == 0 else stable


# --- steady states, Eqs. (50)-(55) -----------------------------------------------------------
def k_coefficients(
    R: ArrayLike, lam: ArrayLike, sigma: ArrayLike = 0.0
) -> dict[str, Array | float]:
    """k1...k6 of the steady-state conditions (50)/(51), Eq. (52) with the corrected k5."""
    R = _array("R", R, 0.0, 1.0)
    lam, sigma = _array("lam", lam, 0.0), _array("sigma", sigma)
    b_min = (PI / 2.0) / _sim_scale(R)
    c2_min = R**2 / _sim_scale(R)
    slope = np.sqrt(2.0 / PI * b_min)
    return {
        "k1": _out(lam + 8.0 / PI**2 * R * b_min),
        "k2": _out(8.0 / PI * R * b_min * slope),
        "k3": _out(4.0 / PI * R * b_min * (b_min - 2.0 / PI * c2_min)),
        "k4": _out(-4.0 / PI * b_min - 2.0 * sigma),
        "k5": _out(4.0 / PI * slope * (1.0 - PI * b_min)),
        "k6": _out(4.0 / PI * b_min * (1.0 - PI / 2.0 * b_min + c2_min)),
    }


def A_coefficients(
    R: ArrayLike, lam: ArrayLike, sigma: ArrayLike, G: ArrayLike
) -> tuple[Array | float, Array | float, Array | float]:
    """(A2, A1, A0) of the steady-state quadratic A2 B² + A1 B + A0 = 0 (54), (55) corrected."""
    R = _array("R", R, 0.0, 1.0)
    lam, sigma, G = _array("lam", lam, 0.0), _array("sigma", sigma), _array("G", G, 0.0)
    L = lam**2 + 4.0 * sigma**2
    A2 = L * _sim_scale(R) + 8.0 / PI * lam * R + 16.0 / PI**2 + 8.0 * sigma
    A1 = -PI * L - 16.0 / PI * sigma
    A0 = L - G**2
    A2, A1, A0 = (np.array(a) for a in np.broadcast_arrays(A2, A1, A0))
    return _out(A2), _out(A1), _out(A0)


def A_coefficients_as_printed(
    R: ArrayLike, lam: ArrayLike, sigma: ArrayLike, G: ArrayLike
) -> tuple[Array | float, Array | float, Array | float]:
    """(55) as printed (+4σ in A2, -(8/π)σ in A1): right only at σ = 0 (ERRATA 3, 4)."""
    A2, A1, A0 = (np.asarray(a) for a in A_coefficients(R, lam, sigma, G))
    sigma = np.asarray(sigma, float)
    return _out(A2 - 4.0 * sigma), _out(A1 + 8.0 / PI * sigma), _out(A0)


def _positive_roots(A2: Array, A1: Array, A0: Array) -> tuple[Array, Array]:
    """The two roots of (54) (A2 > 0 always), NaN where complex or not positive."""
    disc = A1**2 - 4.0 * A2 * A0
    with np.errstate(invalid="ignore"):
        root = np.sqrt(disc)
    lo, hi = (-A1 - root) / (2.0 * A2), (-A1 + root) / (2.0 * A2)
    keep = disc >= 0.0
    return np.where(keep & (lo > 0.0), lo, np.nan), np.where(keep & (hi > 0.0), hi, np.nan)


def equilibrium_count(R: ArrayLike, lam: ArrayLike, G: ArrayLike, sigma: ArrayLike) -> Array | int:
    """Number (0, 1 or 2) of steady states on the SIM: positive roots B of (54) (Fig. 7)."""
    lo, hi = _positive_roots(*(np.asarray(a) for a in A_coefficients(R, lam, sigma, G)))
    count = np.isfinite(lo).astype(int) + np.isfinite(hi).astype(int)
    return int(count) if count.ndim == 0 else count


def equilibria(R: float, lam: float, G: float, sigma: float) -> list[dict[str, float | bool | str]]:
    """Steady states of the slow flow (49) on the SIM for one (R, λ, G, σ) (scalar).

    B: positive roots of (54); C̃ from (41); γ from (50)/(51) with sin γ, cos γ from the two
    rows of (49) (four-quadrant atan2); ``stable``: both eigenvalues of the Jacobian of (49)
    along the SIM in the left half-plane (a root exactly at the fold B = B_min counts as not
    stable). Sorted by increasing B.
    """
    G = float(_array("G", G, 0.0))
    if G <= 0.0:
        raise TheoryError(f"G must be > 0 for steady states, got {G}")
    A2, A1, A0 = A_coefficients(R, lam, sigma, G)
    roots = [float(B) for B in _positive_roots(*map(np.asarray, (A2, A1, A0))) if np.isfinite(B)]
    states: list[dict[str, float | bool | str]] = []
    for B in sorted(roots):
        C2 = float(sim_C2(B, R))
        root = math.sqrt(C2)
        if root == 0.0:  # R = 0 at B = 2/pi: C~ = 0, no amplitude and no phase gamma
            continue
        sin_g = -(lam * C2 + 4.0 / PI * R * B**2) / (G * root)
        cos_g = (4.0 / PI * B * (1.0 - PI * B / 2.0) - 2.0 * sigma * C2) / (G * root)
        gamma = math.atan2(sin_g, cos_g)
        branch: Branch = "right" if B >= float(B_min(R)) else "left"
        jac = slow_flow_jacobian(C2, gamma, R, lam, G, sigma, branch)
        stable = bool(is_stable(jac))
        states.append({"B": B, "C2": C2, "gamma": gamma, "stable": stable, "branch": branch})
    return states


def G_min(R: ArrayLike, lam: ArrayLike, sigma: ArrayLike) -> Array | float:
    """Smallest forcing level with a steady state on the SIM (text after (55), corrected A's).

    G_min² = λ² + 4σ² - A1²/(4 A2) where the vertex -A1/(2 A2) of (54) lies at B > 0; otherwise
    the positive root appears when A0 changes sign, G_min² = λ² + 4σ².
    """
    A2, A1, _ = (np.asarray(a) for a in A_coefficients(R, lam, sigma, 0.0))
    L = np.asarray(lam, float) ** 2 + 4.0 * np.asarray(sigma, float) ** 2
    G2 = np.where(-A1 / (2.0 * A2) > 0.0, L - A1**2 / (4.0 * A2), L)
    return _out(np.sqrt(np.maximum(G2, 0.0)))


# --- phase resonance and backbone, Eqs. (63)-(66) --------------------------------------------
def resonance_states(G: ArrayLike, R: ArrayLike, lam: ArrayLike) -> tuple[Array, Array]:
    """All resonant SIM states for G: the roots B > 0 of (64) with γ = -π/2 (63).

    Squaring (64) in the B-parametrization of the SIM, G² C̃(B) = (λ C̃(B) + (4/π) R B²)², gives a
    quartic in B (both sides of (64) are positive, so no root is spurious). Returns (B, C̃) of
    shape (..., 4), sorted by B, NaN-padded where there are fewer than four real positive roots.
    """
    G = _array("G", G, 0.0)
    R, lam = _array("R", R, 0.0, 1.0), _array("lam", lam, 0.0)
    G, R, lam = np.broadcast_arrays(G, R, lam)
    a = _sim_scale(R)
    p = lam * a + 4.0 / PI * R  # λ C̃ + (4/π) R B² = p B² - λ π B + λ
    if np.any(p <= 0.0):
        raise TheoryError("the resonance needs lam > 0 or R > 0 (undamped, elastic NES)")
    coeffs = [  # B^4 ... B^0 of (p B² - λπB + λ)² - G² (a B² - π B + 1)
        p**2,
        -2.0 * PI * lam * p,
        (PI * lam) ** 2 + 2.0 * lam * p - G**2 * a,
        PI * (G**2 - 2.0 * lam**2),
        lam**2 - G**2,
    ]
    companion = np.zeros((*G.shape, 4, 4))
    companion[..., 1:, :-1] = np.eye(3)
    for j in range(4):
        companion[..., j, -1] = -coeffs[4 - j] / coeffs[0]
    roots = np.linalg.eigvals(companion)
    real = np.abs(roots.imag) <= 1e-7 * (1.0 + np.abs(roots))
    B = np.where(real, roots.real, np.nan)
    for _ in range(2):  # polish by Newton on the quartic
        value = sum(c[..., None] * B ** (4 - i) for i, c in enumerate(coeffs))
        slope = sum((4 - i) * c[..., None] * B ** (3 - i) for i, c in enumerate(coeffs[:-1]))
        with np.errstate(invalid="ignore", divide="ignore"):
            step = np.where(slope != 0.0, value / slope, 0.0)
        B = B - step
    B = np.sort(np.where(B > 0.0, B, np.nan), axis=-1)
    C2 = R[..., None] ** 2 * B**2 + (1.0 - PI * B / 2.0) ** 2
    return B, C2


def resonance_amplitude(
    G: ArrayLike, R: ArrayLike, lam: ArrayLike, branch: Branch = "right"
) -> Array | float:
    """Resonant steady-state amplitude C̃_ss,R on one SIM branch for the forcing level G (64).

    NaN where the branch has no resonant state. Where (64) has several roots on the branch
    (possible for small R or large λ), the largest C̃ is returned; :func:`resonance_states`
    lists them all.
    """
    sign = _sign(branch)
    B, C2 = resonance_states(G, R, lam)
    b_min = np.asarray(B_min(R))[..., None]
    on_branch = (B >= b_min) if sign > 0 else (B < b_min)
    C2 = np.where(on_branch, C2, -np.inf)
    best = np.max(C2, axis=-1)  # missing roots and other-branch roots are -inf
    return _out(np.where(np.isfinite(best), best, np.nan))


def backbone_sigma(C2: ArrayLike, R: ArrayLike, branch: Branch = "right") -> Array | float:
    """Backbone detuning σ_R(C̃) = (±k5 sqrt(C̃ - C̃_min) + k6)/(2 C̃) - (2/π) B_min (66).

    Uses the corrected k5; ``+`` right branch, ``-`` left branch; NaN below C̃_min and, on the
    left branch, above C̃ = 1 (B < 0).
    """
    sign = _sign(branch)
    C2 = _array("C2", C2, 0.0)
    k = k_coefficients(R, 0.0)
    B = np.asarray(sim_B(C2, R, branch))
    with np.errstate(invalid="ignore", divide="ignore"):
        excess = np.sqrt(C2 - np.asarray(C2_min(R)))
        sigma = (sign * k["k5"] * excess + k["k6"]) / (2.0 * C2) - 2.0 / PI * np.asarray(B_min(R))
    return _out(np.where(np.isnan(B), np.nan, sigma))


def in_stable_range(C2: ArrayLike, R: ArrayLike, branch: Branch = "right") -> BoolArray | bool:
    """Inside the stable part of the SIM per (56): right branch with C̃_min <= C̃ <= C̃_max.

    This is the paper's border from the impact-map analysis (the left branch is unstable); it
    differs from the stability of (49) along the SIM, which :func:`equilibria` reports.
    """
    _sign(branch)
    C2 = _array("C2", C2, 0.0)
    inside = (C2 >= np.asarray(C2_min(R))) & (C2 <= np.asarray(C2_max(R))) & (branch == "right")
    return bool(inside) if inside.ndim == 0 else inside


def backbone_Omega(
    C2: ArrayLike, R: ArrayLike, epsilon: ArrayLike, branch: Branch = "right"
) -> Array | float:
    """Backbone frequency Ω_R = 1 + ε σ_R(C̃) (24), (66)."""
    epsilon = _array("epsilon", epsilon, 0.0)
    return _out(1.0 + epsilon * np.asarray(backbone_sigma(C2, R, branch)))


# --- free decay on the SIM, Eqs. (96)-(103) --------------------------------------------------
def alpha_tilde(R: ArrayLike, lam: ArrayLike) -> Array | float:
    """Decay rate α̃ = λ + (4/π) R/(R² + π²/4) (102), equal to k1 of (52)."""
    R, lam = _array("R", R, 0.0, 1.0), _array("lam", lam, 0.0)
    return _out(lam + 4.0 / PI * R / _sim_scale(R))


def K_tilde(R: ArrayLike) -> Array | float:
    """K̃ = -(4/π) R (π²/4 - R²)/(R² + π²/4)² (102, corrected: ERRATA 6), equal to -k3."""
    R = _array("R", R, 0.0, 1.0)
    return _out(-4.0 / PI * R * (PI**2 / 4.0 - R**2) / _sim_scale(R) ** 2)


def K_tilde_as_printed(R: ArrayLike) -> Array | float:
    """(102) as printed, with π²/4 - R instead of π²/4 - R² (ERRATA 6)."""
    R = _array("R", R, 0.0, 1.0)
    return _out(-4.0 / PI * R * (PI**2 / 4.0 - R) / _sim_scale(R) ** 2)


def _decay_rate_and_offset(R: ArrayLike, lam: ArrayLike) -> tuple[Array, Array]:
    """(α̃, K̃/α̃) of (101); the offset is 0 where α̃ = 0 (λ = R = 0, where K̃ = 0 too)."""
    alpha, K = np.asarray(alpha_tilde(R, lam)), np.asarray(K_tilde(R))
    shape = np.broadcast(alpha, K).shape
    return alpha, np.divide(K, alpha, out=np.zeros(shape), where=alpha > 0.0)


def decay_exponential(
    tau1: ArrayLike, C2_0: ArrayLike, R: ArrayLike, lam: ArrayLike
) -> Array | float:
    """C̃_app(τ1) = (C̃_0 - K̃/α̃) e^{-α̃ τ1} + K̃/α̃ (101), the solution of (99).

    α̃ = 0 only for λ = R = 0, where K̃ = 0 too and C̃_app = C̃_0.
    """
    tau1, C2_0 = _array("tau1", tau1), _array("C2_0", C2_0, 0.0)
    alpha, offset = _decay_rate_and_offset(R, lam)
    return _out((C2_0 - offset) * np.exp(-alpha * tau1) + offset)


def _threshold_speed(R: ArrayLike, lam: ArrayLike) -> Array:
    """-D1 C̃ of (97) at C̃_min, α̃ C̃_min - K̃: the slope of (103) and (109); 0 only at R = 0."""
    return np.asarray(alpha_tilde(R, lam)) * np.asarray(C2_min(R)) - np.asarray(K_tilde(R))


def decay_linear(tau1: ArrayLike, C2_0: ArrayLike, R: ArrayLike, lam: ArrayLike) -> Array | float:
    """C̃_app(τ1) = -(α̃ C̃_min - K̃) τ1 + C̃_0 (103, corrected sign: ERRATA 7), near C̃_min."""
    tau1, C2_0 = _array("tau1", tau1), _array("C2_0", C2_0, 0.0)
    return _out(C2_0 - _threshold_speed(R, lam) * tau1)


def _check_active_start(C2_0: float, R: float) -> float:
    C2_0 = float(_array("C2_0", C2_0, 0.0))
    c2_min = float(C2_min(R))
    if C2_0 < c2_min:
        raise TheoryError(f"C2_0 = {C2_0} is below the activation threshold C2_min = {c2_min}")
    return C2_0


def _active_decay_speed(R: float, lam: float) -> tuple[float, float, float]:
    """(a, b, c) of the free decay (97) in s = sqrt(C̃ - C̃_min): with C̃ = C̃_min + s², (97)
    D1 C̃ = -k1 C̃ - k2 s - k3 becomes 2 s D1 s = -(a s² + b s + c), a = k1, b = k2 and
    c = k1 C̃_min + k3 = α̃ C̃_min - K̃ (the flow speed at the threshold)."""
    k = k_coefficients(R, lam)
    a, b = float(k["k1"]), float(k["k2"])
    return a, b, a * float(C2_min(R)) + float(k["k3"])


def _elapsed_to_threshold(s: Array, a: float, b: float, c: float) -> Array:
    """F(s) = ∫_0^s 2u du / (a u² + b u + c): the slow time the decay (97) takes from
    C̃_min + s² down to C̃_min (a, c > 0, b >= 0, so the denominator is positive for u >= 0).

    2u/D = D'/(a D) - (b/a)/D gives F = ln(D(s)/c)/a - (b/a) G(s) with
    G(s) = ∫_0^s du/D = 2 z g(Δ z²), z = s/(b s + 2c), Δ = b² - 4ac and g(x) = atanh(√x)/√x
    (Δ > 0), atan(√-x)/√-x (Δ < 0), 1 (Δ = 0): one expression for the three cases, without
    the cancellations of the textbook log/arctan forms. The two terms are about b s/(a c) each,
    so F is exact to a few ulps of that; for every rig b/a = k2/k1 < 2 (its maximum, at λ = 0,
    over R in (0, 1]), which keeps F(s0) exact to round-off (tests/test_theory_derivations.py)."""
    z = s / (b * s + 2.0 * c)
    x = (b * b - 4.0 * a * c) * z * z
    root = np.sqrt(np.abs(x))
    with np.errstate(invalid="ignore", divide="ignore"):
        g = np.where(x > 0.0, np.arctanh(root), np.arctan(root)) / root
    g = np.where(root < 1e-8, 1.0 + x / 3.0, g)  # the series near x = 0
    return np.log1p((a * s + b) * s / c) / a - (b / a) * 2.0 * z * g


def active_phase_end(C2_0: float, R: float, lam: float) -> float:
    """Slow time τ1 at which the free decay (97) from C̃_0 reaches C̃_min (scalar).

    For R > 0 the flow speed at C̃_min is α̃ C̃_min - K̃ > 0, so the threshold is reached in
    finite time, F(sqrt(C̃_0 - C̃_min)) in closed form (:func:`_elapsed_to_threshold`). For R = 0
    (elastic impacts, r = 1) C̃_min = 0 and (97) is D1 C̃ = -λ C̃: the result is inf.
    """
    C2_0 = _check_active_start(C2_0, R)
    a, b, c = _active_decay_speed(R, lam)
    if c <= 0.0:
        return math.inf
    s0 = math.sqrt(C2_0 - float(C2_min(R)))
    return float(_elapsed_to_threshold(np.asarray(s0), a, b, c))


def decay_numerical(tau1: ArrayLike, C2_0: float, R: float, lam: float) -> Array | float:
    """Envelope C̃(τ1) of the free decay on the right SIM branch (96)/(97), exact.

    (97) is separable: τ1(C̃) = F(s0) - F(s) with s = sqrt(C̃ - C̃_min) in closed form
    (:func:`_elapsed_to_threshold`); C̃(τ1) inverts it by bisection in s to the last bit (F
    increases with s). From C̃(0) = C̃_0 >= C̃_min; this is the active-NES phase only (phase A
    of Fig. 15): the flow leaves the SIM at C̃_min, at τ1 = :func:`active_phase_end`, and the
    entries of ``tau1`` after that are NaN by design. ``tau1`` must be >= 0. For R = 0
    (C̃_min = 0, D1 C̃ = -λ C̃): C̃_0 e^{-λ τ1}.
    """
    tau1 = _array("tau1", tau1, 0.0)
    C2_0 = _check_active_start(C2_0, R)
    a, b, c = _active_decay_speed(R, lam)
    if c <= 0.0:  # R = 0: k2 = k3 = 0, C̃_min = 0, a linear decay
        return _out(C2_0 * np.exp(-a * tau1))
    c2_min = float(C2_min(R))
    s0 = math.sqrt(C2_0 - c2_min)
    end = float(_elapsed_to_threshold(np.asarray(s0), a, b, c))
    target = end - tau1  # F(s) at the requested times
    low, high = np.zeros(tau1.shape), np.full(tau1.shape, s0)
    for _ in range(64):  # halves [0, s0] to below one ulp of s0
        middle = 0.5 * (low + high)
        above = _elapsed_to_threshold(middle, a, b, c) > target
        high, low = np.where(above, middle, high), np.where(above, low, middle)
    result = c2_min + (0.5 * (low + high)) ** 2
    result = np.where(tau1 == 0.0, C2_0, result)
    return _out(np.where(tau1 <= end, result, np.nan))


# --- displacement of the primary mass, Eqs. (106)-(112) --------------------------------------
def _envelope(squared: Array) -> Array:
    """sqrt of a squared-envelope approximation, 0 once the approximation has decayed to zero."""
    return np.sqrt(np.maximum(squared, 0.0))


def q1_approx_linear(t, q10, gamma, b, R, lam, eps, omega0) -> Array | float:
    """q1,app(t) near C̃_min (109, corrected sign: ERRATA 8); t = 0 when the forcing stops.

    sqrt(-b² (α̃ C̃_min - K̃) ε ω0 t + (q10/sin γ)²) sin(ω0 t + γ), with q10 = b sqrt(C̃_ss,R) sin γ
    (108). The linear envelope reaches zero in finite time; after that q1,app = 0.
    """
    t, q10, gamma = np.asarray(t, float), np.asarray(q10, float), np.asarray(gamma, float)
    squared = -(b**2) * _threshold_speed(R, lam) * eps * omega0 * t + (q10 / np.sin(gamma)) ** 2
    return _out(_envelope(squared) * np.sin(omega0 * t + gamma))


def q1_approx_exponential(t, q10, gamma, b, R, lam, eps, omega0) -> Array | float:
    """q1,app(t) for C̃_min << C̃_ss,R < C̃_max (111, corrected: ERRATA 9).

    sqrt(((q10/sin γ)² - K̃ b²/α̃) e^{-α̃ ε ω0 t} + K̃ b²/α̃) sin(ω0 t + γ) = b sqrt((101)) sin(...).
    """
    t, q10, gamma = np.asarray(t, float), np.asarray(q10, float), np.asarray(gamma, float)
    alpha, offset = _decay_rate_and_offset(R, lam)
    offset = offset * b**2
    squared = ((q10 / np.sin(gamma)) ** 2 - offset) * np.exp(-alpha * eps * omega0 * t) + offset
    return _out(_envelope(squared) * np.sin(omega0 * t + gamma))


def q1_limit_linear(t, q10, gamma, omega0) -> Array | float:
    """b -> 0 limit of (109): (q10/sin γ) sin(ω0 t + γ), no decay (110)."""
    t, gamma = np.asarray(t, float), np.asarray(gamma, float)
    return _out(q10 / np.sin(gamma) * np.sin(omega0 * t + gamma))


def q1_limit_exponential(t, q10, gamma, R, lam, eps, omega0) -> Array | float:
    """b -> 0 limit of (111): (q10/sin γ) sin(ω0 t + γ) e^{-α̃ ε ω0 t/2} (112)."""
    t, gamma = np.asarray(t, float), np.asarray(gamma, float)
    alpha = np.asarray(alpha_tilde(R, lam))
    decay = np.exp(-0.5 * alpha * eps * omega0 * t)
    return _out(q10 / np.sin(gamma) * np.sin(omega0 * t + gamma) * decay)


# --- damping and operating range, Eqs. (113)-(116) -------------------------------------------
def D_LO(eps: ArrayLike, lam: ArrayLike) -> Array | float:
    """Damping ratio of the LO alone, D_LO = ε λ/2 = c/(2 sqrt(k M)) (114), (115)."""
    return _out(0.5 * _array("eps", eps, 0.0) * _array("lam", lam, 0.0))


def D_NES(eps: ArrayLike, R: ArrayLike) -> Array | float:
    """Damping ratio due to the NES, (ε/2)(4/π) R/(R² + π²/4): second term of (113)."""
    R = _array("R", R, 0.0, 1.0)
    return _out(0.5 * _array("eps", eps, 0.0) * 4.0 / PI * R / _sim_scale(R))


def D_LO_NES(eps: ArrayLike, lam: ArrayLike, R: ArrayLike) -> Array | float:
    """Damping ratio of the LO with NES, ε α̃/2 = D_LO + D_NES (113)."""
    return _out(0.5 * _array("eps", eps, 0.0) * np.asarray(alpha_tilde(R, lam)))


def xi(R: ArrayLike) -> Array | float:
    """Width of the stability range, ξ = sqrt(C̃_max/C̃_min) (116), for 0 < R <= 1."""
    R = _array("R", R, 0.0, 1.0)
    if np.any(R == 0.0):
        raise TheoryError("xi(R) needs R > 0 (xi -> infinity as R -> 0, r -> 1)")
    return _out(np.sqrt(_sim_scale(R) * (R**2 * PI**2 + 4.0)) / (R * (PI**2 / 2.0 - 2.0)))


def R_from_xi(xi_value: ArrayLike) -> Array | float:
    """Inverse of (116) on 0 < R <= 1, defined for ξ >= ξ_min.

    ξ² (π²/2 - 2)² u = (u + π²/4)(π² u + 4) with u = R² is a quadratic with root product 1
    (ξ(R) = ξ(1/R)); the root u <= 1 is taken, in the cancellation-free form 2π²/(-β + sqrt(D)).
    """
    x = _array("xi", xi_value)
    if np.any(x < XI_MIN * (1.0 - 1e-12)):
        raise TheoryError(f"xi must be >= xi_min = {XI_MIN:.6g} (R = 1), got {xi_value!r}")
    beta = 4.0 + PI**4 / 4.0 - x**2 * (PI**2 / 2.0 - 2.0) ** 2
    disc = np.maximum(beta**2 - 4.0 * PI**4, 0.0)
    u = 2.0 * PI**2 / (-beta + np.sqrt(disc))
    return _out(np.sqrt(np.minimum(u, 1.0)))
