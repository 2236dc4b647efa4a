"""The analyzer under noise (issue 11 item 4): intervals, their coverage, the estimator table,
the exact path unchanged.

Expectations come from statistics, not from pasted numbers: a 1-σ interval of a Gaussian
error holds the truth with probability erf(1/√2) = 68.27 %, so over n independent points the
coverage lies within 3 sqrt(p (1 - p)/n) of it (binomial, 3 sigma); a standard deviation
estimated from N copies has a relative error 1/sqrt(2 (N - 1)).
"""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from numeric import assert_close_tree

import vines_theory as theory
from vines_decay_analyzer import estimator_choice, estimators, synthetic_decay, uncertainty
from vines_decay_analyzer.estimator_choice import Estimator
from vines_decay_analyzer.extraction import DecayData, DecayDataError, extract_backbone
from vines_decay_analyzer.noise import NormalizedNoise, normalized_noise, peak_crossings
from vines_decay_analyzer.report import WIDE_C2_FRACTION, WIDE_SIGMA
from vines_decay_analyzer.scoring import NOMINAL, score_against
from vines_msgs_py.params import TABLE1

EPS, R, LAM = TABLE1.epsilon, TABLE1.R, TABLE1.lam
W0, B = TABLE1.omega0, TABLE1.b
C2_MIN = float(theory.C2_min(R))
DTAU = W0 / 1000.0
BAGS = Path(__file__).resolve().parents[1] / "bags"
NEW_POINT_KEYS = ("C2_sigma", "sigma_sigma", "wide")


def binomial_band(n: int) -> tuple[float, float]:
    half = 3.0 * math.sqrt(NOMINAL * (1.0 - NOMINAL) / n)
    return NOMINAL - half, NOMINAL + half


@pytest.fixture(scope="module")
def linear_decay():
    """C̃ 0.5 -> 0.05 of the form (101) at the rig's rate, σ = -1.5 + 0.4 C̃ (the frequency
    methods' bias is below 3e-4 there: tests/test_extraction_synthetic.py)."""
    alpha = float(theory.alpha_tilde(R, LAM))
    rate, offset = EPS * alpha, float(theory.K_tilde(R)) / alpha
    tau = np.arange(0.0, math.log((0.5 - offset) / (0.05 - offset)) / rate, DTAU)
    return synthetic_decay.linear_law_decay(
        tau, epsilon=EPS, C2_0=0.5, rate=rate, offset=offset, sigma0=-1.5, sigma1=0.4
    )


@pytest.fixture(scope="module")
def plant_decay():
    """The Fig. 9 free decay of the plant (impacts, exact), 6 s at 1 kHz."""
    from benchmarks.extraction_runs import free_decay

    return free_decay(6.0)


def with_noise(data: DecayData, noise: dict[str, float], rng) -> DecayData:
    noisy = {c: getattr(data, c) + s * rng.standard_normal(data.t.size) for c, s in noise.items()}
    return replace(data, **noisy, noise=noise)


def q1_noise(level: float) -> dict[str, float]:
    """Noise of normalized level ν on v and v' through the q1 channels (q2 = q1 exact in
    ``synthetic_decay.as_decay_data``)."""
    return {"q1": level * B, "q1_dot": level * B * W0}


# --- the exact path ------------------------------------------------------------------------
def test_exact_data_give_the_points_of_the_estimators_bit_for_bit(linear_decay):
    data = synthetic_decay.as_decay_data(linear_decay, TABLE1)
    report = extract_backbone(data)
    zero = extract_backbone(replace(data, noise=dict.fromkeys(("q1", "q2"), 0.0)))
    v, _, v_prime, _ = TABLE1.to_normalized_state(data.q1, data.q1_dot, data.q2, data.q2_dot)
    tau_peak, C2 = estimators.envelope_peaks(W0 * data.t, v, v_prime)
    Omega = estimators.instantaneous_frequency("default", W0 * data.t, v, v_prime, tau_peak)
    assert [p.C2 for p in report.points] == C2.tolist()
    assert [p.Omega for p in report.points] == Omega.tolist()
    assert [p.to_json() for p in zero.points] == [p.to_json() for p in report.points]
    assert report.estimator == Estimator() and report.noise is None
    assert all(p.C2_sigma == 0.0 for p in report.points)  # a sampled value: no fit
    assert all(p.sigma_sigma is not None and p.sigma_sigma >= 0.0 for p in report.points)


