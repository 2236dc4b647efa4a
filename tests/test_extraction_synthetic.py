"""Frequency and amplitude estimators on synthetic decays with a known law (Sec. 5.2).

The synthetic decay v = C sin φ has a closed-form amplitude C̃(τ) of the form (101), a
frequency law σ = σ0 + σ1 C̃ and the exact derivative v'; its decay rate is the rig's ε α̃
(102), so the amplitude loses several % per period. Expectations come from the law itself.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import vines_theory as theory
from vines_decay_analyzer import estimators, synthetic_decay
from vines_msgs_py.params import TABLE1

EPS = TABLE1.epsilon
DTAU = TABLE1.omega0 / 1000.0  # 1 kHz sampling
SIGMA0, SIGMA1 = -1.5, 0.4


@pytest.fixture(scope="module")
def fast_decay():
    """C̃ from 1.8 down to 0.08 at the rig's rate ε α̃ with the offset K̃/α̃ of (101)."""
    alpha = float(theory.alpha_tilde(TABLE1.R, TABLE1.lam))
    rate, offset = EPS * alpha, float(theory.K_tilde(TABLE1.R)) / alpha
    duration = math.log((1.8 - offset) / (0.08 - offset)) / rate
    tau = np.arange(0.0, duration, DTAU)
    decay = synthetic_decay.linear_law_decay(
        tau, epsilon=EPS, C2_0=1.8, rate=rate, offset=offset, sigma0=SIGMA0, sigma1=SIGMA1
    )
    tau_peak, C2_peak = estimators.envelope_peaks(tau, decay.v, decay.v_prime)
    return decay, tau_peak, C2_peak, rate, offset


def sigma_error(decay, tau_peak, method, **options):
    Omega = estimators.instantaneous_frequency(
        method, decay.tau, decay.v, decay.v_prime, tau_peak, **options
    )
    return (Omega - decay.Omega(tau_peak)) / EPS


def test_the_synthetic_decay_is_as_fast_as_the_rig(fast_decay):
    decay, *_ = fast_decay
    assert synthetic_decay.envelope_loss_per_period(decay, 0.0) > 0.04
    assert synthetic_decay.envelope_loss_per_period(decay, decay.tau[-1] - 7.0) > 0.06


def test_peaks_are_maxima_of_the_envelope_with_C2_equal_to_v_squared(fast_decay):
    decay, tau_peak, C2_peak, rate, offset = fast_decay
    assert tau_peak.size > 50
    # at v' = 0: tan φ = Ω/δ, so v² = C² Ω²/(Ω² + δ²) with δ = -C'/C
    C2 = decay.C2(tau_peak)
    Omega = decay.Omega(tau_peak)
    delta = rate * (C2 - offset) / (2.0 * C2)
    expected = C2 * Omega**2 / (Omega**2 + delta**2)
    np.testing.assert_allclose(C2_peak, expected, rtol=2e-6)
    # and they are local maxima of (93) of the exact signal
    for shift in (-0.05, 0.05):
        near = synthetic_decay.linear_law_decay(
            tau_peak + shift,
            epsilon=EPS,
            C2_0=1.8,
            rate=rate,
            offset=offset,
            sigma0=SIGMA0,
            sigma1=SIGMA1,
        )
        assert np.all(near.v**2 + near.v_prime**2 < C2_peak)


def test_default_recovers_sigma_better_than_1e_3_at_every_peak(fast_decay):
    decay, tau_peak, *_ = fast_decay
    error = sigma_error(decay, tau_peak, "default")
    assert np.all(np.isfinite(error))  # no point dropped, record ends included
    assert np.max(np.abs(error)) < 3e-4  # docs/extraction.md: 2.0e-4 (the target: 1e-3)


def test_zero_crossings_recover_sigma_better_than_1e_3(fast_decay):
    decay, tau_peak, *_ = fast_decay
    error = sigma_error(decay, tau_peak, "zero-crossings")
    inside = np.isfinite(error)
    assert np.count_nonzero(~inside) <= 2  # before the first/after the last mid-crossing
    assert np.max(np.abs(error[inside])) < 4e-4  # docs/extraction.md: 2.9e-4


def test_raw_derivative_at_the_peaks_reads_Omega_squared_not_Omega(fast_decay):
    """d/dτ atan2(v, v') = -v''/v at v' = 0, which is Ω² + O(δ²): twice the detuning."""
    decay, tau_peak, *_ = fast_decay
    Omega = decay.Omega(tau_peak)
    raw = estimators.instantaneous_frequency(
        "raw-derivative", decay.tau, decay.v, decay.v_prime, tau_peak
    )
    assert np.max(np.abs(raw - Omega**2)) / EPS < 0.05
    assert np.min(np.abs(raw - Omega)) / EPS > 0.5


