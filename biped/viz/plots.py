"""Plots of learning runs: learning curves and criteria (matplotlib, Agg backend)."""

from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from biped.outputs import save_figure  # noqa: E402

from biped.criteria import PAPER_CRITERIA as CRITERIA  # noqa: E402  (the paper's four: F_l .. F_c)
_COLORS = {"F_l": "#1f77b4", "F_b": "#2ca02c", "F_e": "#d62728", "F_c": "#9467bd", "F_t": "black"}


def running_best(values: Sequence[float]) -> np.ndarray:
    """best[k] = max(values[:k+1]), shape (len(values),)."""
    return np.maximum.accumulate(np.asarray(values, dtype=float)) if len(values) else np.zeros(0)


def learning_curve(rows: Sequence[Mapping], path: str | Path, *, title: str = "",
                   weights: Mapping[str, float] | None = None) -> Path:  # fmt: skip
    """Plots F_t of every evaluation, the running best, and the best's criteria.

    Args:
      rows: journal rows in evaluation order (``{"fitness": {...}, "summary": {...}}``).
      path: the PNG to write.
      title: the figure title.
      weights: ``{criterion: weight}`` of the criteria that carry weight in the
        run (:func:`biped.criteria.weighted`): those are plotted, their weights
        in the legend; None plots F_l .. F_c.
    """
    from matplotlib.ticker import MaxNLocator

    path = Path(path)
    f_t = np.array([r["fitness"]["F_t"] for r in rows], dtype=float)
    n = np.arange(1, f_t.size + 1)
    best_idx = np.zeros(f_t.size, dtype=int)
    for k in range(1, f_t.size):
        best_idx[k] = k if f_t[k] > f_t[best_idx[k - 1]] else best_idx[k - 1]
    walked = np.array([not r["summary"]["fell"] for r in rows], dtype=bool)

    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True, gridspec_kw={"height_ratios": [3, 2]})
    ax1.scatter(n[~walked], f_t[~walked], s=6, c="0.65", label="evaluation (fell)")
    ax1.scatter(n[walked], f_t[walked], s=6, c="#2ca02c", alpha=0.6, label="evaluation (walked the whole episode)")
    ax1.plot(n, f_t[best_idx], c="black", lw=2, label="best so far")
    ax1.set_ylabel("fitness $F_t$")
    lo = np.percentile(f_t, 2) if f_t.size else 0
    ax1.set_ylim(bottom=min(lo, f_t[0]) - 0.2 if f_t.size else None)
    ax1.legend(loc="lower right", fontsize=8)
    ax1.grid(alpha=0.3)
    if title:
        ax1.set_title(title)
    shown = dict(weights) if weights is not None else {c: None for c in CRITERIA}
    spare = iter(plt.rcParams["axes.prop_cycle"].by_key()["color"][4:])
    for c, w in shown.items():
        values = np.array([rows[i]["fitness"].get(c, np.nan) for i in best_idx], dtype=float)
        symbol = f"${c[0]}_{c[2:]}$" if len(c) == 3 else f"${c[0]}_{{{c[2:]}}}$"  # F_l, F_{cot}
        label = symbol + (f" (w {w:g})" if w is not None else "") + " of the best"
        ax2.plot(n, values, c=_COLORS.get(c) or next(spare, "0.3"), label=label)
    steps = np.array([rows[i]["summary"]["steps"] for i in best_idx])
    ax2.set_xlabel("evaluations (simulations)")
    ax2.set_ylabel("criteria")
    ax2.grid(alpha=0.3)
    ax3 = ax2.twinx()
    ax3.step(n, steps, where="post", c="0.4", ls="--", lw=1, label="steps of the best")
    ax3.set_ylabel("steps")
    ax3.yaxis.set_major_locator(MaxNLocator(integer=True))  # steps are whole
    ax2.xaxis.set_major_locator(MaxNLocator(integer=True))  # so are evaluations
    handles = ax2.get_legend_handles_labels()[0] + ax3.get_legend_handles_labels()[0]
    ax2.legend(handles, [h.get_label() for h in handles], loc="lower right", fontsize=8, ncol=3)
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
    plt.close(fig)
    return path


def criteria_bars(
    labels: Sequence[str], values: Sequence[Mapping[str, float]], path: str | Path, *, title: str = ""
) -> Path:
    """Grouped bars of F_l, F_b, F_e, F_c and F_t, one group per label (Figs. 4 and 5)."""
    path = Path(path)
    keys = CRITERIA + ("F_t",)
    x = np.arange(len(labels))
    width = 0.8 / len(keys)
    fig, ax = plt.subplots(figsize=(max(6, 1.6 * len(labels)), 4))
    for j, key in enumerate(keys):
        heights = [v[key] for v in values]
        bars = ax.bar(x + (j - 2) * width, heights, width, label=f"${key[0]}_{key[2]}$", color=_COLORS[key])
        if key == "F_t":
            ax.bar_label(bars, fmt="%.2f", fontsize=7)
    ax.set_xticks(x, labels)
    ax.axhline(0, c="black", lw=0.8)
    ax.set_ylabel("criterion value")
    ax.legend(fontsize=8, ncol=5, loc="upper left")
    ax.grid(axis="y", alpha=0.3)
    if title:
        ax.set_title(title)
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
    plt.close(fig)
    return path