def test_sample_bag_replay_keeps_the_live_values(capsys):
    """The recorded run's live analysis and its replay agree in every value, the intervals
    being keys of their own (tests/test_bag_sample.py compares the whole tree)."""
    from vines_cli.main import main

    assert main(["backbone", str(BAGS / "default_experiment"), "--json"]) == 0
    replay = json.loads(capsys.readouterr().out)
    live = json.loads((BAGS / "default_experiment.live.json").read_text())

    def without_intervals(points):
        return [{k: v for k, v in p.items() if k not in NEW_POINT_KEYS} for p in points]

    assert_close_tree(without_intervals(replay["points"]), without_intervals(live["points"]))
    assert all(set(NEW_POINT_KEYS) <= set(p) for p in replay["points"])
    assert replay["noise"] is None and replay["estimator"]["source"] == "exact"


# --- noise level and peaks -----------------------------------------------------------------
def test_channel_noise_maps_through_the_normalization():
    """(4)-(6) are linear: the RMS of v, v' noise from one channel is its coefficient."""
    unit = {
        c: np.array(TABLE1.to_normalized_state(*row))
        for c, row in zip(("q1", "q1_dot", "q2", "q2_dot"), np.eye(4), strict=True)
    }
    a = 3e-6
    n = normalized_noise(TABLE1, {"q1": a, "q1_dot": 0.0, "q2": 0.0, "q2_dot": 0.0}, 1e3)
    assert n.v == pytest.approx(a * abs(unit["q1"][0])) and n.v_prime == 0.0
    n = normalized_noise(TABLE1, {"q1": a, "q1_dot": 2 * a, "q2": 5 * a, "q2_dot": 7 * a}, 1e3)
    assert n.v == pytest.approx(math.hypot(a * unit["q1"][0], 5 * a * unit["q2"][0]))
    assert n.v_prime == pytest.approx(
        math.hypot(2 * a * unit["q1_dot"][2], 7 * a * unit["q2_dot"][2])
    )
    assert n.level == pytest.approx(math.sqrt((n.v**2 + n.v_prime**2) / 2))
    with pytest.raises(DecayDataError, match=r"noise\.q1"):
        replace(synthetic_decay.as_decay_data(_short_decay(), TABLE1), noise={"q1": -1.0})
    with pytest.raises(DecayDataError, match="unknown channel"):
        replace(synthetic_decay.as_decay_data(_short_decay(), TABLE1), noise={"x": 1.0})


def _short_decay():
    tau = np.arange(0.0, 60.0, DTAU)
    return synthetic_decay.linear_law_decay(
        tau, epsilon=EPS, C2_0=0.3, rate=0.01, offset=0.0, sigma0=-1.0, sigma1=0.0
    )


def test_noisy_sign_changes_near_an_extremum_are_one_peak():
    tau = np.arange(0.0, 4.0 * math.pi, 0.05)
    v_prime = np.cos(tau)
    exact = peak_crossings(tau, v_prime, noisy=False)
    bumpy = v_prime.copy()
    k = int(exact[1])
    bumpy[k - 1 : k + 3] = [0.01, -0.01, 0.01, -0.01]  # v' flips sign 5 times around one zero
    found = peak_crossings(tau, bumpy, noisy=True)
    assert found.size == exact.size
    assert abs(tau[found[1]] - tau[k]) < 0.2
    assert peak_crossings(tau, bumpy, noisy=False).size == exact.size + 4  # every change


