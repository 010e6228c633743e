"""Fig. 3 of the paper, regenerated from the trace of :func:`biped.optimize.powell.minimize`.

(a) One line search of the paper's Powell on a 1-D function: the start bracket
    ``x0 < x1 < x2``, the expansion until ``f(x1)`` is below both neighbours,
    and the successive parabolas ``g(x) = a x^2 + b x + c`` whose vertices
    close the bracket.
(b) Powell's path on the contour of ``f(x, y) = x^2 + y^2 + (x - y)^2``,
    with the extrapolated point ``2 P_N - P_0`` and the line search along the
    net direction ``P_N - P_0`` that replaces the horizontal unit vector.

The paper says the replacement "has happened from 3rd iteration"; we read
that as the third line minimisation.  From the default start ``(2, 1)`` the
first Powell iteration searches along x, then y, and its replacement test
passes, so the third line search runs along ``P_N - P_0``, which takes the
place of the horizontal vector in the direction set (and, this function being
quadratic, reaches the minimum).  Other starts, such as ``(-2, 1.5)``, show two
zig-zag iterations first.

Drawing uses matplotlib's Agg canvas directly, so no GUI backend or global
pyplot state is involved.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable, Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from biped.outputs import save_figure

from biped.optimize import powell
from biped.optimize.result import Result


def fig3_function(v: np.ndarray) -> float:
    """The paper's Fig. 3-b function ``f(x, y) = x^2 + y^2 + (x - y)^2``; minimum 0 at (0, 0)."""
    x, y = float(v[0]), float(v[1])
    return x * x + y * y + (x - y) ** 2


def line_function(x: float) -> float:
    """The 1-D function of panel (a): ``sqrt(1/4 + (x - 1)^2)``, minimum 0.5 at x = 1.

    Quadratic near its minimum and linear far from it, so the successive
    parabolas differ visibly.
    """
    return float(np.sqrt(0.25 + (x - 1.0) ** 2))


