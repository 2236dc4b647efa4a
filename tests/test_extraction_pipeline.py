"""extract_backbone end to end on synthetic data: release, regimes, report, bad input."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import vines_theory as theory
from vines_decay_analyzer import regimes, synthetic_decay
from vines_decay_analyzer.estimators import EstimatorError
from vines_decay_analyzer.extraction import (
    DecayData,
    DecayDataError,
    Impacts,
    extract_backbone,
    find_release_time,
)
from vines_msgs_py.errors import VinesError
from vines_msgs_py.params import TABLE1, RigParameters

EPS, R = TABLE1.epsilon, TABLE1.R
C2_MIN = float(theory.C2_min(R))


@pytest.fixture(scope="module")
def synthetic():
    """A decay through C̃_min: points above it are 'irregular' (no impacts), below 'inactive'."""
    rate = EPS * float(theory.alpha_tilde(R, TABLE1.lam))
    tau = np.arange(0.0, math.log(0.5 / (0.3 * C2_MIN)) / rate, TABLE1.omega0 / 1000.0)
    decay = synthetic_decay.linear_law_decay(
        tau, epsilon=EPS, C2_0=0.5, rate=rate, offset=0.0, sigma0=-1.4, sigma1=0.5
    )
    return decay, synthetic_decay.as_decay_data(decay, TABLE1)


def test_release_at_a_zero_crossing_between_samples_is_found_to_a_microsecond():
    fs, omega = 1000.0, TABLE1.omega_from_Omega(0.9901)
    t = np.arange(0, 3000) / fs
    t_off = 37 * math.pi / omega  # a zero crossing of e, not on a sample
    e = np.where(t < t_off, 1.4e-4 * np.sin(omega * t), 0.0)
    assert abs(find_release_time(t, e) - t_off) < 1e-6
    assert find_release_time(t, np.zeros_like(t)) == t[0]
    with pytest.raises(DecayDataError, match="no release"):
        find_release_time(t, 1.4e-4 * np.sin(omega * t))


def test_report_points_follow_the_synthetic_law(synthetic):
    decay, data = synthetic
    report = extract_backbone(data)
    assert report.release_time == data.t[0] and report.points_dropped == 0
    t = np.array([p.t for p in report.points])
    sigma_true = (decay.Omega(TABLE1.omega0 * t) - 1.0) / EPS
    assert np.max(np.abs([p.sigma for p in report.points] - sigma_true)) < 1e-3
    np.testing.assert_allclose(report.C2_at_release, 0.5, rtol=1e-4)
    for p in report.points:
        assert p.regime == ("inactive" if p.C2 < C2_MIN else "irregular")  # no impacts
        expected = theory.backbone_sigma(p.C2, R, "right")
        assert (p.sigma_theory is None) == (p.C2 < C2_MIN)
        if p.sigma_theory is not None:
            assert p.sigma_theory == pytest.approx(expected, rel=1e-12)
    assert report.sigma_residual.count == 0 and report.D_NES_measured is None


def test_json_has_the_contract_keys_and_no_nan(synthetic):
    _, data = synthetic
    document = extract_backbone(data, method="zero-crossings").to_json()
    text = json.dumps(document, allow_nan=False)
    assert json.loads(text)["method"] == "zero-crossings"
    for key in (
        "points",
        "release_time",
        "C2_at_release",
        "sigma_residual_median",
        "sigma_residual_max",
        "D_NES_measured",
        "D_NES_theory",
        "method",
    ):
        assert key in document
    assert set(document["points"][0]) >= {"t", "C2", "Omega", "sigma", "regime", "sigma_theory"}
    assert {p["regime"] for p in document["points"]} <= set(regimes.REGIMES)
    assert document["D_NES_theory"] == pytest.approx(float(theory.D_NES(EPS, R)))


def periodic_impacts(n: int, C2: float, scale_B: float = 1.0):
    """Peaks at τ = iπ (Ω = 1) and impacts half way between them on alternating walls."""
    tau_peak = math.pi * np.arange(n)
    impact_tau = tau_peak + 0.5 * math.pi
    wall = np.where(np.arange(n) % 2 == 0, 1.0, -1.0)
    B = np.full(n, scale_B * float(theory.sim_B(C2, R, "right")))
    return tau_peak, np.ones(n), np.full(n, C2), impact_tau, wall, B


def test_regimes_two_symmetric_impacts_on_the_sim_are_active():
    labels, B = regimes.label_regimes(*periodic_impacts(8, 0.2), R)
    assert labels[1:] == ["active"] * 7  # the first peak has only one impact in its period
    assert labels[0] == "irregular"
    np.testing.assert_allclose(B[1:], theory.sim_B(0.2, R, "right"), rtol=1e-12)


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        ("drop_one_impact", "irregular"),
        ("same_wall", "irregular"),
        ("off_sim", "irregular"),
        ("below_threshold", "inactive"),
    ],
)
def test_regimes_otherwise_irregular_or_inactive(change, expected):
    C2 = 0.5 * C2_MIN if change == "below_threshold" else 0.2
    tau_peak, Omega, C2s, impact_tau, wall, B = periodic_impacts(8, C2)
    if change == "drop_one_impact":
        impact_tau, wall, B = np.delete(impact_tau, 4), np.delete(wall, 4), np.delete(B, 4)
    elif change == "same_wall":
        wall = np.ones_like(wall)
    elif change == "off_sim":
        B = 1.3 * B
    if change == "below_threshold":
        B = np.ones_like(B)
    labels, _ = regimes.label_regimes(tau_peak, Omega, C2s, impact_tau, wall, B, R)
    affected = [4, 5] if change == "drop_one_impact" else range(1, 8)
    assert all(labels[i] == expected for i in affected)


def test_reference_residuals_are_measured_against_the_interpolated_reference():
    from vines_decay_analyzer.report import compare_with_reference

    C2 = np.array([0.1, 0.2, 0.3])
    reference = [(0.05, -1.0), (0.35, -0.4)]  # σ_ref = -1.0 + 2 (C̃ - 0.05)
    comparison = compare_with_reference(C2, np.array([-0.95, -0.75, -0.45]), reference, R)
    # residuals: -0.95 - (-0.9) = -0.05, -0.75 - (-0.7) = -0.05, -0.45 - (-0.5) = +0.05
    assert comparison.residual.median == pytest.approx(-0.05)
    assert comparison.residual.max == pytest.approx(0.05)
    expected = np.array([-1.0, -0.4]) - theory.backbone_sigma(np.array([0.05, 0.35]), R)
    assert comparison.reference_minus_theory.median == pytest.approx(np.median(expected))


def test_bad_input_raises_vines_errors_naming_the_problem(synthetic):
    _, data = synthetic
    arrays = dict(
        t=data.t, q1=data.q1, q1_dot=data.q1_dot, q2=data.q2, q2_dot=data.q2_dot, e=data.e
    )
    with pytest.raises(DecayDataError, match="same length"):
        DecayData(TABLE1, **{**arrays, "e": data.e[:-1]})
    with pytest.raises(DecayDataError, match="q1 contains non-finite"):
        DecayData(TABLE1, **{**arrays, "q1": np.full_like(data.q1, np.nan)})
    with pytest.raises(DecayDataError, match="strictly increasing"):
        DecayData(TABLE1, **{**arrays, "t": data.t[::-1]})
    with pytest.raises(DecayDataError, match="release_time must lie in"):
        DecayData(TABLE1, **arrays, release_time=data.t[-1] + 1.0)
    with pytest.raises(DecayDataError, match=r"impacts\.wall must be"):
        Impacts(t=[0.1], wall=[0.0], rel_vel_before=[1.0], rel_vel_after=[-0.6])
    with pytest.raises(DecayDataError, match="at least 3 are needed"):
        extract_backbone(DecayData(TABLE1, **arrays, release_time=data.t[-50]))
    with pytest.raises(EstimatorError, match="unknown method 'fft'"):
        extract_backbone(data, method="fft")
    with pytest.raises(EstimatorError, match="allowed: window_periods, symmetry_tolerance"):
        extract_backbone(data, window=2.0)
    with pytest.raises(EstimatorError, match="sim_tolerance must lie in"):
        extract_backbone(data, sim_tolerance=2.0)
    with pytest.raises(DecayDataError, match="at least 2 finite"):
        extract_backbone(data, reference_points=[(0.1, -1.0)])
    assert issubclass(DecayDataError, VinesError) and issubclass(EstimatorError, VinesError)


def test_elastic_undamped_rig_gives_a_report_without_nan():
    """r = 1, c = 0 (the stress_elastic_undamped scene): R = 0, so C̃_min = 0, D_NES = 0 and
    (97) never reaches C̃_min; the report says so with nulls instead of crashing."""
    rig = RigParameters(c=0.0, r=1.0)
    tau = np.arange(0.0, 40 * 2 * math.pi, rig.omega0 / 1000.0)
    decay = synthetic_decay.linear_law_decay(
        tau, epsilon=rig.epsilon, C2_0=0.3, rate=1e-4, offset=0.0, sigma0=-1.0, sigma1=0.2
    )
    report = extract_backbone(synthetic_decay.as_decay_data(decay, rig))
    document = json.loads(json.dumps(report.to_json(), allow_nan=False))
    assert document["D_NES_theory"] == 0.0 and document["D_NES_measured"] is None
    assert document["active_end_time_theory"] is None
    assert document["C2_at_release"] == pytest.approx(0.3, rel=1e-4)
