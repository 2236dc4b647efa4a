"""Symbolic re-derivations (sympy) of the closed forms in vines_theory.closed_form.

Each test derives a result from the equation it follows from and compares the library with it,
at sample parameter values where a symbolic identity would be slow.
"""

import math

import mpmath
import numpy as np
import pytest
import sympy as sp

import vines_theory as th
from vines_msgs_py.params import TABLE1

B, R, C, x, lam, sig, G, tau = sp.symbols("B R Ctilde x lambda sigma G tau", real=True)
SIM = R**2 * B**2 + (1 - sp.pi * B / 2) ** 2  # (41)
SAMPLE_R = (0.05, 0.2121, 0.5, 0.9, 1.0)


def _sim_minimum():
    """(B_min, C̃_min) from minimizing (41) over B."""
    (b_min,) = sp.solve(sp.diff(SIM, B), B)
    return sp.simplify(b_min), sp.simplify(SIM.subs(B, b_min))


def test_48_minimizes_41():
    b_min, c2_min = _sim_minimum()
    assert sp.simplify(sp.diff(SIM, B, 2)) == sp.pi**2 / 2 + 2 * R**2  # > 0: a minimum
    for r_val in SAMPLE_R:
        assert th.B_min(r_val) == pytest.approx(float(b_min.subs(R, r_val)), rel=1e-14)
        assert th.C2_min(r_val) == pytest.approx(float(c2_min.subs(R, r_val)), rel=1e-14)


def test_47_corrected_inverts_41_on_both_branches():
    """Solve (41) for B; the roots are B_min ± sqrt(2/π B_min) sqrt(C̃ - C̃_min) (ERRATA 1)."""
    roots = sp.solve(sp.Eq(SIM, C), B)
    for r_val in SAMPLE_R:
        for c_val in (th.C2_min(r_val) + 1e-3, 0.3, 0.9):
            exact = sorted(float(root.subs({R: r_val, C: c_val})) for root in roots)
            assert th.sim_B(c_val, r_val, "left") == pytest.approx(exact[0], rel=1e-12)
            assert th.sim_B(c_val, r_val, "right") == pytest.approx(exact[1], rel=1e-12)
            printed = th.sim_B_as_printed(c_val, r_val, "right")
            assert abs(printed - exact[1]) > 1e-3  # the printed (47) is off


def test_C2_max_sits_at_B_star_for_every_R():
    b_star = 2 * sp.pi / (sp.pi**2 - 4)
    c2_max = (R**2 * sp.pi**2 + 4) / (sp.pi**2 / 2 - 2) ** 2  # (56)
    assert sp.simplify(SIM.subs(B, b_star) - c2_max) == 0
    assert th.B_STAR == pytest.approx(float(b_star), rel=1e-15)
    for r_val in SAMPLE_R:
        assert th.C2_max(r_val) == pytest.approx(float(c2_max.subs(R, r_val)), rel=1e-14)


def _slow_flow_rows():
    """Rows of (49) with sin γ, cos γ as symbols s, c and B free."""
    s, c = sp.symbols("s c", real=True)
    d_c = -lam * C - 4 / sp.pi * R * B**2 - G * sp.sqrt(C) * s
    d_gamma = 2 / sp.pi * B * (1 - sp.pi * B / 2) / C - G * c / (2 * sp.sqrt(C)) - sig
    return d_c, d_gamma, s, c


def test_52_k_coefficients_from_49():
    """(50)/(51): the steady rows of (49) on the SIM as polynomials in x = sqrt(C̃ - C̃_min)."""
    b_min, c2_min = _sim_minimum()
    d_c, d_gamma, s, c = _slow_flow_rows()
    for sign, branch in ((1, "right"), (-1, "left")):
        on_sim = {B: b_min + sign * sp.sqrt(2 / sp.pi * b_min) * x, C: c2_min + x**2}
        minus_g_sin = sp.solve(d_c, s)[0] * (-G * sp.sqrt(C))  # = k1 C̃ ± k2 x + k3
        g_cos = sp.solve(d_gamma, c)[0] * (G * sp.sqrt(C))  # = k4 C̃ ± k5 x + k6
        for r_val in SAMPLE_R:
            vals = {R: r_val, lam: 1.4274, sig: -1.5}
            k = th.k_coefficients(r_val, 1.4274, -1.5)
            for expr, (ka, kb, kc) in (
                (minus_g_sin, ["k1", "k2", "k3"]),
                (g_cos, ["k4", "k5", "k6"]),
            ):
                poly = sp.Poly(sp.expand(expr.subs(on_sim).subs(vals)), x)
                lhs = [float(poly.coeff_monomial(x**n)) for n in (2, 1, 0)]
                rhs = [k[ka], sign * k[kb], k[ka] * float(c2_min.subs(R, r_val)) + k[kc]]
                assert lhs == pytest.approx(rhs, rel=1e-12, abs=1e-14), branch


