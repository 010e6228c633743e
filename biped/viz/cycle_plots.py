"""Figures of the walking cycle and its robustness (matplotlib, Agg backend).

Every function takes plain arrays and writes one PNG, so the figures can be
redrawn from ``analysis.json`` / ``robustness.json`` and a saved trajectory:

* :func:`phase_portraits`: hip and knee angle against angular speed, both legs;
* :func:`convergence_plot`: the Poincaré map's distance to the fixed point per
  step (log scale, with the tolerance) and the Floquet multipliers in the
  complex plane with the unit circle;
* :func:`step_plot`: step length and period per step;
* :func:`survival_map`: push impulse x phase of the step, and survival against
  slope, mass change and friction.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from biped.outputs import save_figure  # noqa: E402

from biped.viz.stick import LEG_COLORS  # noqa: E402

_JOINTS = (("hip", 3, 6), ("knee", 4, 7))  # name, qpos column of the right and the left leg
_LEG_COLORS = LEG_COLORS  # the same colours as the filmstrips and animations


def phase_portraits(
    time: np.ndarray,
    qpos: np.ndarray,
    qvel: np.ndarray,
    path: str | Path,
    *,
    since: float | None = None,
    section_times: Sequence[float] = (),
    title: str = "",
) -> Path:
    """Hip and knee angle (rad) against angular speed (rad/s) for both legs.

    Args:
      time: (N,) s; qpos, qvel: (N, 9) (biped.sim.trajectory.QPOS_NAMES columns).
      path: the PNG to write.
      since: s; the ticks from here on (the last cycles) are drawn in colour,
        the earlier ones in grey.
      section_times: s, the Poincaré section's instants, marked as dots.
      title: the figure title.
    """
    path = Path(path)
    time = np.asarray(time)
    late = time >= (since if since is not None else time[0] if time.size else 0.0)
    marks = np.searchsorted(time, np.asarray(section_times, dtype=float) - 1e-9)
    marks = marks[(marks < time.size)]
    marks = marks[late[marks]] if marks.size else marks
    fig, axes = plt.subplots(2, 2, figsize=(9, 7.5))
    for row, (joint, right, left) in enumerate(_JOINTS):
        for col, (side, column) in enumerate((("right", right), ("left", left))):
            ax = axes[row, col]
            ax.plot(qpos[~late, column], qvel[~late, column], c="0.8", lw=0.6, label="before")
            ax.plot(qpos[late, column], qvel[late, column], c=_LEG_COLORS[side], lw=0.8, label="last cycles")
            if marks.size:
                ax.plot(qpos[marks, column], qvel[marks, column], "k.", ms=4, label="section (after exchange)")
            ax.set_xlabel(f"{joint} {side} angle (rad)")
            ax.set_ylabel(f"{joint} {side} speed (rad/s)")
            ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7, loc="best")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)
    return path


def convergence_plot(
    distances: Sequence[float],
    tolerance: float,
    path: str | Path,
    *,
    converged_step: int | None = None,
    tail_start: int | None = None,
    multipliers: Sequence[complex] = (),
    local_multipliers: Sequence[complex] = (),
    tick_motion: float | None = None,
    title: str = "",
) -> Path:
    """The distance of each section point to the fixed point, and the multipliers.

    Args:
      distances: per section point (scaled RMS distance).
      tolerance: drawn as a horizontal line.
      path: the PNG to write.
      converged_step: marked with a vertical line if not None.
      tail_start: the first point of the tail the fixed point is the mean of.
      multipliers, local_multipliers: drawn in the complex plane.
      tick_motion: how far a section point moves in one control tick, drawn dotted.
      title: the figure title.
    """
    path = Path(path)
    d = np.asarray(distances, dtype=float)
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.2), gridspec_kw={"width_ratios": [3, 2]})
    steps = np.arange(d.size)
    if d.size:
        ax.semilogy(steps, np.maximum(d, 1e-6), "o-", c="#1f77b4", ms=3, lw=1, label="distance to the fixed point")
    ax.axhline(tolerance, c="#2ca02c", ls="--", label=f"tolerance {tolerance:g}")
    if tick_motion is not None:
        ax.axhline(tick_motion, c="0.5", ls=":", label=f"one control tick of motion ({tick_motion:.2f})")
    if tail_start is not None:
        ax.axvspan(tail_start - 0.5, max(tail_start, d.size - 0.5), color="0.9", label="tail (fixed point = its mean)")
    if converged_step is not None:
        ax.axvline(converged_step, c="k", lw=1, label=f"converged from step {converged_step}")
    ax.set_xlabel("step (section point index)")
    ax.set_ylabel("scaled RMS distance")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    theta = np.linspace(0, 2 * np.pi, 200)
    bx.plot(np.cos(theta), np.sin(theta), c="0.5", lw=1)
    loc = np.asarray(local_multipliers, dtype=complex)
    lin = np.asarray(multipliers, dtype=complex)
    loc, lin = loc[np.isfinite(loc)], lin[np.isfinite(lin)]
    if loc.size:
        bx.plot(loc.real, loc.imag, "x", c="0.4", label="local (one tick pattern)")
    if lin.size:
        bx.plot(lin.real, lin.imag, "o", c="#d62728", label="Floquet multipliers")
    reach = max([1.2] + [1.1 * abs(v) for v in np.concatenate([lin, loc]) if abs(v) < 5])
    bx.set_xlim(-reach, reach)
    bx.set_ylim(-reach, reach)
    bx.set_aspect("equal")
    bx.axhline(0, c="0.8", lw=0.5)
    bx.axvline(0, c="0.8", lw=0.5)
    bx.set_xlabel("Re $\\lambda$")
    bx.set_ylabel("Im $\\lambda$")
    if lin.size or loc.size:
        bx.legend(fontsize=7, loc="lower left")
    bx.grid(alpha=0.3)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)
    return path


def step_plot(
    step_lengths: Sequence[float],
    step_periods: Sequence[float],
    path: str | Path,
    *,
    tail_start: int | None = None,
    title: str = "",
) -> Path:
    """Step length (m) and step period (s) per step."""
    path = Path(path)
    lengths, periods = np.asarray(step_lengths, dtype=float), np.asarray(step_periods, dtype=float)
    fig, (ax, bx) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    n = np.arange(lengths.size)
    ax.plot(n, lengths, "o-", ms=3, c="#1f77b4")
    bx.plot(n, periods, "o-", ms=3, c="#9467bd")
    for axis, values, unit in ((ax, lengths, "m"), (bx, periods, "s")):
        if tail_start is not None and tail_start < values.size:
            mean = values[tail_start:].mean()
            axis.axhline(mean, c="0.4", ls="--", lw=1, label=f"tail mean {mean:.3f} {unit}")
            axis.legend(fontsize=8)
        axis.grid(alpha=0.3)
    ax.set_ylabel("step length (m)")
    bx.set_ylabel("step period (s)")
    bx.set_xlabel("step")
    if title:
        ax.set_title(title)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)
    return path


def survival_map(
    impulses: Sequence[float],
    phases: Sequence[float],
    survived: np.ndarray,
    others: Mapping[str, tuple[Sequence[float], Sequence[bool], str]],
    path: str | Path,
    *,
    title: str = "",
) -> Path:
    """The robustness figure: a push heat map and one survival strip per other perturbation.

    Args:
      impulses: (I,) N s, the push impulses (columns of the heat map).
      phases: (P,) fractions of the step period (rows).
      survived: (P, I) bool.
      others: name -> (values, survived, unit label), e.g. ``"slope": ([...], [...], "degrees")``.
      path: the PNG to write.
      title: the figure title.
    """
    path = Path(path)
    survived = np.asarray(survived, dtype=bool)
    panels = len(others)
    fig = plt.figure(figsize=(11, 3.6 + 1.6 * max(1, (panels + 1) // 2)))
    grid = fig.add_gridspec(1 + max(1, (panels + 1) // 2), 2, height_ratios=[2.2] + [1] * max(1, (panels + 1) // 2))
    ax = fig.add_subplot(grid[0, :])
    imp = np.asarray(impulses, dtype=float)
    if survived.size:
        ax.imshow(survived.astype(float), cmap="RdYlGn", vmin=0, vmax=1, aspect="auto", origin="lower",
                  extent=(-0.5, imp.size - 0.5, -0.5, len(phases) - 0.5))  # fmt: skip
    ax.set_xticks(range(imp.size))
    ax.set_xticklabels([f"{v:+g}" for v in imp], fontsize=7)
    ax.set_yticks(range(len(phases)))
    ax.set_yticklabels([f"{p:.2f}" for p in phases])
    ax.set_xlabel("push impulse on the torso (N s, + forward)")
    ax.set_ylabel("phase of the step")
    ax.set_title("survived (green) / fell (red)")
    for k, (name, (values, ok, unit)) in enumerate(others.items()):
        bx = fig.add_subplot(grid[1 + k // 2, k % 2])
        values, ok = np.asarray(values, dtype=float), np.asarray(ok, dtype=bool)
        bx.bar(np.arange(values.size), np.ones(values.size), color=np.where(ok, "#2ca02c", "#d62728"), width=0.9)
        bx.set_xticks(np.arange(values.size))
        bx.set_xticklabels([f"{v:g}" for v in values], fontsize=7)
        bx.set_yticks([])
        bx.set_xlabel(f"{name} ({unit})")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)
    return path
