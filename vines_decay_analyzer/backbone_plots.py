"""The paper's views of a free-decay analysis as PNG files (Figs. 9, 10, 12, 15, 16).

:func:`write_plots` draws from a :class:`~vines_decay_analyzer.report.BackboneReport` and the
:class:`~vines_decay_analyzer.extraction.DecayData` it came from. matplotlib is imported here
only (Agg backend), so importing the extraction core stays light.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

import vines_theory as theory
from vines_decay_analyzer.extraction import DecayData
from vines_decay_analyzer.regimes import flight_speed
from vines_decay_analyzer.report import BackboneReport

PLOT_FILES = {
    "fig09": "fig09_time_series.png",
    "fig10": "fig10_sim_projection.png",
    "fig12": "fig12_backbone.png",
    "fig15": "fig15_squared_envelope.png",
    "fig16": "fig16_envelope_models.png",
}
REGIME_STYLE = {
    "active": {"marker": "o", "color": "black", "label": "active (2 impacts/period on the SIM)"},
    "irregular": {"marker": "x", "color": "tab:orange", "label": "irregular"},
    "inactive": {"marker": ".", "color": "tab:gray", "label": "inactive (C̃ < C̃_min)"},
}
AROUND_RELEASE_PERIODS = 12.0


def write_plots(report: BackboneReport, data: DecayData, out_dir: str | Path) -> list[Path]:
    """Write the five figures into ``out_dir`` (created if needed); returns their paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for key, draw in (
        ("fig09", _time_series),
        ("fig10", _sim_projection),
        ("fig12", _backbone),
        ("fig15", _squared_envelope),
        ("fig16", _envelope_models),
    ):
        fig = draw(plt, report, data)
        path = out / PLOT_FILES[key]
        fig.savefig(path, dpi=120)
        plt.close(fig)
        paths.append(path)
    return paths


def _normalized(data: DecayData):
    v, w, v_prime, _ = data.rig.to_normalized_state(data.q1, data.q1_dot, data.q2, data.q2_dot)
    return v, w, v_prime


