"""PLL blocks against their transfer functions and the paper's equations (83)-(90)."""

from __future__ import annotations

import cmath
import math

import numpy as np
import pytest
import sympy as sp
from scipy import signal

from vines_pll_node.blocks import (
    LockDetector,
    LowPassFilter,
    ModulationDetector,
    PhasorDetector,
    PIController,
    SettleDetector,
    VoltageControlledOscillator,
    product_detector,
    wrap_phase,
)

DTAU = 55.38982371860982 / 100.0  # Table 1 omega0 at 100 Hz


def test_lpf_step_response_is_the_continuous_one_at_the_samples():
    lpf = LowPassFilter(Omega_L=2.0, dtau=DTAU)
    outputs = [lpf.update(1.0) for _ in range(20)]
    tau = DTAU * np.arange(1, 21)
    np.testing.assert_allclose(outputs, 1.0 - np.exp(-2.0 * tau), rtol=0, atol=1e-15)


@pytest.mark.filterwarnings("ignore::scipy.signal.BadCoefficients")
def test_lpf_matches_scipy_zoh_discretization_of_86():
    Omega_L = 2.0
    system = signal.cont2discrete(([Omega_L], [1.0, Omega_L]), DTAU, method="zoh")
    u = np.random.default_rng(1).normal(size=200)
    _, expected = signal.dlsim(system, u)
    lpf = LowPassFilter(Omega_L, DTAU)
    outputs = []
    for value in u:  # dlsim's y[n] is the state before input n enters: our output before update
        outputs.append(lpf.output)
        lpf.update(value)
    np.testing.assert_allclose(outputs, expected[:, 0], rtol=1e-12, atol=1e-14)


def test_lpf_frequency_response_tends_to_86_for_short_periods():
    Omega_L, omega = 2.0, 1.0
    for dtau in (0.05, 0.005):
        lpf = LowPassFilter(Omega_L, dtau)
        tau = dtau * np.arange(int(60.0 / dtau))
        out = []
        for x in tau:
            out.append(lpf.output)
            lpf.update(math.sin(omega * x))
        tail = tau > 30.0  # transient e^{-2 tau} gone; least-squares fit of the sinusoid
        basis = np.column_stack([np.sin(omega * tau[tail]), np.cos(omega * tau[tail])])
        (a, b), *_ = np.linalg.lstsq(basis, np.asarray(out)[tail], rcond=None)
        response = complex(a, b)  # out = Re(response e^{i omega tau}) for sin input -> 1
        a_ = math.exp(-Omega_L * dtau)
        zoh = (1.0 - a_) / (cmath.exp(1j * omega * dtau) - a_)  # H(z) of the ZOH equivalent
        assert abs(response - zoh) < 1e-9
        held = cmath.exp(-0.5j * omega * dtau)  # the held (staircase) input lags by dtau/2
        continuous = Omega_L / (1j * omega + Omega_L) * held  # (86)
        assert abs(response - continuous) < 0.2 * (omega * dtau) ** 2


@pytest.mark.filterwarnings("ignore::scipy.signal.BadCoefficients")
def test_pi_controller_is_87_with_the_errata_11_form():
    K_p, K_I = 0.3, 0.02
    system = signal.cont2discrete(([K_p, K_I], [1.0, 0.0]), DTAU, method="zoh")
    e = np.random.default_rng(2).normal(size=100)
    _, expected = signal.dlsim(system, e)
    pi = PIController(K_p, K_I, DTAU)
    np.testing.assert_allclose([pi.update(x) for x in e], expected[:, 0], rtol=1e-12, atol=1e-14)
    pi = PIController(K_p, K_I, DTAU)
    constant = [pi.update(0.5) for _ in range(10)]  # y = K_p e + K_I e tau
    np.testing.assert_allclose(constant, K_p * 0.5 + K_I * 0.5 * DTAU * np.arange(10), atol=1e-15)


