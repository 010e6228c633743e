"""Stroboscopic filmstrips of a walk: the paper's Fig. 6.

A filmstrip draws the robot's stick figure at evenly spaced times, each at
its true position along the ground, so the strip reads like a long-exposure
photograph: how far the robot got, how long its steps were, and (for a fall)
where and how it went down.  The last frame is always the trajectory's last
tick, so a fall shows the robot at the moment Robot Falling fired.

:func:`before_after_filmstrip` stacks two strips on one distance scale, as
the paper's Fig. 6: (a) falling before optimization, (b) walking after it.

Drawing uses matplotlib's Agg canvas directly (no pyplot, no display).
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from biped.outputs import save_figure

from biped.errors import BipedError, check_finite_number
from biped.robot.spec import RobotSpec
from biped.sim.terrain import profile, terrain_of
from biped.sim.trajectory import Trajectory
from biped.viz.stick import (
    StickFigure,
    draw_ground,
    legend_handles,
    nearest_ticks,
    pose_at,
    stick_points,
)

_DEFAULT_FRAMES = 12
_FALL_COLOR = "#b2182b"
_SCALE = 3.6  # in of figure per m of walk, at the default size
_MAX_WIDTH = 20.0  # in, wider strips are drawn at a smaller scale
_MIN_WIDTH = 6.0  # in
_TOP = 0.93  # m, top of the drawing area: torso top (0.77 m) plus room for labels
_BOTTOM = -0.05  # m
_LABEL_GAP = 0.16  # m, closest spacing of frames whose time labels sit on one line
_FADE = 0.35  # opacity of the first of crowded frames; it rises to 1 at the last


def frame_indices(
    traj: Trajectory,
    *,
    n_frames: int | None = None,
    every: float | None = None,
) -> np.ndarray:
    """The ticks a filmstrip draws: evenly spaced in time, ending at the last tick.

    Args:
      traj: the trajectory.
      n_frames: how many frames, spread evenly from the first tick to the
        last (default 12 when ``every`` is not given).
      every: instead, one frame every this many s from the first tick, plus
        the last tick (which replaces the final regular frame if that one is
        closer than ``every / 4`` to it).

    Returns:
      (K,) int, increasing tick indices into ``traj``; the last is ``N - 1``.

    Raises:
      BipedError: if both or invalid values are given.
    """
    if n_frames is not None and every is not None:
        raise BipedError("give either n_frames or every, not both")
    time = np.asarray(traj.time, dtype=float)
    if time.ndim != 1 or len(time) == 0:
        raise BipedError(f"trajectory time must be a non-empty (N,) array, got shape {time.shape}")
    t0, t1 = float(time[0]), float(time[-1])
    if every is not None:
        every = check_finite_number(every, "every")
        if every <= 0:
            raise BipedError(f"every must be > 0 s, got {every}")
        times = list(np.arange(t0, t1, every))
        if len(times) > 1 and t1 - times[-1] < every / 4:
            times.pop()
        times.append(t1)
    else:
        n = _DEFAULT_FRAMES if n_frames is None else n_frames
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise BipedError(f"n_frames must be an integer >= 1, got {n_frames!r}")
        times = np.linspace(t0, t1, int(n)) if n > 1 else [t1]
    return np.unique(nearest_ticks(time, np.asarray(times)))


def _default_title(traj: Trajectory) -> str:
    s = traj.summary
    text = f"{s.get('steps', '?')} steps, {s.get('distance_m', float('nan')):.2f} m"
    if s.get("fell"):
        reason = s.get("fall_reason") or "fell"
        return f"{text}, fell at {float(traj.time[-1]):.2f} s ({reason})"
    return f"{text} in {float(traj.time[-1]):.2f} s, no fall"


def draw_filmstrip(
    ax: Axes,
    traj: Trajectory,
    *,
    spec: RobotSpec | None = None,
    n_frames: int | None = None,
    every: float | None = None,
    linewidth: float = 1.6,
    x_range: tuple[float, float] | None = None,
    points: dict[str, np.ndarray] | None = None,
) -> np.ndarray:
    """Draws a stroboscopic strip of ``traj`` into ``ax``.

    Args:
      ax: where to draw; its aspect is set to equal.
      traj: a trajectory recorded with ``record="full"``.
      spec: the robot it was simulated with (default ``RobotSpec()``).
      n_frames, every: which ticks to draw, as :func:`frame_indices`.
      linewidth: leg line width in points.
      x_range: the ground's extent (m); default: the drawn frames' plus a margin.
      points: ``stick_points(traj, spec)`` if already computed.

    Returns:
      (K,) int, the ticks drawn.
    """
    if points is None:
        points = stick_points(traj, spec)
    index = frame_indices(traj, n_frames=n_frames, every=every)
    fell = bool(traj.summary.get("fell"))
    drawn_x = np.concatenate([points[name][index, 0] for name in points])
    lo, hi = x_range if x_range is not None else (drawn_x.min() - 0.1, drawn_x.max() + 0.1)
    terrain = terrain_of(traj.info)  # the ground as it was walked on: its steps and rough pieces
    draw_ground(ax, lo, hi, terrain=terrain)
    lowest = 0.0 if terrain is None else float(profile(terrain, lo, hi)[1].min())

    centre_x = points["hip"][index, 0]
    crowded = len(index) > 1 and np.min(np.abs(np.diff(centre_x))) < _LABEL_GAP
    top = max(0.8, float(np.max(points["torso_top"][index, 1])))
    for k, i in enumerate(index):
        last_fall = fell and k == len(index) - 1
        # Crowded frames fade from old to new, so the latest pose (a fall's end) stands out.
        alpha = 1.0 if not crowded or len(index) == 1 else _FADE + (1.0 - _FADE) * k / (len(index) - 1)
        figure = StickFigure(ax, linewidth=linewidth, alpha=alpha, zorder=3 + 0.01 * k, joint_size=2.4)
        figure.set_pose(pose_at(points, i), support=int(traj.support[i]) if traj.support is not None else None,
                        terrain=terrain)  # fmt: skip
        label = f"{traj.time[i]:.2f} s"
        if last_fall:
            label += "\nfell"
        z = top + 0.03 + (0.07 if crowded and k % 2 else 0.0)
        ax.text(
            centre_x[k], z, label, ha="center", va="bottom", fontsize=8,
            color=_FALL_COLOR if last_fall else "#222222", fontweight="bold" if last_fall else "normal",
        )
    ax.set_xlim(lo, hi)
    ax.set_ylim(min(_BOTTOM, lowest + _BOTTOM), _TOP + (0.07 if crowded else 0.0) + (0.1 if fell else 0.0))
    ax.set_aspect("equal")
    ax.set_yticks([0.0, 0.5])
    ax.set_ylabel("z (m)")
    for spine in ("top", "right"):
        ax.spines[spine].set_visible(False)
    return index


def _legend(ax: Axes) -> None:
    """The leg colours and support mark, on the title's line at the right."""
    ax.legend(handles=legend_handles(), loc="lower right", bbox_to_anchor=(1.0, 1.0), fontsize=8,
              frameon=False, ncol=3, borderaxespad=0.1)