def test_54_55_from_eliminating_gamma():
    """sin² γ + cos² γ = 1 on the SIM factorises as C̃ (A2 B² + A1 B + A0) = 0 (ERRATA 3-5)."""
    d_c, d_gamma, s, c = _slow_flow_rows()
    sin_g, cos_g = sp.solve(d_c, s)[0], sp.solve(d_gamma, c)[0]
    identity = sp.expand((sin_g**2 + cos_g**2 - 1) * G**2 * C).subs(C, SIM)
    quotient, remainder = sp.div(sp.expand(identity), sp.expand(SIM), B)
    assert sp.simplify(remainder) == 0
    poly = sp.Poly(sp.expand(quotient), B)
    assert poly.degree() == 2
    for vals in ({R: 0.2121, lam: 1.4274, sig: -1.5, G: 1.1}, {R: 0.7, lam: 0.3, sig: 0.8, G: 2.0}):
        derived = [float(poly.coeff_monomial(B**n).subs(vals)) for n in (2, 1, 0)]
        args = (vals[R], vals[lam], vals[sig], vals[G])
        assert th.A_coefficients(*args) == pytest.approx(derived, rel=1e-12)
        assert th.A_coefficients_as_printed(*args)[:2] != pytest.approx(derived[:2], rel=1e-3)


def test_66_satisfies_65_and_the_phase_row_of_49():
    """σ_R solves (65) = 0, and equals the γ-row of (49) at cos γ = 0: (2/π) B (1 - πB/2)/C̃."""
    for r_val in SAMPLE_R:
        k = th.k_coefficients(r_val, 1.0, 0.0)
        for branch, sign in (("right", 1), ("left", -1)):
            for c2 in (th.C2_min(r_val) + 0.01, 0.4, 0.8):
                sigma_r = th.backbone_sigma(c2, r_val, branch)
                k4 = -4 / math.pi * th.B_min(r_val) - 2 * sigma_r
                residual = k4 * c2 + sign * k["k5"] * math.sqrt(c2 - th.C2_min(r_val)) + k["k6"]
                assert residual == pytest.approx(0.0, abs=1e-12)
                b = th.sim_B(c2, r_val, branch)
                assert sigma_r == pytest.approx(
                    2 / math.pi * b * (1 - math.pi * b / 2) / c2, rel=1e-11
                )
    solved = sp.solve(sp.Symbol("k4") * C + sp.Symbol("k5") * x + sp.Symbol("k6"), sp.Symbol("k4"))
    assert len(solved) == 1  # (65) is linear in k4, hence in σ: one σ_R per C̃ and branch


def test_100_102_alpha_and_K_from_48():
    b_min, c2_min = _sim_minimum()
    alpha_100 = lam + 8 / sp.pi**2 * R * b_min
    K_100 = -4 / sp.pi * R * b_min * (b_min - 2 / sp.pi * c2_min)
    alpha_102 = lam + 4 / sp.pi * R / (R**2 + sp.pi**2 / 4)
    K_102 = -4 / sp.pi * R * (sp.pi**2 / 4 - R**2) / (R**2 + sp.pi**2 / 4) ** 2  # corrected
    assert sp.simplify(alpha_100 - alpha_102) == 0
    assert sp.simplify(K_100 - K_102) == 0
    for r_val in SAMPLE_R[:-1]:
        assert th.alpha_tilde(r_val, 1.4274) == pytest.approx(
            float(alpha_100.subs({R: r_val, lam: 1.4274}))
        )
        assert th.K_tilde(r_val) == pytest.approx(float(K_100.subs(R, r_val)), rel=1e-13)
        assert th.K_tilde_as_printed(r_val) != pytest.approx(th.K_tilde(r_val), rel=1e-3)


