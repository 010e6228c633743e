"""Figures of the studies: the weight study (Figs. 4 and 5) and the optimiser comparison.

Each function takes plain rows or arrays (what the experiments computed) and
writes one image; none of them reads a run folder or runs anything.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from biped.outputs import save_figure

from biped.errors import BipedError
from biped.criteria import weights_label

from biped.criteria import PAPER_CRITERIA as _CRITERIA  # Fig. 4 and 5 compare the paper's four
# The colours of biped.viz.plots, so every criterion looks the same in every figure.
_COLORS = {"F_l": "#1f77b4", "F_b": "#2ca02c", "F_e": "#d62728", "F_c": "#9467bd", "F_t": "black"}
_VERDICT_COLORS = {"walks": "#1a7f37", "stands": "#9a6700", "falls": "#b2182b"}


def _tex(key: str) -> str:
    return f"${key[0]}_{key[2]}$"


#: The titles of Figs. 4 and 5, after the paper's captions.
WEIGHT_FIGURE_TITLES = {
    "fig4": "Fig. 4: criteria with different weight priorities",
    "fig5": "Fig. 5: w_l = 3 and w = 2 for one other criterion",
}


def plot_weight_study(rows: Sequence[Mapping[str, Any]], path: str | Path, *, title: str = "", dpi: int = 130) -> Path:
    """Figs. 4 and 5: the best result's criteria and fitness, one group per W.

    The top panel has the four criteria F_l, F_b, F_e, F_c; the bottom one
    F_t under the run's own W (what it maximised) next to F_t under the
    paper's W = [3 2 1 1] (comparable across runs).  Under each group: what
    the best gait does (walks / stands / falls), its steps and distance.

    Args:
      rows: rows of :func:`biped.experiments.sweep.run_sweep` (or ``read_sweep``).
      path: the image to write (PNG, PDF, SVG... from the suffix).
      title: the figure title.
      dpi: resolution of raster formats.

    Returns:
      the path written.
    """
    if not rows:
        raise BipedError("a weight-study figure needs at least one result")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    n = len(rows)
    x = np.arange(n)
    fig = Figure(figsize=(max(6.5, 1.45 * n + 1.5), 6.2))
    FigureCanvasAgg(fig)
    ax1, ax2 = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [3, 2]})

    width = 0.8 / len(_CRITERIA)
    for j, key in enumerate(_CRITERIA):
        heights = [r[key] for r in rows]
        ax1.bar(x + (j - 1.5) * width, heights, width, label=_tex(key), color=_COLORS[key])
    ax1.axhline(0, c="black", lw=0.8)
    ax1.axhline(1, c="0.5", lw=0.6, ls=":")
    ax1.set_ylabel("criterion value")
    lo = min(0.0, min(r[k] for r in rows for k in _CRITERIA))
    hi = max(1.0, max(r[k] for r in rows for k in _CRITERIA))
    ax1.set_ylim(lo - 0.05 * (hi - lo), hi + 0.22 * (hi - lo))  # room for the legend above the bars
    ax1.legend(fontsize=8, ncol=4, loc="upper center")
    ax1.grid(axis="y", alpha=0.3)
    if title:
        ax1.set_title(title)

    width = 0.36
    own = ax2.bar(x - width / 2, [r["F_t"] for r in rows], width, color="black", label="$F_t$ with the run's own W")
    paper = ax2.bar(x + width / 2, [r["F_t_paper"] for r in rows], width, color="0.75", edgecolor="black",
                    hatch="//", label="$F_t$ with W = [3 2 1 1]")
    ax2.bar_label(own, fmt="%.2f", fontsize=7)
    ax2.bar_label(paper, fmt="%.2f", fontsize=7)
    ax2.axhline(0, c="black", lw=0.8)
    ax2.set_ylabel("fitness $F_t$")
    ax2.legend(fontsize=8, loc="upper center", ncol=2)
    ax2.grid(axis="y", alpha=0.3)
    top = max(0.0, max(max(r["F_t"], r["F_t_paper"]) for r in rows))
    bottom = min(0.0, min(min(r["F_t"], r["F_t_paper"]) for r in rows))
    span = top - bottom or 1.0
    ax2.set_ylim(bottom - 0.08 * span, top + 0.4 * span)

    pad = max(0.1, (3 - n) / 2)  # fewer than three groups keep the bars' width
    ax2.set_xlim(-0.5 - pad, n - 0.5 + pad)
    ax2.set_xticks(x, [f"W = {weights_label(r['weights'])}" for r in rows], fontsize=9)
    for k, r in enumerate(rows):
        ax2.annotate(
            f"{r['verdict']}\n{r['steps']} steps, {r['distance_m']:.2f} m",
            xy=(k, 0), xycoords=("data", "axes fraction"), xytext=(0, -26), textcoords="offset points",
            ha="center", va="top", fontsize=8, color=_VERDICT_COLORS.get(r["verdict"], "black"),
        )
    fig.tight_layout()
    save_figure(fig, path, dpi=dpi)
    return path


def comparison_curves(
    series: Sequence[tuple[str, Sequence[Sequence[float]], Sequence[int]]],
    max_evals: int,
    path: str | Path,
    *,
    title: str = "",
) -> Path:
    """Best-so-far F_t against evaluations: per optimiser the mean over its runs and a min-max band.

    Args:
      series: per optimiser ``(label, curves, walks)``: each run's best-so-far
        F_t after every evaluation, and the evaluation counts at which runs
        first walked (marked with a tick).  A run that stopped before the
        budget keeps its final best to the end.
      max_evals: the budget (the x axis).
      path: the image to write.
      title: the figure title.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    fig, ax = plt.subplots(figsize=(8, 5))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    n = max_evals
    x = np.arange(1, n + 1)
    for k, (label, curves, walks) in enumerate(series):
        if not curves:
            continue
        y = np.array([np.pad(c[:n], (0, n - min(len(c), n)), mode="edge") for c in curves])
        color = colors[k % len(colors)]
        ax.plot(x, y.mean(axis=0), color=color, lw=2, label=label, drawstyle="steps-post")
        if len(curves) > 1:
            ax.fill_between(x, y.min(axis=0), y.max(axis=0), color=color, alpha=0.15, lw=0, step="post")
        if walks:
            ax.plot(walks, [y.mean(axis=0)[w - 1] for w in walks], "|", color=color, ms=12, mew=2)
    ax.set_xlabel("evaluations (distinct simulations)")
    ax.set_ylabel("best-so-far fitness $F_t$")
    ax.set_xlim(1, n)
    ax.grid(alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="lower right", fontsize=8)
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
    plt.close(fig)
    return path