# --- the linearized errors against Monte Carlo ---------------------------------------------
def test_propagated_noise_errors_match_the_monte_carlo_spread(linear_decay):
    d, copies = linear_decay, 60
    tau_peak, _ = estimators.envelope_peaks(d.tau, d.v, d.v_prime)
    tau_peak = tau_peak[::8]  # disjoint windows: independent points
    noise = NormalizedNoise(3e-4, 1e-4, 1000.0)
    fit = uncertainty.local_fit_errors(d.tau, d.v, d.v_prime, tau_peak, noise, 3.0, 1e6)
    crossings = uncertainty.zero_crossing_errors(d.tau, d.v, tau_peak, noise.v).noise
    i = peak_crossings(d.tau, d.v_prime, False)[::8]
    peak = uncertainty.peak_C2_errors(d.tau, d.v, d.v_prime, i, noise).noise
    rng = np.random.default_rng(7)
    omega_fit, c2_fit, omega_zc, c2_peak = [], [], [], []
    for _ in range(copies):
        v = d.v + noise.v * rng.standard_normal(d.v.size)
        v_prime = d.v_prime + noise.v_prime * rng.standard_normal(d.v.size)
        f = uncertainty.local_fit_errors(d.tau, v, v_prime, tau_peak, noise, 3.0, 1e6)
        omega_fit.append(f.Omega)
        c2_fit.append(f.C2)
        omega_zc.append(
            estimators.instantaneous_frequency("zero-crossings", d.tau, v, v_prime, tau_peak)
        )
        step = 0.5 * DTAU * v_prime[i] ** 2 / (v_prime[i] - v_prime[i + 1])
        c2_peak.append((v[i] + step) ** 2)
    tolerance = 3.0 / math.sqrt(2.0 * (copies - 1)) / math.sqrt(tau_peak.size) + 0.03
    for samples, predicted in (
        (omega_fit, fit.Omega_errors.noise),
        (c2_fit, fit.C2_errors.noise),
        (omega_zc, crossings),
        (c2_peak, peak),
    ):
        samples = np.array(samples)
        estimated = np.all(np.isfinite(samples), axis=0)  # zero crossings: not at the ends
        spread = np.std(samples[:, estimated], axis=0, ddof=1)
        ratio = np.median(spread / predicted[estimated])
        assert abs(ratio - 1.0) < tolerance, ratio


# --- coverage at the nominal rate (the test) ---------------------------------------
@pytest.mark.parametrize("level", [1e-4, 1e-3])
def test_intervals_cover_the_synthetic_truth_at_the_nominal_rate(linear_decay, level):
    """Monte Carlo of noisy synthetic decays through extract_backbone: σ̂ ± against the law,
    C̃ ± against the exact peak value, one point in eight per copy (independent windows)."""
    exact = synthetic_decay.as_decay_data(linear_decay, TABLE1)
    tau_true, C2_true = estimators.envelope_peaks(
        linear_decay.tau, linear_decay.v, linear_decay.v_prime
    )
    rng = np.random.default_rng(11)
    hits, n = np.zeros(2), 0
    for k in range(40):
        report = extract_backbone(with_noise(exact, q1_noise(level), rng))
        assert report.estimator.source == "table" and report.noise is not None
        for m, p in enumerate(report.points):
            j = int(np.argmin(np.abs(tau_true - W0 * p.t)))
            if (m + k) % 8 or abs(tau_true[j] - W0 * p.t) > 0.5 * math.pi:
                continue
            sigma_law = (float(linear_decay.Omega(np.array([W0 * p.t]))[0]) - 1.0) / EPS
            hits += [
                abs(p.sigma - sigma_law) <= p.sigma_sigma,
                abs(p.C2 - C2_true[j]) <= p.C2_sigma,
            ]
            n += 1
    low, high = binomial_band(n)
    assert n > 150
    assert low <= hits[0] / n <= high, hits / n
    assert low <= hits[1] / n <= high, hits / n


def test_intervals_cover_the_exact_run_of_a_plant_decay(plant_decay):
    """Noise on all four channels of a plant decay (impacts): the intervals hold the backbone
    extracted alike from the exact samples at the nominal rate (one active point in eight per
    copy: independent windows); ``scoring.score_against`` counts the same on all points."""
    level = 3e-4
    noise = {"q1": level * B, "q1_dot": level * B * W0, "q2": level * B, "q2_dot": level * B * W0}
    rng = np.random.default_rng(5)
    truth, hits, n = None, np.zeros(2), 0
    for k in range(40):
        report = extract_backbone(with_noise(plant_decay, noise, rng))
        if truth is None:
            truth = extract_backbone(plant_decay, estimator=report.estimator)
            truth_t = np.array([p.t for p in truth.points])
        score = score_against(report, truth, W0)
        assert score.unmatched == 0 and score.matched == len(report.active_points)
        for m, p in enumerate(report.active_points):
            if (m + k) % 8:
                continue
            q = truth.points[int(np.argmin(np.abs(truth_t - p.t)))]
            hits += [abs(p.sigma - q.sigma) <= p.sigma_sigma, abs(p.C2 - q.C2) <= p.C2_sigma]
            n += 1
    low, high = binomial_band(n)
    assert n > 100
    assert low <= hits[0] / n <= high, hits / n
    assert low <= hits[1] / n <= high, hits / n