def plot_fig3(
    path: str | Path,
    *,
    x0: Sequence[float] = (2.0, 1.0),
    line_x0: float = 2.5,
    line_fun: Callable[[float], float] = line_function,
    line_d: float = 0.2,
    parabolas: int = 3,
    dpi: int = 150,
) -> Path:
    """Writes the paper's Fig. 3 as an image (PNG, PDF, SVG... from the suffix).

    Args:
      path: the output file; its folder is created if needed.
      x0: the start point of panel (b), shape (2,).
      line_x0: the start point ``x1`` of the line search of panel (a).
      line_fun: the 1-D function of panel (a), ``f(x) -> float``.
      line_d: the paper's ``d`` for panel (a) (``dx = d * x1``).
      parabolas: how many successive parabolas panel (a) draws.
      dpi: resolution of raster formats.

    Returns:
      the path written.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)

    line_result = powell.minimize(lambda v: line_fun(float(v[0])), [line_x0], d=line_d, xtol=1e-3)
    search = next(r for r in line_result.trace if isinstance(r, powell.LineSearch))
    path_result = powell.minimize(fig3_function, x0)

    fig = Figure(figsize=(11.0, 4.8), layout="constrained")
    FigureCanvasAgg(fig)
    ax_a, ax_b = fig.subplots(1, 2)
    draw_line_search(ax_a, search, line_fun, parabolas=parabolas)
    ax_a.set_title("a) one-dimensional optimization by parabola assignment")
    draw_powell_path(ax_b, path_result, fig3_function)
    ax_b.set_title(r"b) Powell's directions on $f(x,y)=x^2+y^2+(x-y)^2$")
    save_figure(fig, path, dpi=dpi)
    return path


def draw_line_search(ax: Axes, search: powell.LineSearch, fun: Callable[[float], float], *, parabolas: int = 3) -> None:
    """Draws a 1-D line search: the function, its brackets and fitted parabolas.

    Args:
      ax: where to draw.
      search: a :class:`~biped.optimize.powell.LineSearch` of a 1-D run.
      fun: the 1-D function, ``fun(x) -> float``.
      parabolas: how many of the search's parabola steps to draw.
    """

    def x_of(t: float | np.ndarray) -> np.ndarray:
        return search.start[0] + np.asarray(t) * search.direction[0]

    every_t = [t for b in search.brackets for t in b.t]
    lo, hi = min(every_t), max(every_t)
    margin = 0.08 * (hi - lo)
    grid = np.linspace(lo - margin, hi + margin, 400)
    ax.plot(x_of(grid), [fun(x) for x in x_of(grid)], color="black", lw=1.8, label="f(x)")

    start = search.brackets[0]
    ax.plot(x_of(np.array(start.t)), start.f, "s", color="tab:gray", ms=7, mfc="none", label=r"start: $x_1 \mp dx$")
    expansions = [b for b in search.brackets if b.stage == "expand"]
    if expansions:
        ax.plot(x_of(np.array([b.t[0] if b.t[0] < start.t[0] else b.t[2] for b in expansions])),
                [b.f[0] if b.t[0] < start.t[0] else b.f[2] for b in expansions],
                "v", color="tab:gray", ms=7, label="expansion")
    colours = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown"]
    for k, step in enumerate(search.steps[:parabolas]):
        colour = colours[k % len(colours)]
        t0, _, t2 = step.bracket.t
        span = np.linspace(t0, t2, 200)
        a, b, c = step.coefficients
        ax.plot(x_of(span), a * span**2 + b * span + c, "--", color=colour, lw=1.2, label=f"parabola {k + 1}")
        ax.plot(x_of(np.array(step.bracket.t)), step.bracket.f, "o", color=colour, ms=6)
        ax.plot(x_of(step.trial), step.f_trial, "*", color=colour, ms=12)
        if k == 0:
            for name, t, f in zip(("x0", "x1", "x2"), step.bracket.t, step.bracket.f):
                ax.annotate(f"${name[0]}_{name[1]}$", (x_of(t), f), textcoords="offset points", xytext=(4, 6), color=colour)
    ax.plot(x_of(search.t_min), search.f_min, "P", color="black", ms=9, label=f"result x = {x_of(search.t_min):.4f}")

    # Below the curve, one row per bracket: "the bracketing range will be
    # reduced towards minimum".
    rows = [step.bracket for step in search.steps[:parabolas]]
    if len(search.steps) > parabolas:
        rows.append(search.steps[parabolas].bracket)
    f_lo = min(min(b.f) for b in search.brackets)
    f_hi = max(max(b.f) for b in search.brackets)
    gap = 0.07 * (f_hi - f_lo)
    for k, bracket in enumerate(rows):
        y = f_lo - (k + 1) * gap
        colour = colours[k % len(colours)] if k < parabolas else "black"
        ax.plot(x_of(np.array([bracket.t[0], bracket.t[2]])), [y, y], "-", color=colour, lw=1.0)
        ax.plot(x_of(np.array(bracket.t)), [y, y, y], "|", color=colour, ms=8, mew=1.5)
        ax.annotate(f"bracket {k + 1}", (x_of(bracket.t[0]), y), textcoords="offset points", xytext=(-4, -3),
                    ha="right", fontsize=7, color=colour)
    ax.set_xlabel("x")
    ax.set_ylabel("f(x)")
    ax.legend(fontsize=8, loc="upper left")


def draw_powell_path(ax: Axes, result: Result, fun: Callable[[np.ndarray], float]) -> None:
    """Draws a 2-D Powell run on the contour of ``fun``: line searches and replacements.

    Args:
      ax: where to draw.
      result: a :func:`~biped.optimize.powell.minimize` result in 2-D.
      fun: the objective, ``fun(v) -> float`` for ``v`` of shape (2,).
    """
    searches = [r for r in result.trace if isinstance(r, powell.LineSearch)]
    iterations = [r for r in result.trace if isinstance(r, powell.Iteration)]
    points = np.array([searches[0].start] + [s.x_min for s in searches])
    extrapolated = np.array([2 * it.pn - it.p0 for it in iterations if it.fe is not None]).reshape(-1, 2)
    everything = np.vstack([points, extrapolated])
    centre = everything.mean(axis=0)
    half = 0.6 * np.max(everything.max(axis=0) - everything.min(axis=0)) + 0.3
    xs = np.linspace(centre[0] - half, centre[0] + half, 200)
    ys = np.linspace(centre[1] - half, centre[1] + half, 200)
    grid = np.array([[fun(np.array([x, y])) for x in xs] for y in ys])
    ax.contour(xs, ys, grid, levels=np.geomspace(max(grid.min(), 1e-3), grid.max(), 14), colors="0.7", linewidths=0.8)

    for number, s in enumerate(searches, start=1):
        new = s.index == -1
        ax.annotate("", xy=s.x_min, xytext=s.start,
                    arrowprops=dict(arrowstyle="->", lw=2.0 if new else 1.4, color="tab:red" if new else "tab:blue"))
        if np.linalg.norm(s.x_min - s.start) > 0.05 * half:
            mid = 0.5 * (s.start + s.x_min)
            ax.annotate(str(number), mid, textcoords="offset points", xytext=(5, 5), fontsize=9,
                        color="tab:red" if new else "tab:blue")
    for it in iterations:
        if it.fe is None:
            continue
        pe = 2 * it.pn - it.p0
        ax.plot(*zip(it.pn, pe), ":", color="tab:orange", lw=1.2)
        ax.plot(*pe, "x", color="tab:orange", ms=8)
        ax.annotate(rf"$2P_N-P_0$ (it. {it.iteration})", pe, textcoords="offset points", xytext=(5, -12),
                    fontsize=8, color="tab:orange")
        if it.replaced is not None:
            ax.annotate(rf"$P_0$ (it. {it.iteration})", it.p0, textcoords="offset points", xytext=(5, 5), fontsize=8)
    ax.plot(*points[0], "ko", ms=6)
    ax.plot(*result.x, "k*", ms=12)

    replaced = next((it for it in iterations if it.replaced is not None), None)
    if replaced is not None:
        dropped = next(s.direction for s in searches if s.iteration == replaced.iteration and s.index == replaced.replaced)
        ax.plot([], [], color="tab:red", lw=2.0,
                label=f"along $P_N-P_0$, replacing ({dropped[0]:g}, {dropped[1]:g}) in iteration {replaced.iteration}")
    ax.plot([], [], color="tab:blue", lw=1.4, label="line search along a set direction")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_aspect("equal")
    ax.legend(fontsize=8, loc="lower right")