def _points(report: BackboneReport, regime: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    chosen = [p for p in report.points if p.regime == regime]
    return (
        np.array([p.t for p in chosen]),
        np.array([p.C2 for p in chosen]),
        np.array([p.sigma for p in chosen]),
    )


def _time_series(plt, report: BackboneReport, data: DecayData):
    """Fig. 9: v and w over the whole record and around the release."""
    v, w, _ = _normalized(data)
    period = 2.0 * math.pi / data.rig.omega0
    near = np.abs(data.t - report.release_time) <= AROUND_RELEASE_PERIODS * period
    fig, axes = plt.subplots(2, 1, figsize=(9, 6.5), constrained_layout=True)
    for ax, mask, title in (
        (axes[0], slice(None), "whole record"),
        (axes[1], near, f"± {AROUND_RELEASE_PERIODS:g} periods around the release"),
    ):
        ax.plot(data.t[mask], w[mask], color="tab:red", lw=0.8, label="w (NES, relative)")
        ax.plot(data.t[mask], v[mask], color="tab:blue", lw=0.8, label="v (barycentre)")
        ax.axvline(report.release_time, color="black", ls="--", lw=1.0, label="release")
        ax.axhline(1.0, color="gray", ls=":", lw=0.8)
        ax.axhline(-1.0, color="gray", ls=":", lw=0.8, label="cavity walls |w| = 1")
        ax.set_xlabel("t [s]")
        ax.set_ylabel("v, w [-]")
        ax.set_title(title)
        ax.legend(loc="upper right", fontsize=8)
    G = "" if report.G is None else f", G = {report.G:g}"
    fig.suptitle(f"Fig. 9 view: response before and after the release{G}")
    return fig


def _sim_projection(plt, report: BackboneReport, data: DecayData):
    """Fig. 10: the decay in the (B, C̃) plane against the SIM (41)."""
    R = report.R
    _, _, v_prime = _normalized(data)
    imp = data.impacts
    late = imp.t >= report.release_time
    fig, ax = plt.subplots(figsize=(7.5, 5.5), constrained_layout=True)
    B_max = max(2.0, theory.B_STAR * 1.2)
    B_curve = np.linspace(0.0, B_max, 400)
    ax.plot(B_curve, theory.sim_C2(B_curve, R), color="tab:blue", label="SIM (41)")
    peak_t = np.array([p.t for p in report.points])
    peak_C2 = np.array([p.C2 for p in report.points])
    peak_Omega = np.array([p.Omega for p in report.points])
    if np.any(late) and peak_t.size:
        t_imp = imp.t[late]
        speed = flight_speed(data.rig, t_imp, imp.rel_vel_after[late], data.t, v_prime)
        B = speed / np.interp(t_imp, peak_t, peak_Omega)
        C2 = np.interp(t_imp, peak_t, peak_C2)
        ax.plot(B, C2, color="black", lw=0.8, marker=".", ms=3, label="decay: B at impacts")
        ax.plot(B[:1], C2[:1], "x", color="black", ms=10, mew=2, label="first impact after release")
    b_min, c2_min, c2_max = theory.B_min(R), theory.C2_min(R), theory.C2_max(R)
    ax.axhline(c2_min, color="tab:red", ls="--", lw=1.0, label=f"C̃_min = {c2_min:.4f}")
    ax.axhline(c2_max, color="tab:green", ls="--", lw=1.0, label=f"C̃_max = {c2_max:.4f}")
    ax.axvline(b_min, color="gray", ls=":", lw=1.0, label=f"B_min = {b_min:.3f}")
    ax.set_xlim(0.0, B_max)
    ax.set_ylim(0.0, 1.2 * max(c2_max, report.C2_at_release))
    ax.set_xlabel("NES amplitude B [-]")
    ax.set_ylabel("squared amplitude C̃ = C² [-]")
    ax.set_title(f"Fig. 10 view: free decay projected on the SIM (R = {R:.4f})")
    ax.legend(fontsize=8)
    return fig


def _backbone(plt, report: BackboneReport, data: DecayData):
    """Fig. 12: extracted (σ̂, C̃) points by regime and the backbone (66), both branches."""
    R = report.R
    c2_min, c2_max = float(theory.C2_min(R)), float(theory.C2_max(R))
    fig, ax = plt.subplots(figsize=(7.5, 5.5), constrained_layout=True)
    reference = [] if report.reference is None else report.reference.points
    top = 1.15 * max(
        [c2_max, report.C2_at_release]
        + [p.C2 for p in report.active_points]
        + [c for c, _ in reference]
    )
    C2_curve = np.linspace(c2_min, top, 600)
    right = np.asarray(theory.backbone_sigma(C2_curve, R, "right"))
    left = np.asarray(theory.backbone_sigma(C2_curve, R, "left"))
    stable = C2_curve <= c2_max
    ax.plot(right[stable], C2_curve[stable], color="tab:blue", label="(66) right branch, stable")
    ax.plot(
        right[~stable],
        C2_curve[~stable],
        color="tab:blue",
        ls=":",
        label="(66) right, unstable > C̃_max",
    )
    ax.plot(left, C2_curve, color="tab:red", ls="--", label="(66) left branch (unstable)")
    for regime, style in REGIME_STYLE.items():
        _, C2, sigma = _points(report, regime)
        visible = C2 >= 0.5 * c2_min
        ax.plot(sigma[visible], C2[visible], ls="none", ms=5, mfc="none", **style)
    if report.points:
        first = report.points[0]
        ax.plot(
            first.sigma, first.C2, "*", color="tab:green", ms=14, label="first point after release"
        )
    if reference:
        ref = np.array(reference)
        ax.plot(
            ref[:, 1], ref[:, 0], "s", color="tab:purple", mfc="none", label="stepped-PLL reference"
        )
    ax.axhline(c2_min, color="gray", ls=":", lw=1.0, label=f"C̃_min = {c2_min:.4f}")
    ax.plot([], [], " ", label=_residual_label(report))
    active_sigma = [p.sigma for p in report.active_points]
    lo = min([float(np.nanmin(right)), *active_sigma]) - 0.3
    hi = max([float(np.nanmax(right)), *active_sigma]) + 0.3
    ax.set_xlim(lo, hi)
    ax.set_ylim(0.0, top)
    ax.set_xlabel("detuning σ = (Ω - 1)/ε [-]")
    ax.set_ylabel("squared amplitude C̃ = C² [-]")
    ax.set_title(f"Fig. 12 view: backbone from the free decay ({report.method})")
    ax.legend(fontsize=8, loc="upper left")
    return fig


def _residual_label(report: BackboneReport) -> str:
    s = report.sigma_residual
    if s.count == 0:
        return "no active points"
    return f"σ̂ - σ(66): median {s.median:+.3f}, max |.| {s.max:.3f} ({s.count} pts)"


def _squared_envelope(plt, report: BackboneReport, data: DecayData):
    """Fig. 15: squared envelope of v after the release, phases A (active) and B."""
    v, _, v_prime = _normalized(data)
    after = data.t >= report.release_time
    t = data.t[after] - report.release_time
    fig, ax = plt.subplots(figsize=(8, 5), constrained_layout=True)
    ax.plot(
        t, v[after] ** 2 + v_prime[after] ** 2, color="tab:blue", lw=0.6, label="Ĉ² = v² + v'² (93)"
    )
    for regime, style in REGIME_STYLE.items():
        pt, C2, _ = _points(report, regime)
        ax.plot(pt - report.release_time, C2, ls="none", ms=4, mfc="none", **style)
    c2_min = float(theory.C2_min(report.R))
    ax.axhline(c2_min, color="tab:red", ls="--", lw=1.0, label=f"C̃_min = {c2_min:.4f}")
    if report.active_end_time is not None:
        end = report.active_end_time - report.release_time
        ax.axvspan(
            0.0, end, color="tab:green", alpha=0.08, label="phase A (to the last active point)"
        )
    ax.set_yscale("log")
    ax.set_ylim(max(1e-5, 1e-3 * c2_min), 2.0 * max(report.C2_at_release, c2_min))
    ax.set_xlabel("time since release t - t_release [s]")
    ax.set_ylabel("squared envelope C̃ [-]")
    ax.set_title("Fig. 15 view: squared envelope of the barycentre displacement")
    ax.legend(fontsize=8)
    return fig


def _envelope_models(plt, report: BackboneReport, data: DecayData):
    """Fig. 16: measured C̃ at the peaks against (101), (103) and the numerical (97)."""
    R, lam, eps, omega0 = report.R, report.lam, report.epsilon, data.rig.omega0
    c2_min = float(theory.C2_min(R))
    fig, ax = plt.subplots(figsize=(8, 5), constrained_layout=True)
    pt, C2, _ = _points(report, "active")
    ax.plot(
        pt - report.release_time,
        C2,
        "o",
        color="black",
        mfc="none",
        ms=5,
        label="Ĉ² at the envelope peaks (active)",
    )
    if report.C2_at_release >= c2_min:
        end = theory.active_phase_end(report.C2_at_release, R, lam)  # inf for R = 0
        record_end = eps * omega0 * (data.t[-1] - report.release_time)
        tau1 = np.linspace(0.0, 1.1 * end if math.isfinite(end) else record_end, 400)
        t = tau1 / (eps * omega0)
        C0 = report.C2_at_release
        ax.plot(
            t,
            theory.decay_exponential(tau1, C0, R, lam),
            color="tab:blue",
            label="C̃_app exponential (101)",
        )
        ax.plot(
            t,
            theory.decay_linear(tau1, C0, R, lam),
            color="tab:orange",
            ls="--",
            label="C̃_app linear (103, corrected)",
        )
        ax.plot(
            t,
            theory.decay_numerical(tau1, C0, R, lam),
            color="tab:green",
            ls="-.",
            label="C̃_num (97)",
        )
        ax.set_xlim(0.0, t[-1])
    ax.axhline(c2_min, color="tab:red", ls=":", lw=1.0, label=f"C̃_min = {c2_min:.4f}")
    ax.set_ylim(0.0, 1.1 * max(report.C2_at_release, c2_min))
    ax.set_xlabel("time since release t - t_release [s]")
    ax.set_ylabel("squared envelope C̃ [-]")
    kappa = report.nes_damping_scale
    note = "" if kappa is None else f"; D_NES measured/theory = {kappa:.3f}"
    ax.set_title(f"Fig. 16 view: envelope models vs the decay{note}")
    ax.legend(fontsize=8)
    return fig
