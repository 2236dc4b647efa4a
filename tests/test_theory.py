"""Numerical and property (hypothesis) tests of vines_theory.closed_form."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import vines_theory as th
from vines_msgs_py.errors import VinesError
from vines_msgs_py.params import TABLE1

restitution = st.floats(0.01, 0.99)
damping = st.floats(0.05, 5.0)
detuning = st.floats(-4.0, 4.0)
forcing = st.floats(0.05, 6.0)
FAST = settings(max_examples=60, deadline=None)


def _forcing_along_sim(B, R, lam):
    """G(B) = (λ C̃ + (4/π) R B²)/sqrt(C̃) on the SIM at γ = -π/2 (64), ERRATA identity."""
    C2 = th.sim_C2(B, R)
    return (lam * C2 + 4 / math.pi * R * B**2) / np.sqrt(C2)


@FAST
@given(restitution, st.floats(0.0, 0.999))
def test_sim_branches_invert_41(r, fraction):
    R = th.R_from_r(r)
    C2 = th.C2_min(R) + fraction * (1.0 - th.C2_min(R))
    for branch in ("right", "left"):
        B = th.sim_B(C2, R, branch)
        assert th.sim_C2(B, R) == pytest.approx(C2, rel=1e-10, abs=1e-13)
    assert th.sim_B(C2, R, "left") <= th.B_min(R) <= th.sim_B(C2, R, "right")


def test_below_threshold_has_no_sim_point():
    assert np.isnan(th.sim_B(0.5 * th.C2_min(0.3), 0.3, "right"))


@FAST
@given(restitution, damping, detuning, forcing)
def test_equilibria_are_zeros_of_the_slow_flow(r, lam, sigma, G):
    R = th.R_from_r(r)
    states = th.equilibria(R, lam, G, sigma)
    assert len(states) == th.equilibrium_count(R, lam, G, sigma)
    for s in states:
        assert s["B"] > 0 and s["C2"] >= th.C2_min(R) * (1 - 1e-12)
        assert s["branch"] == ("right" if s["B"] >= th.B_min(R) else "left")
        d_c2, d_gamma = th.slow_flow(s["C2"], s["gamma"], R, lam, G, sigma, s["branch"])
        scale = lam * s["C2"] + G * math.sqrt(s["C2"]) + 1.0
        assert abs(d_c2) < 1e-9 * scale
        assert abs(d_gamma) < 1e-9 * scale / s["C2"]


@FAST
@given(restitution, damping, detuning)
def test_G_min_is_the_existence_border(r, lam, sigma):
    R = th.R_from_r(r)
    g_min = th.G_min(R, lam, sigma)
    assert th.equilibrium_count(R, lam, g_min * 1.001 + 1e-9, sigma) >= 1
    if g_min > 1e-6:
        assert th.equilibrium_count(R, lam, g_min * 0.999, sigma) == 0


@FAST
@given(restitution, damping, forcing)
def test_resonance_states_are_equilibria_at_quarter_phase(r, lam, G):
    """Each root of (64) with σ_R from (66) makes (49) vanish at γ = -π/2 (63)."""
    R = th.R_from_r(r)
    B_roots, C2_roots = th.resonance_states(G, R, lam)
    for B, C2 in zip(B_roots, C2_roots, strict=True):
        if np.isnan(B):
            continue
        branch = "right" if B >= th.B_min(R) else "left"
        if abs(B - th.B_min(R)) < 1e-6:
            continue  # at the fold, which branch is a matter of rounding
        sigma = th.backbone_sigma(C2, R, branch)
        d_c2, d_gamma = th.slow_flow(C2, -math.pi / 2, R, lam, G, sigma, branch)
        assert abs(d_c2) < 1e-8 * (1 + G)
        assert abs(d_gamma) < 1e-8 * (1 + G) / C2


@FAST
@given(restitution, damping, forcing)
def test_resonance_finds_every_root(r, lam, G):
    """Count the sign changes of G(B) - G on a fine grid: resonance_states misses none."""
    R = th.R_from_r(r)
    grid = np.linspace(1e-6, 40.0, 400_001)
    crossings = np.count_nonzero(np.diff(np.sign(_forcing_along_sim(grid, R, lam) - G)))
    found = np.count_nonzero(np.isfinite(th.resonance_states(G, R, lam)[0]))
    assert found >= crossings


def test_table1_resonance_matches_table2():
    """Ω_VCO = 0.9901 of Table 2 is Ω_R on the right branch at G = 1.1 (ERRATA)."""
    rig = TABLE1
    C2 = th.resonance_amplitude(1.1, rig.R, rig.lam, "right")
    assert th.backbone_Omega(C2, rig.R, rig.epsilon, "right") == pytest.approx(0.9901, abs=5e-5)
    B = th.sim_B(C2, rig.R, "right")
    assert _forcing_along_sim(B, rig.R, rig.lam) == pytest.approx(1.1, rel=1e-12)
    assert th.in_stable_range(C2, rig.R, "right")


def test_resonance_amplitude_nan_without_solution():
    assert np.isnan(th.resonance_amplitude(0.01, TABLE1.R, TABLE1.lam, "right"))
    values = th.resonance_amplitude(np.array([0.01, 1.1]), TABLE1.R, TABLE1.lam, "right")
    assert np.isnan(values[0]) and np.isfinite(values[1])


def test_jacobian_matches_finite_differences():
    R, lam, G, sigma = 0.2121, 1.4274, 1.1, -1.5
    for C2, gamma, branch in ((0.18, -1.2, "right"), (0.5, 0.4, "left"), (0.9, 2.0, "right")):
        jac = th.slow_flow_jacobian(C2, gamma, R, lam, G, sigma, branch)
        h = 1e-6

        def flow(c, g, branch=branch):
            return np.array(th.slow_flow(c, g, R, lam, G, sigma, branch))

        numeric = np.column_stack(
            [
                (flow(C2 + h, gamma) - flow(C2 - h, gamma)) / (2 * h),
                (flow(C2, gamma + h) - flow(C2, gamma - h)) / (2 * h),
            ]
        )
        assert jac == pytest.approx(numeric, rel=1e-6, abs=1e-8)


def test_stable_equilibrium_attracts_the_slow_flow():
    """Integrate (49) from a perturbed state: it returns to the equilibrium flagged stable."""
    from scipy.integrate import solve_ivp

    R, lam, G, sigma = TABLE1.R, TABLE1.lam, 1.1, -1.5
    stable = [s for s in th.equilibria(R, lam, G, sigma) if s["stable"]]
    assert stable
    s = stable[0]
    solution = solve_ivp(
        lambda _t, y: th.slow_flow(y[0], y[1], R, lam, G, sigma, s["branch"]),
        (0.0, 40.0),
        [s["C2"] * 1.05, s["gamma"] + 0.05],
        rtol=1e-9,
        atol=1e-12,
    )
    assert solution.y[:, -1] == pytest.approx([s["C2"], s["gamma"]], abs=1e-6)


def test_backbone_omega_and_k4_at_zero_detuning():
    assert th.backbone_Omega(0.3, 0.2121, 0.0084, "right") == pytest.approx(
        1 + 0.0084 * th.backbone_sigma(0.3, 0.2121, "right")
    )
    k = th.k_coefficients(0.2121, 1.4274, 0.7)
    assert k["k4"] == pytest.approx(-4 / math.pi * th.B_min(0.2121) - 1.4)
    assert k["k5"] < 0  # ERRATA 2: the corrected k5 is negative for R < π/2


@FAST
@given(st.floats(1e-3, 0.999))
def test_xi_inverse(R):
    assert th.R_from_xi(th.xi(R)) == pytest.approx(R, rel=1e-11)
    assert th.R_from_xi(th.XI_MIN) == pytest.approx(1.0, abs=1e-7)  # double root: sqrt(eps)


def test_xi_domain_errors():
    with pytest.raises(th.TheoryError, match="xi_min"):
        th.R_from_xi(2.0)
    with pytest.raises(th.TheoryError, match="R > 0"):
        th.xi(0.0)
    with pytest.raises(th.TheoryError, match=r"r must lie in \[0.0, 1.0\]"):
        th.R_from_r(1.5)
    with pytest.raises(VinesError, match="branch"):
        th.sim_B(0.3, 0.2, "middle")
    with pytest.raises(th.TheoryError, match="finite"):
        th.C2_min(float("nan"))


def test_r_R_round_trip():
    r = np.linspace(0.0, 1.0, 11)
    assert th.r_from_R(th.R_from_r(r)) == pytest.approx(r, abs=1e-15)


def test_decay_numerical_between_the_approximations():
    """(98) bounds (97) from above: the numerical envelope decays no slower than (101)."""
    R, lam, c0 = 0.2121, 1.4274, 0.45
    tau1 = np.linspace(0.0, 0.9 * th.active_phase_end(c0, R, lam), 20)
    numeric = th.decay_numerical(tau1, c0, R, lam)
    assert np.all(numeric <= th.decay_exponential(tau1, c0, R, lam) + 1e-12)
    assert numeric[0] == pytest.approx(c0)
    with pytest.raises(th.TheoryError, match="activation threshold"):
        th.decay_numerical([0.0], 0.5 * th.C2_min(R), R, lam)


def test_q1_approximations_follow_the_squared_envelopes():
    """(107)-(111) are b sqrt(C̃_app(ε ω0 t)) sin(ω0 t + γ) with q10 from (108)."""
    rig, gamma, c0 = TABLE1, -math.pi / 2, 0.18
    t = np.linspace(0.0, 2.0, 200)
    q10 = rig.b * math.sqrt(c0) * math.sin(gamma)
    tau1 = rig.epsilon * rig.omega0 * t
    phase = np.sin(rig.omega0 * t + gamma)
    args = (t, q10, gamma, rig.b, rig.R, rig.lam, rig.epsilon, rig.omega0)
    exp_env = np.sqrt(np.maximum(th.decay_exponential(tau1, c0, rig.R, rig.lam), 0.0))
    lin_env = np.sqrt(np.maximum(th.decay_linear(tau1, c0, rig.R, rig.lam), 0.0))
    assert th.q1_approx_exponential(*args) == pytest.approx(rig.b * exp_env * phase, abs=1e-15)
    assert th.q1_approx_linear(*args) == pytest.approx(rig.b * lin_env * phase, abs=1e-15)
    tiny_b = (t, q10, gamma, 1e-9, rig.R, rig.lam, rig.epsilon, rig.omega0)
    limit_exp = th.q1_limit_exponential(t, q10, gamma, rig.R, rig.lam, rig.epsilon, rig.omega0)
    assert th.q1_approx_exponential(*tiny_b) == pytest.approx(limit_exp, abs=1e-12)
    limit_lin = th.q1_limit_linear(t, q10, gamma, rig.omega0)
    assert th.q1_approx_linear(*tiny_b) == pytest.approx(limit_lin, abs=1e-12)


def test_decay_numerical_accepts_any_time_order_and_the_threshold_start():
    R, lam, c0 = 0.2121, 1.4274, 0.3
    times = np.array([0.2, 0.0, 0.1, 0.1])
    values = th.decay_numerical(times, c0, R, lam)
    assert values == pytest.approx(th.decay_numerical(np.sort(times), c0, R, lam)[[3, 0, 1, 2]])
    assert values[2] == values[3] and values[1] == c0
    end = th.active_phase_end(c0, R, lam)
    assert th.decay_numerical(end, c0, R, lam) == pytest.approx(th.C2_min(R), abs=1e-10)
    at_threshold = th.decay_numerical([0.0, 0.1], th.C2_min(R), R, lam)
    assert at_threshold[0] == th.C2_min(R) and np.isnan(at_threshold[1])
    with pytest.raises(th.TheoryError, match="activation threshold"):
        th.active_phase_end(0.5 * th.C2_min(R), R, lam)


def test_elastic_impacts_never_leave_the_sim():
    """R = 0 (r = 1): C̃_min = 0, k2 = k3 = 0 and (97) is D1 C̃ = -λ C̃, so C̃ = C̃_0 e^{-λ τ1}."""
    lam, c0 = 1.4274, 0.3
    assert th.active_phase_end(c0, 0.0, lam) == math.inf
    tau1 = np.array([0.0, 0.5, 2.0, 10.0])
    expected = c0 * np.exp(-lam * tau1)
    assert th.decay_numerical(tau1, c0, 0.0, lam) == pytest.approx(expected, rel=1e-10)
    assert th.decay_exponential(tau1, c0, 0.0, lam) == pytest.approx(expected, rel=1e-14)
    assert th.decay_linear(tau1, c0, 0.0, lam) == pytest.approx(np.full(4, c0))  # slope 0
    # undamped and elastic: α̃ = K̃ = 0, no decay at all (and no 0/0)
    with np.errstate(all="raise"):
        assert th.decay_exponential(tau1, c0, 0.0, 0.0) == pytest.approx(np.full(4, c0))
        q1 = th.q1_approx_exponential(tau1, 0.01, -1.0, 0.015, 0.0, 0.0, 0.0084, 55.4)
    assert np.all(np.isfinite(q1))


def test_is_stable_is_the_eigenvalue_test():
    rng = np.random.default_rng(7)
    matrices = rng.normal(size=(500, 2, 2))
    expected = np.all(np.linalg.eigvals(matrices).real < 0.0, axis=-1)
    assert np.array_equal(th.is_stable(matrices), expected)
    assert th.is_stable([[-1.0, 0.0], [0.0, -2.0]]) is True
    assert th.is_stable([[-np.inf, 0.0], [0.0, -1.0]]) is False  # the fold of the SIM


@FAST
@given(st.floats(0.05, 0.95), st.floats(0.0, 0.2))
def test_existence_bound_is_the_minimum_of_the_resonant_forcing(r, c):
    """No point of a fine grid of the right branch (64) lies below the bound; with σ < 0 it
    is the border (55) at that σ (the fold of (54) is then the resonance), above it else."""
    from dataclasses import replace

    from vines_theory.existence import existence_bound

    rig = replace(TABLE1, r=r, c=c * TABLE1.c * 10)
    G, sigma = existence_bound.__wrapped__(rig)
    border = th.G_min(rig.R, rig.lam, sigma)
    if sigma < 0.0:
        assert G == pytest.approx(border, rel=1e-9)
    else:
        assert G >= border * (1.0 - 1e-12)
    B = float(th.B_min(rig.R)) * np.linspace(1.0, 4.0, 20001)
    assert G <= np.min(_forcing_along_sim(B, rig.R, rig.lam)) * (1.0 + 1e-12)


def test_golden_minimum_finds_a_known_minimizer():
    from vines_theory.existence import golden_minimum

    x = golden_minimum(lambda u: (u - 0.3) ** 2 + math.cosh(u - 0.3), 0.0, 1.0, xatol=1e-12)
    assert abs(x - 0.3) < 1e-7  # a flat minimum: f's rounding (1e-16) limits x to ~sqrt(eps)