def test_one_period_mean_is_biased_beyond_1e_3_for_this_decay_rate(fast_decay):
    decay, tau_peak, *_ = fast_decay
    error = sigma_error(decay, tau_peak, "one-period-mean")
    assert np.nanmax(np.abs(error)) > 1e-2  # docs/extraction.md: 1.6e-2 max
    assert np.nanmedian(error) > 1e-3  # and 2e-3 median: a bias, not noise at the ends


def test_hilbert_on_the_fast_decay_is_a_cross_check_only(fast_decay):
    """Trimmed Hilbert: unbiased in the median, but the end effects survive the trimming
    where the amplitude has become small (docs/extraction.md: max 0.17, median 1.6e-4)."""
    decay, tau_peak, *_ = fast_decay
    error = sigma_error(decay, tau_peak, "hilbert")
    kept = np.isfinite(error)
    assert abs(np.median(error[kept])) < 1e-3
    assert np.max(np.abs(error[kept])) > 0.1


def test_default_window_without_the_mean_offset_correction_is_biased(fast_decay):
    """The mean of the (95) ripple, atan(δ/(1 + Ω)), drifts with δ: its slope is a bias."""
    decay, tau_peak, *_ = fast_decay
    theta = estimators.phase(decay.v, decay.v_prime)
    log_C = np.log(estimators.envelope(decay.v, decay.v_prime))
    fits = [
        estimators.local_phase_fit(decay.tau, theta, log_C, tau_peak, 2.0, correction)
        for correction in (True, False)
    ]
    corrected, uncorrected = ((f.Omega - decay.Omega(tau_peak)) / EPS for f in fits)
    assert np.max(np.abs(corrected)) < 1e-3 < np.max(np.abs(uncorrected))
    # the local fit also recovers the decay rate δ = -C'/C
    _, _, _, rate, offset = fast_decay
    C2 = decay.C2(tau_peak)
    np.testing.assert_allclose(fits[0].delta, rate * (C2 - offset) / (2 * C2), rtol=5e-4)


def test_hilbert_has_end_effects_that_trimming_removes():
    tau = np.arange(0.0, math.log(1e3) / (EPS * 1.535), DTAU)  # decays to C̃ = 1e-3
    decay = synthetic_decay.linear_law_decay(
        tau, epsilon=EPS, C2_0=1.0, rate=EPS * 1.535, offset=0.0, sigma0=SIGMA0, sigma1=SIGMA1
    )
    tau_peak, _ = estimators.envelope_peaks(tau, decay.v, decay.v_prime)
    untrimmed = sigma_error(decay, tau_peak, "hilbert", trim_periods=0.0)
    assert abs(untrimmed[0]) > 0.5  # the first peak, right after the record starts
    trimmed = sigma_error(decay, tau_peak, "hilbert")  # default: 5 periods trimmed
    kept = np.isfinite(trimmed)
    assert np.all(~kept[:10]) and np.count_nonzero(~kept) >= 18
    early = kept & (decay.C2(tau_peak) > 0.1)  # away from the small-amplitude end
    assert np.max(np.abs(trimmed[early])) < 0.1
    assert np.median(np.abs(trimmed[early])) < 0.02


def test_backbone_law_decay_default_bias_below_1e_3_away_from_the_threshold():
    """First-order free decay on the SIM (97) with σ from (66), started at C̃_max."""
    R, lam = TABLE1.R, TABLE1.lam
    C2_0 = float(theory.C2_max(R))
    end = theory.active_phase_end(C2_0, R, lam) / EPS
    tau = np.arange(0.0, 0.999 * end, DTAU)
    decay = synthetic_decay.backbone_law_decay(tau, TABLE1, C2_0)
    tau_peak, C2_peak = estimators.envelope_peaks(tau, decay.v, decay.v_prime)
    error = sigma_error(decay, tau_peak, "default")
    smooth_part = C2_peak > 3.0 * float(theory.C2_min(R))
    assert np.count_nonzero(smooth_part) > 20
    assert np.max(np.abs(error[smooth_part])) < 1e-3


def test_unknown_method_and_option_name_the_allowed_ones(fast_decay):
    decay, tau_peak, *_ = fast_decay
    args = (decay.tau, decay.v, decay.v_prime, tau_peak)
    with pytest.raises(estimators.EstimatorError, match="allowed: default, zero-crossings"):
        estimators.instantaneous_frequency("fft", *args)
    with pytest.raises(estimators.EstimatorError, match="allowed: window_periods"):
        estimators.instantaneous_frequency("default", *args, window=3)
    with pytest.raises(estimators.EstimatorError, match=r"window_periods must be a number >= 0\.5"):
        estimators.instantaneous_frequency("default", *args, window_periods=0.1)
