"""PNG figures of the closed-form theory for ``vines theory --plot DIR`` (matplotlib, no pyplot).

sim.png (Fig. 4), backbone.png (Fig. 5), equilibria_map.png (Fig. 7) and xi.png (116).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.colors import ListedColormap
from matplotlib.figure import Figure
from matplotlib.ticker import ScalarFormatter

from vines_msgs_py.params import RigParameters
from vines_theory import closed_form as theory

RESTITUTIONS = (0.2, 0.4, 0.65, 0.8, 0.95)
EQUILIBRIA_COLOURS = ListedColormap(["#d9d9d9", "#9ecae1", "#3182bd"])  # 0, 1, 2 equilibria
# as in Figs. 5, 11-14
BRANCH_COLOURS: dict[theory.Branch, str] = {"right": "tab:blue", "left": "tab:red"}


def _restitutions(rig: RigParameters) -> list[float]:
    return sorted({*RESTITUTIONS, rig.r} - {0.0, 1.0})


def plot_sim(rig: RigParameters) -> Figure:
    """The SIM C̃(B) of (41) for several r, activation thresholds and C̃_max marked (Fig. 4)."""
    fig = Figure(figsize=(7, 5), layout="constrained")
    ax = fig.add_subplot()
    B = np.linspace(0.0, 1.4, 600)
    for i, r in enumerate(_restitutions(rig)):
        R = float(theory.R_from_r(r))
        colour = f"C{i}"
        width = 2.5 if r == rig.r else 1.2
        ax.plot(B, theory.sim_C2(B, R), color=colour, lw=width, label=f"r = {r:g} (R = {R:.3f})")
        ax.plot(theory.B_min(R), theory.C2_min(R), "o", color=colour)
        ax.plot(theory.B_STAR, theory.C2_max(R), "x", color=colour, ms=8)
    ax.plot([], [], "ko", label="activation threshold (B_min, C̃_min) (48)")
    ax.plot([], [], "kx", label="upper stability border (B*, C̃_max) (56)")
    ax.set(xlabel="NES amplitude B", ylabel="squared LO amplitude C̃ = C²", ylim=(0.0, 1.2))
    ax.set_title("Slow invariant manifold C̃ = R²B² + (1 - πB/2)², Eq. (41) (Fig. 4)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return fig


def _rig_backbone(ax, R: float) -> None:
    """Both branches of (66); solid inside the stable range (56), dashed outside; borders dotted."""
    c2_min, c2_max = float(theory.C2_min(R)), float(theory.C2_max(R))
    C2 = np.linspace(c2_min, 1.2, 800)
    for branch, colour in BRANCH_COLOURS.items():
        sigma = np.asarray(theory.backbone_sigma(C2, R, branch))
        stable = np.asarray(theory.in_stable_range(C2, R, branch))
        ax.plot(sigma, np.where(stable, C2, np.nan), color=colour, lw=2, label=f"{branch} branch")
        ax.plot(sigma, np.where(stable, np.nan, C2), "--", color=colour, lw=2)
    ax.axhline(c2_min, color="k", ls=":", lw=1, label="activation threshold C̃_min (48)")
    ax.axhline(c2_max, color="grey", ls=":", lw=1, label="upper stability border C̃_max (56)")


def plot_backbone(rig: RigParameters, G: float | None = None) -> Figure:
    """Backbone σ_R(C̃) of (66) on both branches for the rig and for several r (Fig. 5)."""
    fig = Figure(figsize=(11, 5), layout="constrained")
    ax, ax_all = fig.subplots(1, 2)
    _rig_backbone(ax, rig.R)
    if G is not None:
        for branch, colour in BRANCH_COLOURS.items():
            C2 = float(theory.resonance_amplitude(G, rig.R, rig.lam, branch))
            if np.isfinite(C2):
                sigma = float(theory.backbone_sigma(C2, rig.R, branch))
                ax.plot(sigma, C2, "o", color=colour, mec="k", ms=8)
        ax.plot([], [], "ko", label=f"resonance at G = {G:g} (64)")
    ax.plot([], [], "k--", label="outside the stable range (56)")
    ax.set_title(f"Backbone (66), r = {rig.r:g}: right branch blue, left branch red")
    ax.legend(fontsize=8)
    styles: tuple[tuple[theory.Branch, str], ...] = (("right", "-"), ("left", "--"))
    for i, r in enumerate(_restitutions(rig)):
        R = float(theory.R_from_r(r))
        C2_curve = np.linspace(float(theory.C2_min(R)), 1.2, 600)
        for branch, style in styles:
            sigma_curve = theory.backbone_sigma(C2_curve, R, branch)
            ax_all.plot(
                sigma_curve,
                C2_curve,
                style,
                color=f"C{i}",
                label=f"r = {r:g}" if branch == "right" else None,
            )
    ax_all.set_title("Backbones for several r (solid: right branch, dashed: left)")
    ax_all.legend(fontsize=8)
    for a in (ax, ax_all):
        a.set(xlabel="detuning σ_R   (Ω_R = 1 + ε σ_R)", ylabel="squared amplitude C̃_ss,R")
        a.set_ylim(0.0, 1.2)
        a.grid(alpha=0.3)
    return fig


def plot_equilibria_map(
    rig: RigParameters, G: float | None = None, sigma: float | None = None
) -> Figure:
    """Number of steady states on the SIM in the (σ, G) plane, roots of (54)-(55) (Fig. 7)."""
    fig = Figure(figsize=(7, 5), layout="constrained")
    ax = fig.add_subplot()
    sig = np.linspace(-4.0, 2.0, 361)
    g = np.linspace(0.0, 4.0, 321)
    S, GG = np.meshgrid(sig, g)
    count = theory.equilibrium_count(rig.R, rig.lam, GG, S)
    mesh = ax.pcolormesh(S, GG, count, cmap=EQUILIBRIA_COLOURS, vmin=-0.5, vmax=2.5, shading="auto")
    bar = fig.colorbar(mesh, ax=ax, ticks=[0, 1, 2])
    bar.set_label("number of equilibria")
    ax.plot(sig, theory.G_min(rig.R, rig.lam, sig), "k-", lw=1.5, label="G_min(σ)")
    if G is not None and sigma is not None:
        ax.plot(sigma, G, "r*", ms=14, label=f"(σ, G) = ({sigma:g}, {G:g})")
    ax.set(xlabel="detuning σ   (Ω = 1 + ε σ)", ylabel="forcing level G = E/(ε b)")
    ax.set_title(f"Equilibria of (49) from (54)-(55), r = {rig.r:g}, λ = {rig.lam:.4g} (Fig. 7)")
    ax.legend(loc="upper left", fontsize=8)
    return fig


def plot_xi(rig: RigParameters) -> Figure:
    """Width of the stability range ξ(R) of (116), its minimum ξ_min and the rig's R."""
    fig = Figure(figsize=(7, 5), layout="constrained")
    ax = fig.add_subplot()
    R = np.linspace(0.02, 1.0, 500)
    ax.semilogy(R, theory.xi(R), label="ξ(R) = sqrt(C̃_max/C̃_min) (116)")
    ax.axhline(
        theory.XI_MIN, color="k", ls=":", label=f"ξ_min = (π²+4)/(π²-4) = {theory.XI_MIN:.4f}"
    )
    if rig.R > 0.0:
        ax.plot(rig.R, theory.xi(rig.R), "ro", label=f"rig: r = {rig.r:g}, R = {rig.R:.4f}")
    ax.yaxis.set_major_formatter(ScalarFormatter())
    ax.yaxis.set_minor_formatter(ScalarFormatter())
    ax.set(xlabel="restitution parameter R = (1-r)/(1+r)", ylabel="ξ = q1,max / q1,min")
    ax.set_title("Operating range of the NES, Eq. (116)")
    ax.legend()
    ax.grid(alpha=0.3, which="both")
    return fig


def write_plots(
    rig: RigParameters, directory: str | Path, G: float | None = None, sigma: float | None = None
) -> list[Path]:
    """Write the four PNGs into ``directory`` (created if needed); returns their paths."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    figures = {
        "sim.png": plot_sim(rig),
        "backbone.png": plot_backbone(rig, G),
        "equilibria_map.png": plot_equilibria_map(rig, G, sigma),
        "xi.png": plot_xi(rig),
    }
    paths = []
    for name, fig in figures.items():
        path = directory / name
        fig.savefig(path, dpi=120)
        paths.append(path)
    return paths
