"""One figure style for every plot of the project (theory, backbone extraction, studies).

Used by :mod:`vines_theory.plots`, :mod:`vines_decay_analyzer.backbone_plots`,
``vines backbone-steps --plot`` and the benchmark plots:

* :func:`styled` wraps a drawing function in the project's rcParams (:data:`STYLE`: mathtext
  labels, font sizes, grid);
* :data:`COLOURS` and :data:`LINESTYLES` give one colour per quantity and one line style per
  stability, the same in every figure;
* :data:`LABELS` / :func:`label` give axis labels with symbols and units in mathtext;
* :func:`legend_outside` puts the legend beside or below the axes, where it cannot cover data;
* :func:`fit_limits` / :func:`fit_log_limits` fit the axis ranges to the data with a margin;
* :func:`save_figure` writes ``path.<fmt>`` (png, pdf or svg) at a given dpi.

matplotlib is imported inside the functions only: the colours and labels are plain strings.
"""

from __future__ import annotations

import argparse
import functools
import math
from collections.abc import Callable, Iterable
from contextlib import AbstractContextManager
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, TypeVar, cast

if TYPE_CHECKING:
    import numpy as np

FORMATS = ("png", "pdf", "svg")
DEFAULT_FORMAT = "png"
DEFAULT_DPI = 120.0

STYLE: dict[str, Any] = {
    "mathtext.fontset": "dejavusans",
    "font.size": 10.0,
    "axes.titlesize": 10.0,
    "axes.labelsize": 10.0,
    "xtick.labelsize": 9.0,
    "ytick.labelsize": 9.0,
    "legend.fontsize": 8.0,
    "legend.framealpha": 0.9,
    "figure.titlesize": 11.0,
    "axes.grid": True,
    "axes.grid.which": "major",
    "grid.alpha": 0.3,
    "grid.linewidth": 0.6,
    "lines.linewidth": 1.3,
    "lines.markersize": 5.0,
    "axes.xmargin": 0.02,
    "axes.ymargin": 0.05,
}

# One colour per quantity, everywhere.
COLOURS: dict[str, str] = {
    "excitation": "#2ca02c",  # force / excitation e, G
    "q1": "#1f77b4",  # LO: q1, barycentre v, its squared envelope C̃
    "q2": "#d62728",  # NES: q2, relative displacement w
    "sim": "#9467bd",  # slow invariant manifold (41)
    "backbone_right": "#000000",  # theory backbone (66), right branch
    "backbone_left": "#8c564b",  # theory backbone (66), left branch
    "measured": "#ff7f0e",  # backbone points measured from a free decay (active)
    "pll": "#17becf",  # stepped-PLL (phase-resonance) points
    "irregular": "#bcbd22",
    "inactive": "#7f7f7f",
    "threshold_min": "#555555",  # activation threshold C̃_min (48), B_min
    "threshold_max": "#e377c2",  # upper stability border C̃_max (56)
    "release": "#000000",
    "model_exponential": "#393b79",  # (101)
    "model_linear": "#7b4173",  # (103)
    "model_numerical": "#637939",  # (97)
    "phase_a": "#2ca02c",  # shaded active phase
    "marker": "#d62728",  # an operating point, the rig
}
# Stability of a branch: the line style, everywhere.
LINESTYLES: dict[str, str] = {"stable": "-", "unstable": "--", "threshold": ":"}

# Axis labels: name, symbol and unit (mathtext).
LABELS: dict[str, str] = {
    "t": r"time $t$ [s]",
    "t_release": r"time since release $t - t_\mathrm{rel}$ [s]",
    "q1": r"LO displacement $q_1$ [m]",
    "q2": r"NES displacement $q_2$ [m]",
    "vw": r"normalized displacements $v$, $w$ [-]",
    "B": r"NES amplitude $B$ [-]",
    "C2": r"squared LO amplitude $\tilde{C} = C^2$ [-]",
    "C2_fundamental": r"$\tilde{C}$ of the fundamental of $v$ [-]",
    "C2_envelope": r"squared envelope $\hat{C}^2$, $\tilde{C}$ [-]",
    "sigma": r"detuning $\sigma = (\Omega - 1)/\varepsilon$ [-]",
    "sigma_R": r"detuning $\sigma_R$  ($\Omega_R = 1 + \varepsilon\,\sigma_R$) [-]",
    "Omega": r"frequency $\Omega = \omega/\omega_0$ [-]",
    "G": r"forcing level $G = E/(\varepsilon b)$ [-]",
    "R": r"restitution parameter $R = (1-r)/(1+r)$ [-]",
    "xi": r"operating range $\xi = q_{1,\max}/q_{1,\min}$ [-]",
}

F = TypeVar("F", bound=Callable[..., Any])


def label(key: str) -> str:
    """The axis label of a quantity (see :data:`LABELS`)."""
    return LABELS[key]


def style() -> AbstractContextManager:
    """rcParams context of the project's style (:data:`STYLE`)."""
    import matplotlib

    return matplotlib.rc_context(cast(Any, STYLE))


def styled(draw: F) -> F:
    """Decorator: run a figure-drawing function inside :func:`style`."""

    @functools.wraps(draw)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        with style():
            return draw(*args, **kwargs)

    return wrapper  # type: ignore[return-value]