def test_vco_integrates_the_phase_89_and_its_segments_are_continuous():
    omega0 = 55.38982371860982
    vco = VoltageControlledOscillator(Omega_VCO=0.99, omega0=omega0, theta0=0.3)
    Tc = 0.01
    controls = np.random.default_rng(3).normal(scale=1e-3, size=50)
    theta_exact = 0.3 + omega0 * Tc * np.cumsum(0.99 + controls)
    for y, expected in zip(controls, theta_exact, strict=True):
        vco.set_control(y)
        start, omega = vco.theta, vco.omega
        theta = vco.advance(Tc)
        assert theta == start + omega * Tc  # the plant's segment phase at the next instant
        assert theta == pytest.approx(expected, rel=1e-14)


def test_product_detector_mean_has_the_corrected_sign_of_84():
    x, phi, C, eG = sp.symbols("x phi C eG", real=True)
    e_tilde = eG * sp.sin(x)
    v = C * sp.sin(x - sp.pi / 2 - phi)  # response lagging the excitation by pi/2 + phi
    mean = sp.integrate(e_tilde * v, (x, 0, 2 * sp.pi)) / (2 * sp.pi)
    assert sp.simplify(mean + eG * C * sp.sin(phi) / 2) == 0  # -(1/2) eps G C sin(phi)
    theta = np.linspace(0.0, 2.0 * math.pi, 4001)[:-1]
    numeric = np.mean(product_detector(0.2 * np.sin(theta), 0.7 * np.sin(theta - 1.6)))
    assert numeric == pytest.approx(-0.5 * 0.2 * 0.7 * math.sin(1.6 - math.pi / 2), rel=1e-12)


def _feed(detector, alpha, C, harmonics, Omega=0.99, n=400, dtau=DTAU):
    """Sample v = C sin(Theta + alpha) + sum h sin(k Theta + beta) at the control instants."""
    for step in range(n):
        tau = step * dtau
        theta = Omega * tau
        v = C * math.sin(theta + alpha)
        v_prime = C * Omega * math.cos(theta + alpha)
        for k, h, beta in harmonics:
            v += h * math.sin(k * theta + beta)
            v_prime += h * k * Omega * math.cos(k * theta + beta)
        phasor = detector.update(tau, v, v_prime, theta, Omega)
    return phasor


def test_phasor_detector_returns_the_fundamental_and_averages_the_harmonics_out():
    alpha, C = -1.4, 0.43
    harmonics = [(3, 0.01, 0.3), (5, 0.004, -1.0)]
    detector = PhasorDetector()
    phasor = _feed(detector, alpha, C, harmonics)
    exact = C * cmath.exp(1j * alpha)
    ripple = abs(detector.instantaneous - exact)
    assert abs(phasor - exact) < 0.02 * ripple  # averaged over exactly one VCO period
    pure = _feed(PhasorDetector(), alpha, C, [])
    assert abs(pure - exact) < 1e-13


def test_phasor_detector_uses_only_displacements_after_the_first_sample():
    """The velocity of q1 jumps at impacts: the detector must not depend on it."""
    detector, C, alpha, Omega = PhasorDetector(), 0.43, -1.4, 0.99
    for step in range(60):
        tau = step * DTAU
        theta = Omega * tau
        v_prime = C * Omega * math.cos(theta + alpha) if step == 0 else 1e3 * (-1) ** step
        phasor = detector.update(tau, C * math.sin(theta + alpha), v_prime, theta, Omega)
    assert abs(phasor - C * cmath.exp(1j * alpha)) < 1e-13


def test_phase_error_sign_lag_above_quarter_period_is_positive():
    # v lags e~ = sin(Theta) by pi/2 + 0.1: v = C sin(Theta - pi/2 - 0.1)
    phasor = _feed(PhasorDetector(), -math.pi / 2 - 0.1, 0.5, [])
    lag = -cmath.phase(phasor)
    assert wrap_phase(lag - math.pi / 2) == pytest.approx(0.1, abs=1e-12)