# --- the estimator table ---------------------------------------------------------------------
def test_the_default_is_the_smallest_total_error_of_the_table():
    names = list(estimator_choice.FREQUENCY_CANDIDATES)
    assert estimator_choice.LEVELS, "the table is empty: run benchmarks/extraction_noise --table"
    chosen_windows = []
    for level in (1e-6, *estimator_choice.LEVELS, 5e-3):
        noise = NormalizedNoise(level, level, 1000.0)
        estimator = estimator_choice.choose(noise)
        errors = {n: estimator_choice.total_error(n, level) for n in names}
        best = min(errors, key=errors.__getitem__)
        assert (estimator.method, estimator.options) == estimator_choice.FREQUENCY_CANDIDATES[best]
        chosen_windows.append(estimator.options["window_periods"])
    assert chosen_windows == sorted(chosen_windows)  # more noise, longer windows
    assert estimator_choice.choose(NormalizedNoise(0.0, 0.0, 1000.0)) == Estimator()


def test_the_table_spread_grows_in_proportion_to_the_noise():
    """Linear propagation: spread/ν is the same at every level (within the Monte Carlo error
    of the table's copies and the onset of nonlinearity at the largest levels)."""
    levels = np.array(estimator_choice.LEVELS)
    for name, spread in estimator_choice.SPREAD.items():
        ratio = np.array(spread) / levels
        assert ratio.max() / ratio.min() < 1.5, name


# --- wide points, the report, the CLI and the figure ----------------------------------------
def test_wide_points_are_marked_and_the_json_carries_the_intervals(linear_decay):
    exact = synthetic_decay.as_decay_data(linear_decay, TABLE1)
    report = extract_backbone(with_noise(exact, q1_noise(3e-3), np.random.default_rng(2)))
    for p in report.points:
        expected = p.sigma_sigma > WIDE_SIGMA or p.C2_sigma > WIDE_C2_FRACTION * abs(p.C2 - C2_MIN)
        assert p.wide == expected
    document = json.loads(json.dumps(report.to_json(), allow_nan=False))
    assert document["wide_count"] == sum(p["wide"] for p in document["points"]) > 0
    assert document["noise"]["sigma_v"] == pytest.approx(3e-3)

    from vines_cli.backbone import format_report

    text = format_report(document)
    assert "+-" in text and "wide interval" in text and text.count(" *\n") > 0
    assert "chosen for the noise level" in text


def test_fig12_draws_the_intervals_and_rings_wide_points(linear_decay):
    from vines_decay_analyzer.backbone_plots import figure

    exact = synthetic_decay.as_decay_data(linear_decay, TABLE1)
    report = extract_backbone(with_noise(exact, q1_noise(3e-3), np.random.default_rng(2)))
    ax = figure("fig12", report, exact).axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any("intervals" in t for t in labels) and any("wide interval" in t for t in labels)
    assert ax.containers  # the error bars


def test_score_needs_a_ground_truth(capsys):
    from vines_cli.main import main

    assert main(["backbone", str(BAGS / "default_experiment"), "--score"]) == 2
    assert "no ground truth" in capsys.readouterr().err


def test_the_bag_reader_takes_the_noise_from_the_scene_sensors():
    from vines_ros.bag.run import RunAssembler

    run = RunAssembler()
    run.description = {"rig": TABLE1.as_dict(), "scene": {}}
    assert run.sensor_noise() is None
    run.description["scene"] = {"sensors": {"noise": {"q1": 2e-6}, "quantization": {"q2": 1e-6}}}
    noise = run.sensor_noise()
    assert noise == {"q1": 2e-6, "q1_dot": 0.0, "q2": 1e-6 / math.sqrt(12.0), "q2_dot": 0.0}


