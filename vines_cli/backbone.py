"""``vines backbone BAG``, ``vines bag salvage BROKEN OUTDIR``, ``vines bag check BAG``: replay,
repair and check bags.

``backbone`` decodes a recorded run (bag directory or bare ``.mcap``) with
:func:`~vines_ros.bag.read_run`, the same assembly the live analyzer uses, runs
:func:`~vines_decay_analyzer.extraction.extract_backbone` and prints the backbone points,
regimes, residuals against (66) and the decay-rate / damping figures (or one JSON object).
Each point shows its 1-σ interval (± of C̃ and σ̂: the sensors' noise from the scene's
``sensors`` and the fit) and is marked when the interval is wide; ``--score`` compares the
backbone with the one extracted, by the same estimator, from the run's ground truth.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from vines_msgs_py.errors import VinesError


def add_parser(subparsers) -> None:
    """Register ``backbone`` and ``bag`` (``salvage``, ``check``) on the ``vines`` subparsers."""
    from vines_decay_analyzer.estimators import FREQUENCY_METHODS

    p = subparsers.add_parser(
        "backbone",
        help="backbone points, regimes and damping from a recorded free decay (bag)",
        description="Free-decay backbone extraction of Sec. 5.2 from a vines bag, compared "
        "with the corrected backbone (66), the envelopes (97), (101), (103) and D_NES (113).",
    )
    p.add_argument("bag", metavar="BAG", help="bag directory (with metadata.yaml) or .mcap file")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plot", metavar="DIR", help="write the Figs. 9, 10, 12, 15-16 views into DIR")
    from vines_theory.figure_style import add_figure_arguments

    add_figure_arguments(p)
    p.add_argument(
        "--method",
        default="default",
        choices=list(FREQUENCY_METHODS),
        help="instantaneous-frequency estimator (default: %(default)s; on noisy data the "
        "estimator with the smallest error at the noise level)",
    )
    p.add_argument(
        "--score",
        action="store_true",
        help="compare with the backbone of the run's ground truth (exact state): error of "
        "each active point and how often its interval holds the truth",
    )
    p.set_defaults(func=run_backbone)

    bag = subparsers.add_parser("bag", help="bag utilities (check a bag, salvage a broken one)")
    bag_commands = bag.add_subparsers(dest="bag_command", metavar="SUBCOMMAND", required=True)
    s = bag_commands.add_parser(
        "salvage",
        help="recover every complete record of a bag whose recorder was killed",
        description="Reads the broken MCAP file(s) in stream order and writes every complete "
        "record into a new, valid bag; the chunk being written at the kill is lost.",
    )
    s.add_argument("broken", metavar="BROKEN", help="broken bag directory or .mcap file")
    s.add_argument("outdir", metavar="OUTDIR", help="new bag directory to create")
    s.set_defaults(func=run_salvage)
    c = bag_commands.add_parser(
        "check",
        help="integrity of a bag per chunk (exit 0 intact, 1 damaged, 2 not a bag)",
        description="Reads every record of the bag's MCAP file(s): per chunk its offset, "
        "message count, log-time range and CRC; the data-section and summary CRCs, the "
        "footer; and metadata.yaml against the MCAP file(s). Exit code 0 if intact, 1 if "
        "damaged (then `vines bag salvage` recovers the intact chunks), 2 for a path that is "
        "no bag.",
    )
    c.add_argument("bag", metavar="BAG", help="bag directory (with metadata.yaml) or .mcap file")
    c.add_argument("--json", action="store_true", help="print one JSON object")
    c.set_defaults(func=run_check)


def run_backbone(args: argparse.Namespace) -> int:
    from vines_cli.common import writable_output_path
    from vines_decay_analyzer.extraction import extract_backbone
    from vines_ros.bag import read_run

    plot_dir = writable_output_path(args.plot, "--plot") if args.plot is not None else None
    run = read_run(args.bag)
    data = run.decay_data()
    report = extract_backbone(data, args.method)
    written = []
    if plot_dir is not None:
        from vines_decay_analyzer.backbone_plots import write_plots

        written = write_plots(report, data, plot_dir, args.figure_format, args.dpi)
    result = report.to_json()
    if args.score:
        result["score"] = score_run(run, report, data.rig.omega0)
    if args.json:
        json.dump({**result, "bag": str(args.bag)}, sys.stdout, indent=2, allow_nan=False)
        print()
    else:
        print(format_report(result))
    for path in written:
        print(f"wrote {path}", file=sys.stderr if args.json else sys.stdout)
    return 0


class NoGroundTruthError(VinesError):
    """``--score`` on a run that recorded no ground truth."""


def score_run(run: Any, report: Any, omega0: float) -> dict[str, Any]:
    """``report`` against the run's ground truth extracted by the same estimator
    (:func:`~vines_decay_analyzer.scoring.score_against`), as JSON."""
    from vines_decay_analyzer.extraction import extract_backbone
    from vines_decay_analyzer.scoring import score_against

    truth_data = run.ground_truth_data()
    if truth_data is None:
        raise NoGroundTruthError(
            "--score: the bag holds no ground truth (the exact state a run with a noisy "
            "measurement chain records on /vines/plant/true_samples)"
        )
    truth = extract_backbone(truth_data, estimator=report.estimator)
    return score_against(report, truth, omega0).to_json()


def _number(value: float | None, spec: str = ".5g") -> str:
    return "-" if value is None else format(value, spec)


def _forced_motion_lines(result: dict[str, Any]) -> list[str]:
    """What the decay started from: the forced motion's regime, and whether the decay is the
    backbone of the considered mode (only from the symmetric 2-IPP motion)."""
    from vines_decay_analyzer.impact_pattern import describe

    regime = result.get("forced_regime")
    if regime is None:
        return []
    if result.get("is_mode_backbone"):
        return [f"forced motion before the release: {describe(regime)} ({regime})"]
    return [
        f"NOT THE BACKBONE of the considered mode: the forced motion before the release was "
        f"{describe(regime)} ({regime}), not the symmetric 2-IPP motion"
    ]


def _noise_line(result: dict[str, Any]) -> str:
    noise = result.get("noise")
    if not noise:
        return "noise: none (exact data); the intervals come from the fit alone"
    return (
        f"noise (the scene's sensors): RMS of v {noise['sigma_v']:.3g}, of v' "
        f"{noise['sigma_v_prime']:.3g} (level {noise['level']:.3g}, at "
        f"{noise['sample_rate']:.4g} Hz); intervals from the noise and the fit"
    )


def _estimator_line(result: dict[str, Any]) -> str:
    estimator = result.get("estimator") or {}
    options = ", ".join(
        f"{k} {'every sample' if v >= 1e6 else format(v, 'g')}"
        for k, v in (estimator.get("options") or {}).items()
    )
    frequency = estimator.get("method", result["method"]) + (f" ({options})" if options else "")
    if estimator.get("amplitude") == "fit":
        amplitude = f"local fit of {estimator['amplitude_window_periods']:g} periods"
    else:
        amplitude = "peak value v^2 (93)"
    source = {"table": "chosen for the noise level", "exact": "exact path", "given": "as asked"}
    return (
        f"estimator: frequency {frequency}, C2 {amplitude} "
        f"({source.get(estimator.get('source', 'exact'), '')})"
    )


def _interval(value: float, error: float | None, spec: str) -> str:
    return f"{value:{spec}} +- {_number(error, '.1e'):>7}"


def _wide_line(result: dict[str, Any], shown: int) -> list[str]:
    thresholds = result.get("wide_thresholds")
    if not thresholds:
        return []
    return [
        f"* wide interval ({result.get('wide_count', 0)} points, {shown} listed): +-sigma > "
        f"{thresholds['sigma']:g} or +-C2 > "
        f"{thresholds['C2_fraction_of_distance_to_C2_min']:g} |C2 - C2_min|"
    ]


def _score_lines(score: dict[str, Any] | None) -> list[str]:
    if score is None:
        return []
    if not score["matched"]:
        return ["score against the ground truth: no active point matched a ground-truth peak"]
    low, high = score["coverage_band"]
    return [
        f"score against the ground truth (same estimator, {score['matched']} active points, "
        f"{score['unmatched']} unmatched): sigma error RMS {score['sigma_rms_error']:.3g}, "
        f"max {score['sigma_max_error']:.3g}; C2 relative error RMS "
        f"{score['C2_rms_relative_error']:.3g}",
        f"  intervals hold the truth: sigma {score['sigma_coverage']:.1%}, C2 "
        f"{score['C2_coverage']:.1%} (nominal {score['nominal_coverage']:.1%}, binomial "
        f"3-sigma band {low:.1%}-{high:.1%})",
    ]


def format_report(result: dict[str, Any]) -> str:
    """The text view of ``BackboneReport.to_json()`` (with ``score`` if scored)."""
    lines = [
        f"method {result['method']}; release at t = {result['release_time']:.6f} s, "
        f"C2 at release {result['C2_at_release']:.5g} (G = {_number(result['G'])}); "
        f"C2_min {result['C2_min']:.5g}, C2_max {result['C2_max']:.5g}",
        _estimator_line(result),
        _noise_line(result),
        *_forced_motion_lines(result),
        "",
        f"{'t [s]':>10} {'C2 +- 1 sigma':>18} {'Omega':>9} {'sigma +- 1 sigma':>19} "
        f"{'sigma(66)':>10}  regime",
    ]
    inactive = [p for p in result["points"] if p["regime"] == "inactive"]
    shown_wide = 0
    for p in result["points"]:
        if p["regime"] != "inactive":
            wide = p.get("wide", False)
            shown_wide += wide
            lines.append(
                f"{p['t']:10.4f} {_interval(p['C2'], p.get('C2_sigma'), '8.4f')} "
                f"{p['Omega']:9.6f} {_interval(p['sigma'], p.get('sigma_sigma'), '9.4f')} "
                f"{_number(p['sigma_theory'], '10.4f'):>10}  {p['regime']}{' *' if wide else ''}"
            )
    if inactive:
        lines.append(
            f"({len(inactive)} inactive points from t = {inactive[0]['t']:.4f} s on, "
            "C2 < C2_min: not backbone, not listed; --json lists every point)"
        )
    if result.get("wide_count"):
        lines += _wide_line(result, shown_wide)
    counts = ", ".join(f"{k} {v}" for k, v in result["regime_counts"].items())
    lines += [
        "",
        f"regimes: {counts}",
        f"sigma - sigma(66) over the active points: median "
        f"{_number(result['sigma_residual_median'], '+.4g')}, max |.| "
        f"{_number(result['sigma_residual_max'], '.4g')} ({result['sigma_residual_count']} points)",
    ]
    for model, stats in result["envelope_residual"].items():
        lines.append(
            f"envelope vs {model}: relative residual median {_number(stats['median'], '+.3g')},"
            f" max |.| {_number(stats['max'], '.3g')}"
        )
    lines += [
        f"active phase ends at t = {_number(result['active_end_time'], '.4f')} s "
        f"(theory (97): {_number(result['active_end_time_theory'], '.4f')} s)",
        f"D_NES measured {_number(result['D_NES_measured'])}, theory (113) "
        f"{_number(result['D_NES_theory'])}; D_LO {_number(result['D_LO'])}",
    ]
    lines += _score_lines(result.get("score"))
    lines += [f"note: {note}" for note in result["notes"]]
    return "\n".join(lines)


def run_salvage(args: argparse.Namespace) -> int:
    from vines_ros.salvage import salvage_bag

    print(salvage_bag(args.broken, args.outdir).summary())
    return 0


def run_check(args: argparse.Namespace) -> int:
    from vines_ros.bagcheck import check_bag, check_json, format_check

    check = check_bag(args.bag)
    if args.json:
        json.dump(check_json(check), sys.stdout, indent=2)
        print()
    else:
        print(format_check(check))
    return 0 if check.good else 1