def test_101_solves_99_and_103_is_the_flow_at_C2_min():
    alpha, K, c0 = sp.symbols("alpha K C0", positive=True)
    c_app = (c0 - K / alpha) * sp.exp(-alpha * tau) + K / alpha  # (101)
    assert sp.simplify(sp.diff(c_app, tau) + alpha * c_app - K) == 0  # (99)
    for r_val in (0.2121, 0.6):
        t = np.array([0.0, 0.3, 1.0])
        alpha_v, K_v = th.alpha_tilde(r_val, 1.4274), th.K_tilde(r_val)
        expected = [float(c_app.subs({alpha: alpha_v, K: K_v, c0: 0.4, tau: ti})) for ti in t]
        assert th.decay_exponential(t, 0.4, r_val, 1.4274) == pytest.approx(expected, rel=1e-13)
        # (103): slope of the line = D1 C̃ of (97) at C̃_min, where the sqrt term vanishes
        k = th.k_coefficients(r_val, 1.4274)
        slope = -(k["k1"] * th.C2_min(r_val) + k["k3"])
        line = th.decay_linear(t, 0.4, r_val, 1.4274)
        assert np.diff(line) / np.diff(t) == pytest.approx([slope, slope], rel=1e-12)
        assert slope < 0.0  # ERRATA 7: the printed sign would make the amplitude grow


def test_decay_numerical_against_extended_precision_quadrature():
    """τ1(C̃) = ∫_C̃^C̃0 dc / |D1 C̃(c)| with (97), evaluated in 30-digit arithmetic."""
    mpmath.mp.dps = 30
    r_val, lam_v, c0 = 0.2121, 1.4274, 0.45
    k = {n: mpmath.mpf(v) for n, v in th.k_coefficients(r_val, lam_v).items()}
    c_min = mpmath.mpf(th.C2_min(r_val))

    def elapsed(c2):
        speed = lambda c: k["k1"] * c + k["k2"] * mpmath.sqrt(c - c_min) + k["k3"]  # noqa: E731
        return mpmath.quad(lambda c: 1 / speed(c), [c2, c0])

    exit_time = float(elapsed(c_min))
    assert th.active_phase_end(c0, r_val, lam_v) == pytest.approx(exit_time, rel=1e-9)
    targets = [0.4, 0.2, 0.05, float(c_min) + 1e-4]
    times = [float(elapsed(mpmath.mpf(c))) for c in targets]
    assert th.decay_numerical(times, c0, r_val, lam_v) == pytest.approx(targets, rel=1e-8)
    after = th.decay_numerical([exit_time * 1.01], c0, r_val, lam_v)
    assert np.isnan(after).all()  # the active phase has ended


def test_116_from_56():
    c2_min = R**2 / (R**2 + sp.pi**2 / 4)
    c2_max = (R**2 * sp.pi**2 + 4) / (sp.pi**2 / 2 - 2) ** 2
    xi_116 = sp.sqrt((R**2 + sp.pi**2 / 4) * (R**2 * sp.pi**2 + 4)) / (R * (sp.pi**2 / 2 - 2))
    Rp = sp.Symbol("Rp", positive=True)
    assert sp.simplify((sp.sqrt(c2_max / c2_min) - xi_116).subs(R, Rp)) == 0
    assert sp.simplify(xi_116.subs(R, 1) - (sp.pi**2 + 4) / (sp.pi**2 - 4)) == 0
    assert th.XI_MIN == pytest.approx(float((sp.pi**2 + 4) / (sp.pi**2 - 4)), rel=1e-15)
    for r_val in SAMPLE_R:
        assert th.xi(r_val) == pytest.approx(float(xi_116.subs(R, r_val)), rel=1e-13)
    d_xi = sp.lambdify(R, sp.diff(xi_116, R))
    assert all(d_xi(r_val) < 0 for r_val in np.linspace(0.01, 0.99, 50))  # decreasing on (0, 1)