# --- end to end: a bag whose description carries the sensors' noise ------------------------
@pytest.fixture(scope="module")
def noisy_run(tmp_path_factory):
    """The paper's experiment (3 s of decay, 1 kHz) with white noise of level 1e-3 added to the
    four recorded channels, and the scene's ``sensors`` saying so; also the exact run."""
    from benchmarks.recorder_workload import run_messages, write_bag
    from vines_experiment.closed_loop import pll_scene, run_scene_loop
    from vines_experiment.end_rule import EndSettings
    from vines_msgs_py.params import FIG9_NORMALIZED_STATE
    from vines_msgs_py.state import PlantState
    from vines_pll_node.config import PLLConfig

    state = PlantState(*TABLE1.from_normalized_state(*FIG9_NORMALIZED_STATE))
    end = EndSettings(decay_duration=3.0)
    result = run_scene_loop(pll_scene(TABLE1, state, PLLConfig(), 1.1, 120.0, 1000.0, end=end))
    level = 1e-3
    noise = {"q1": level * B, "q1_dot": level * B * W0, "q2": level * B, "q2_dot": level * B * W0}
    rng = np.random.default_rng(4)
    s = result.samples
    noisy = replace(
        s, **{c: getattr(s, c) + n * rng.standard_normal(s.t.size) for c, n in noise.items()}
    )
    scene = {"excitation": {"mode": "pll", "G": 1.1}, "output": {"sample_rate": 1000.0}}
    exact_bag, noisy_bag = (
        tmp_path_factory.mktemp("exact") / "b",
        tmp_path_factory.mktemp("noisy") / "b",
    )
    exact = run_messages(result, {"rig": TABLE1.as_dict(), "scene": scene})
    write_bag(exact, exact_bag)
    description = {"rig": TABLE1.as_dict(), "scene": {**scene, "sensors": {"noise": noise}}}
    # the plant's exact state beside the measured one (docs/interfaces.md, "Ground truth")
    messages = run_messages(replace(result, samples=noisy), description, ground_truth=s)
    write_bag(messages, noisy_bag)
    return exact_bag, noisy_bag, level


def test_vines_backbone_prints_the_intervals_of_a_noisy_bag(noisy_run, capsys, tmp_path):
    from vines_cli.main import main

    _, noisy_bag, level = noisy_run
    assert main(["backbone", str(noisy_bag), "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["noise"]["level"] == pytest.approx(level, rel=1e-3)
    assert result["estimator"]["source"] == "table"
    active = [p for p in result["points"] if p["regime"] == "active"]
    assert active and all(p["C2_sigma"] > 0.0 and p["sigma_sigma"] > 0.0 for p in active)
    assert main(["backbone", str(noisy_bag), "--plot", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    assert "+-" in text and "chosen for the noise level" in text and "the scene's sensors" in text
    assert (tmp_path / "fig12_backbone.png").stat().st_size > 10_000


def test_score_against_the_ground_truth_of_the_run(noisy_run, capsys):
    """``--score``: the bag's /vines/plant/true_samples extracted by the same estimator; the
    points' errors against it and the coverage of their intervals."""
    from vines_cli.main import main
    from vines_ros.bag import read_run

    exact_bag, noisy_bag, _ = noisy_run
    truth = read_run(noisy_bag).ground_truth_data()
    exact_run = read_run(exact_bag)
    exact = exact_run.decay_data()
    assert np.array_equal(truth.t, exact.t) and truth.noise is None
    for column in ("q1", "q1_dot", "q2", "q2_dot"):
        assert np.array_equal(getattr(truth, column), getattr(exact, column)), column
    assert exact_run.ground_truth_data() is None  # an exact chain records none
    assert main(["backbone", str(noisy_bag), "--score", "--json"]) == 0
    score = json.loads(capsys.readouterr().out)["score"]
    assert score["matched"] > 10 and score["unmatched"] == 0
    assert 0.0 < score["sigma_rms_error"] < 0.1
    assert score["coverage_band"][0] < NOMINAL < score["coverage_band"][1]
    assert main(["backbone", str(noisy_bag), "--score"]) == 0
    assert "intervals hold the truth" in capsys.readouterr().out