def _figure_width(x_span: float, width: float | None) -> float:
    if width is not None:
        return check_finite_number(width, "width")
    return float(np.clip(x_span * _SCALE + 1.2, _MIN_WIDTH, _MAX_WIDTH))


def _row_height(x_span: float, width_in: float, z_span: float) -> float:
    """Inches of one row so that equal aspect fills the row's width."""
    axes_width = width_in - 1.0  # room for the y label and margins
    return axes_width * z_span / x_span + 0.75  # plus the title and x ticks


def filmstrip(
    traj: Trajectory,
    path: str | Path,
    *,
    spec: RobotSpec | None = None,
    n_frames: int | None = None,
    every: float | None = None,
    title: str | None = None,
    width: float | None = None,
    dpi: int = 150,
) -> Path:
    """Writes a stroboscopic filmstrip of one trajectory as an image.

    Args:
      traj: a trajectory recorded with ``record="full"``.
      path: the output file (PNG, PDF, SVG... from the suffix); its folder is
        created if needed.
      spec: the robot it was simulated with (default ``RobotSpec()``).
      n_frames: how many frames, evenly spaced in time (default 12).
      every: instead, one frame every this many s (and the last tick).
      title: the strip's title; default: steps, distance and how it ended.
      width: figure width in inches; default: scaled to the distance walked.
      dpi: resolution of raster formats.

    Returns:
      the path written.

    Raises:
      BipedError: if ``traj`` cannot be drawn or the frame options are invalid.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    points = stick_points(traj, spec)
    index = frame_indices(traj, n_frames=n_frames, every=every)
    xs = np.concatenate([points[name][index, 0] for name in points])
    x_range = (float(xs.min()) - 0.1, float(xs.max()) + 0.1)
    span = x_range[1] - x_range[0]
    width_in = _figure_width(span, width)
    terrain = terrain_of(traj.info)
    lowest = 0.0 if terrain is None else min(0.0, float(profile(terrain, *x_range)[1].min()))
    fig = Figure(figsize=(width_in, _row_height(span, width_in, _TOP + 0.2 - _BOTTOM - lowest)), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    draw_filmstrip(ax, traj, points=points, n_frames=n_frames, every=every, x_range=x_range)
    ax.set_xlabel("x (m)")
    ax.set_title(title if title is not None else _default_title(traj), fontsize=10, loc="left")
    _legend(ax)
    save_figure(fig, path, dpi=dpi)
    return path


def before_after_filmstrip(
    traj_before: Trajectory,
    traj_after: Trajectory,
    path: str | Path,
    *,
    spec: RobotSpec | None = None,
    n_frames: int | None = None,
    every: float | None = None,
    labels: Sequence[str] = ("(a) before optimization", "(b) after optimization"),
    title: str | None = None,
    width: float | None = None,
    dpi: int = 150,
) -> Path:
    """Writes the paper's Fig. 6: two filmstrips, before and after optimization.

    Both rows share one distance scale and one time step, so a fall's short
    trip and a walk's long one compare at a glance.

    Args:
      traj_before: row (a), typically a fall.
      traj_after: row (b), typically the optimized walk.
      path: the output file; its folder is created if needed.
      spec: the robot both were simulated with (default ``RobotSpec()``).
      n_frames: frames of row (b) (default 12); row (a) uses the same time
        step, so it has fewer frames if it ends sooner.
      every: instead, one frame every this many s in both rows.
      labels: the two rows' titles; each is followed by its steps, distance
        and outcome.
      title: a figure title above both rows (default none).
      width: figure width in inches; default: scaled to the longer walk.
      dpi: resolution of raster formats.

    Returns:
      the path written.

    Raises:
      BipedError: if a trajectory cannot be drawn or the options are invalid.
    """
    if len(labels) != 2:
        raise BipedError(f"labels must be two strings, got {labels!r}")
    if n_frames is not None and every is not None:
        raise BipedError("give either n_frames or every, not both")
    if every is None:
        n = _DEFAULT_FRAMES if n_frames is None else n_frames
        frame_indices(traj_after, n_frames=n)  # validates n
        duration = float(traj_after.time[-1] - traj_after.time[0])
        every = duration / (n - 1) if n > 1 and duration > 0 else max(duration, 1e-3)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)

    extents = []
    all_points = []
    for traj in (traj_before, traj_after):
        points = stick_points(traj, spec)
        all_points.append(points)
        index = frame_indices(traj, every=every)
        xs = np.concatenate([points[name][index, 0] for name in points])
        extents += [float(xs.min()), float(xs.max())]
    x_range = (min(extents) - 0.1, max(extents) + 0.1)
    span = x_range[1] - x_range[0]
    width_in = _figure_width(span, width)
    row = _row_height(span, width_in, _TOP + 0.2 - _BOTTOM)
    fig = Figure(figsize=(width_in, 2 * row + (0.3 if title else 0.0)), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(2, 1, sharex=True)
    for ax, traj, points, label in zip(axes, (traj_before, traj_after), all_points, labels):
        draw_filmstrip(ax, traj, points=points, every=every, x_range=x_range)
        ax.set_title(f"{label}: {_default_title(traj)}", fontsize=10, loc="left")
    axes[1].set_xlabel("x (m)")
    _legend(axes[0])
    if title:
        fig.suptitle(title)
    save_figure(fig, path, dpi=dpi)
    return path