def new_figure(figsize: tuple[float, float], nrows: int = 1, ncols: int = 1, **kwargs: Any):
    """A constrained-layout :class:`~matplotlib.figure.Figure` (no pyplot) and its axes."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=True, **kwargs)
    return fig, axes


def legend_outside(
    ax, side: Literal["right", "below"] = "right", ncols: int | None = None, **kwargs: Any
):
    """Legend of ``ax`` beside (right) or below the axes, so it never covers data.

    Constrained layout makes room for it. Returns the legend (None without labelled artists).
    """
    handles, labels = ax.get_legend_handles_labels()
    if not handles:
        return None
    if side == "right":
        placement: dict[str, Any] = {"loc": "upper left", "bbox_to_anchor": (1.01, 1.0)}
        ncols = ncols or 1
    else:
        placement = {"loc": "upper center", "bbox_to_anchor": (0.5, -0.14)}
        ncols = ncols or min(3, len(handles))
    return ax.legend(handles, labels, ncols=ncols, borderaxespad=0.0, **placement, **kwargs)


def figure_legend_below(fig, axes: Iterable, ncols: int | None = None, **kwargs: Any):
    """One legend for all ``axes`` (labels deduplicated) below them, outside every axes."""
    seen: dict[str, Any] = {}
    for ax in axes:
        for handle, text in zip(*ax.get_legend_handles_labels(), strict=True):
            seen.setdefault(text, handle)
    if not seen:
        return None
    ncols = ncols or min(4, len(seen))
    return fig.legend(
        list(seen.values()), list(seen), loc="outside lower center", ncols=ncols, **kwargs
    )


def _finite(values: Iterable[Any]) -> np.ndarray:
    import numpy as np  # not at the top: the CLI's parsers import this module for its options

    parts = [np.ravel(np.asarray(v, dtype=float)) for v in values]
    data = np.concatenate(parts) if parts else np.empty(0)
    return data[np.isfinite(data)]


def threshold_line(ax, which: Literal["min", "max"], value: float, label: str | None = None):
    """A horizontal threshold at ``value``: C̃_min (activation, 48) or C̃_max (stability
    border, 56), in their colour and the threshold line style."""
    return ax.axhline(
        value,
        color=COLOURS[f"threshold_{which}"],
        ls=LINESTYLES["threshold"],
        lw=1.0,
        label=label,
    )


def fit_limits(
    ax, axis: Literal["x", "y"], *values: Any, margin: float = 0.05, include_zero: bool = False
) -> tuple[float, float] | None:
    """Linear limits of ``axis`` fitted to ``values`` with a relative margin on each side."""
    data = _finite(values)
    if data.size == 0:
        return None
    lo, hi = float(data.min()), float(data.max())
    if include_zero:
        lo, hi = min(lo, 0.0), max(hi, 0.0)
    span = hi - lo or max(abs(hi), 1.0)
    low = lo - margin * span if not (include_zero and lo == 0.0) else 0.0
    high = hi + margin * span if not (include_zero and hi == 0.0) else 0.0
    (ax.set_xlim if axis == "x" else ax.set_ylim)(low, high)
    return low, high


def fit_log_limits(
    ax, axis: Literal["x", "y"], *values: Any, factor: float = 1.5
) -> tuple[float, float] | None:
    """Log limits of ``axis`` fitted to the positive finite ``values``, a factor beyond each end."""
    data = _finite(values)
    data = data[data > 0.0]
    if data.size == 0:
        return None
    lo, hi = float(data.min()) / factor, float(data.max()) * factor
    (ax.set_xlim if axis == "x" else ax.set_ylim)(lo, hi)
    return lo, hi


def save_figure(
    fig, path_without_suffix: str | Path, fmt: str = DEFAULT_FORMAT, dpi: float = DEFAULT_DPI
) -> Path:
    """Write ``fig`` to ``path_without_suffix.<fmt>`` (png, pdf or svg) and return the path."""
    if fmt not in FORMATS:
        raise ValueError(f"figure format {fmt!r}: expected one of {', '.join(FORMATS)}")
    if not (math.isfinite(dpi) and dpi > 0.0):
        raise ValueError(f"dpi {dpi!r}: expected a positive number")
    base = Path(path_without_suffix)
    path = base.with_name(f"{base.name}.{fmt}")
    path.parent.mkdir(parents=True, exist_ok=True)
    metadata = {"svg": {"Date": None}, "pdf": {"CreationDate": None}}.get(fmt)
    fig.savefig(path, format=fmt, dpi=dpi, metadata=metadata)
    return path


def _dpi(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and 10.0 <= value <= 2400.0):
        raise argparse.ArgumentTypeError(f"{text!r}: expected a number in [10, 2400]")
    return value


def add_figure_arguments(parser: argparse.ArgumentParser, dpi: float = DEFAULT_DPI) -> None:
    """``--format png|pdf|svg`` and ``--dpi`` for a command that writes figures with --plot."""
    parser.add_argument(
        "--format",
        dest="figure_format",
        choices=FORMATS,
        default=DEFAULT_FORMAT,
        help="file format of the --plot figures (default: %(default)s)",
    )
    parser.add_argument(
        "--dpi",
        type=_dpi,
        default=dpi,
        metavar="DPI",
        help="resolution of the --plot figures in dots per inch (default: %(default)g)",
    )