def test_113_115_damping_ratios():
    M, c, k, m = sp.symbols("M c k m", positive=True)
    eps, omega0 = m / M, sp.sqrt(k / M)
    lam_3 = c / (m * omega0)
    assert sp.simplify(sp.Rational(1, 2) * eps * lam_3 - c / (2 * sp.sqrt(k * M))) == 0  # (115)
    rig = TABLE1
    assert th.D_LO(rig.epsilon, rig.lam) == pytest.approx(
        rig.c / (2 * math.sqrt(rig.k * rig.M)), rel=1e-14
    )
    # (112)/(113): the envelope of q1 decays as exp(-α̃ ε ω0 t/2) = exp(-D ω0 t), D = ε α̃/2,
    # with α̃ = k1 of (52) = λ + (8/π²) R B_min; the NES part is the R term
    b_min, _ = _sim_minimum()
    for r_val in SAMPLE_R:
        alpha = float((lam + 8 / sp.pi**2 * R * b_min).subs({R: r_val, lam: rig.lam}))
        total = th.D_LO_NES(rig.epsilon, rig.lam, r_val)
        assert total == pytest.approx(0.5 * rig.epsilon * alpha, rel=1e-14)
        assert th.D_NES(rig.epsilon, r_val) == pytest.approx(
            0.5 * rig.epsilon * (alpha - rig.lam), rel=1e-12
        )
        assert total == pytest.approx(th.D_LO(rig.epsilon, rig.lam) + th.D_NES(rig.epsilon, r_val))


@pytest.mark.parametrize(
    "a, b, c",
    [
        (2.3, 1.1, 0.4),  # Δ = b² - 4ac < 0 (the paper's rigs)
        (0.5, 3.0, 0.2),  # Δ > 0
        (1.0, 2.0, 1.0),  # Δ = 0
        (1.0, 2.0, 1.0 + 1e-12),  # Δ just below 0: the series branch
        (1e-3, 0.5, 1e-4),  # a << b (no rig: k2/k1 < 2): the two terms nearly cancel
    ],
)
def test_closed_form_time_to_threshold_against_extended_precision(a, b, c):
    """F(s) = ∫_0^s 2u du / (a u² + b u + c) (the separable (97)) against 30-digit quadrature,
    to round-off: the two terms of the closed form are about b s / (a c) each, so the error
    bound is a few ulps of that (below F's own ulps for every rig, where b/a is bounded)."""
    from vines_theory.closed_form import _elapsed_to_threshold

    mpmath.mp.dps = 30
    for s in (1e-6, 0.01, 0.3, 0.8, 3.0):
        exact = float(mpmath.quad(lambda u: 2 * u / (a * u**2 + b * u + c), [0, s]))
        got = float(_elapsed_to_threshold(np.asarray(s), a, b, c))
        bound = 1e-12 * exact + 8 * np.finfo(float).eps * (b * s / (a * c))
        assert abs(got - exact) <= bound, (s, got, exact)


def test_decay_numerical_is_exact_to_round_off():
    """The closed-form inversion of (97) against 30-digit quadrature, tighter than DOP853's."""
    mpmath.mp.dps = 30
    for r_val, lam_v in ((0.2121, 1.4274), (0.6, 0.05), (0.02, 3.0)):
        k = {n: mpmath.mpf(v) for n, v in th.k_coefficients(r_val, lam_v).items()}
        c_min = mpmath.mpf(th.C2_min(r_val))
        c0 = c_min + mpmath.mpf("0.4")

        def elapsed(c2, k=k, c_min=c_min, c0=c0):
            speed = lambda c: k["k1"] * c + k["k2"] * mpmath.sqrt(c - c_min) + k["k3"]  # noqa: E731
            return mpmath.quad(lambda c: 1 / speed(c), [c2, c0])

        end = th.active_phase_end(float(c0), r_val, lam_v)
        assert end == pytest.approx(float(elapsed(c_min)), rel=1e-13)
        targets = [c_min + mpmath.mpf(x) for x in ("0.3", "0.1", "1e-3", "1e-8")]
        times = [float(elapsed(t)) for t in targets]
        got = th.decay_numerical(times, float(c0), r_val, lam_v)
        assert got == pytest.approx([float(t) for t in targets], rel=1e-12)


def test_the_closed_form_decay_is_well_conditioned_for_every_rig():
    """k2/k1 < 2 for every R in (0, 1] (largest at λ = 0): the closed form's two terms never
    cancel by more than a factor of about 2/s0."""
    R = np.linspace(1e-6, 1.0, 5001)
    for lam in (0.0, 0.01, 1.4274):
        k = th.k_coefficients(R, lam)
        assert np.all(k["k2"] / k["k1"] < 2.0)