def test_lock_detector_counts_clean_periods_and_resets_outside_the_band():
    lock = LockDetector(tolerance=0.01, periods=3)
    for _ in range(2):
        lock.update(0.0, False)
        lock.update(0.005, True)
    assert lock.count == 2 and not lock.locked
    lock.update(0.02, False)  # leaves the band: reset at once, this period does not count
    assert lock.count == 0
    lock.update(0.0, True)
    assert lock.count == 0
    for _ in range(3):
        lock.update(-0.009, True)
    assert lock.locked


def test_settle_detector_uses_the_relative_spread_over_the_window():
    settle = SettleDetector(tolerance=1e-3, periods=4)
    values = [1.0, 1.0002, 0.9998, 1.0001]
    assert not any(settle.update(x) for x in values)  # window needs periods + 1 values
    assert settle.update(1.0)
    assert settle.spread == pytest.approx(0.0004 / np.mean([*values, 1.0]), rel=1e-12)
    assert not settle.update(1.002)


def test_modulation_detector_ignores_relaxation_and_flags_modulation():
    k = np.arange(200)
    relaxing = ModulationDetector(tolerance=0.05, periods=40)
    assert not any(relaxing.update(0.4 + 1.0 * math.exp(-x / 20.0)) for x in k)
    assert relaxing.index < 1e-12
    modulated = ModulationDetector(tolerance=0.05, periods=40)
    flags = [modulated.update(0.5 * (1.0 + 0.2 * math.sin(2 * math.pi * x / 25.0))) for x in k]
    assert flags[-1]
    # peak-to-peak 0.2 around 0.5: 1.6 cycles in the window travel 0.64 up and down, the net
    # change is at most 0.2, so the index lies in [(0.64 - 0.2)/1.0, 0.64/1.0] (sampling: -1 %)
    assert 0.43 < modulated.index < 0.64


@pytest.mark.parametrize("phase_reference", ["displacement", "force"])
@pytest.mark.parametrize("detector", ["phasor", "product", "product_normalized"])
def test_the_loops_error_signal_has_the_sign_and_gain_of_83(detector, phase_reference):
    """v lagging the phase reference by pi/2 + phi: the measured phase error is phi and the
    detector output averages to -(1/2) eps G C sin(phi) (raw 83, ERRATA 10), or to -(1/2) sin(phi)
    for the normalized detectors (DETECTOR_GAIN)."""
    from vines_msgs_py.params import TABLE1
    from vines_pll_node.config import PLLConfig
    from vines_pll_node.pll import PhaseLockedLoop

    rig, G, C, phi = TABLE1, 1.1, 0.45, 0.2
    config = PLLConfig(detector=detector, phase_reference=phase_reference)
    pll = PhaseLockedLoop(rig, config, G)
    Omega = pll.vco.Omega
    beta = math.atan(rig.epsilon * rig.lam * Omega) if phase_reference == "force" else 0.0
    outputs = []
    for n in range(4000):
        t = n * pll.Tc
        theta = pll.vco.theta = Omega * rig.omega0 * t
        response = theta + beta - math.pi / 2 - phi
        outputs.append(pll._measure(t, C * math.sin(response), C * Omega * math.cos(response)))
        if n > 20:  # past the first VCO period of the phasor's window
            assert pll.phase_error == pytest.approx(phi, abs=1e-12)
            assert pll.amplitude == pytest.approx(C, rel=1e-12)
    # (83) with the reference e~ or the force e~ + eps lam e~' (amplitude eps G / cos(beta))
    gain = 0.5 * rig.epsilon * G * C / math.cos(beta) if detector == "product" else 0.5
    averaged = outputs[100:]
    # the 2 Omega term (amplitude = gain) sums to at most gain / sin(Omega dtau) over the samples
    ripple = gain / (len(averaged) * math.sin(Omega * rig.omega0 * pll.Tc))
    assert np.mean(averaged) == pytest.approx(-gain * math.sin(phi), abs=ripple)
