"""Stick figures of the robot: its points in the walking plane, and how to draw one.

The points come from MuJoCo itself: every recorded ``qpos`` is replayed
through ``mujoco.mj_kinematics`` on the model of :func:`biped.robot.mjcf.build_model`
and the bodies', sites' and torso box's world positions are read back.  Nothing
here knows a link length, so a figure always shows the model that was
simulated (pass the same ``spec``).

Coordinates are the walking plane's (x forward, z up), in m.  The right leg
(y = -0.06 m) is the one nearer to a viewer who sees the robot walk to the
right, so it is drawn in front of the torso and the left leg behind it.

Drawing uses only matplotlib artists (``Line2D``, ``Polygon``) whose data is
set in place by :meth:`StickFigure.set_pose`, so an animation moves the same
artists from frame to frame instead of drawing a new figure.
"""

from __future__ import annotations

from typing import Mapping

import mujoco
import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import to_rgba
from matplotlib.lines import Line2D
from matplotlib.patches import Polygon

from biped.errors import BipedError
from biped.robot.mjcf import SIDES, build_model
from biped.robot.spec import RobotSpec
from biped.sim.terrain import Terrain, profile
from biped.sim.trajectory import QPOS_NAMES, Trajectory

#: Corners of the torso box, in outline order.
TORSO_CORNERS = ("torso_back_bottom", "torso_front_bottom", "torso_front_top", "torso_back_top")
#: The points of one leg, from the hip down.
LEG_POINTS = ("hip", "knee", "ankle", "heel", "toe")
#: Every key of :func:`stick_points`, each an (N, 2) array of (x, z) in m.
POINT_NAMES = (
    ("hip", "torso_top", "torso_com")
    + TORSO_CORNERS
    + tuple(f"{point}_{side}" for side in SIDES for point in LEG_POINTS)
)

#: Line colour of each leg (right: red, left: blue) and of the torso.
LEG_COLORS = {"right": "#d62728", "left": "#1f77b4"}
TORSO_COLOR = "#3a3a3a"
GROUND_COLOR = "#6b5b45"
_SUPPORT_FILL = 0.55  # opacity of the support foot's fill, relative to the figure's


def checked_qpos(traj: Trajectory) -> np.ndarray:
    """Returns ``traj.qpos`` as an (N, 9) float array (columns ``QPOS_NAMES``).

    Raises:
      BipedError: if ``traj`` is not a Trajectory, was recorded without
        ``qpos``, or its ``qpos`` is empty, misshapen or not finite.
    """
    if not isinstance(traj, Trajectory):
        raise BipedError(f"expected a biped Trajectory, got {type(traj).__name__}")
    if traj.qpos is None:
        raise BipedError(
            "this trajectory has no qpos (it was recorded with record='fitness'); "
            "simulate again with record='full' to draw it"
        )
    qpos = np.asarray(traj.qpos, dtype=float)
    if qpos.ndim != 2 or qpos.shape[1] != len(QPOS_NAMES) or len(qpos) == 0:
        raise BipedError(f"trajectory qpos must have shape (N>0, {len(QPOS_NAMES)}), got {qpos.shape}")
    if not np.all(np.isfinite(qpos)):
        bad = int(np.flatnonzero(~np.all(np.isfinite(qpos), axis=1))[0])
        raise BipedError(f"trajectory qpos is not finite at row {bad} (t = {traj.time[bad]:.3f} s)")
    return qpos


def stick_points(traj: Trajectory, spec: RobotSpec | None = None) -> dict[str, np.ndarray]:
    """The robot's drawing points at every recorded tick, from MuJoCo's kinematics.

    Args:
      traj: a trajectory recorded with ``record="full"`` (it needs ``qpos``).
      spec: the robot it was simulated with (default ``RobotSpec()``).

    Returns:
      a dict from each name of :data:`POINT_NAMES` to an (N, 2) array of
      (x, z) world positions in m, one row per tick of ``traj``:

      * ``hip``: the torso frame's origin, the hip axis at the torso's bottom;
      * ``torso_top``: the middle of the torso box's top face;
      * ``torso_com``: the torso's centre of mass (site ``torso_com``);
      * ``torso_back_bottom`` ... ``torso_back_top``: the torso box's corners;
      * ``hip_<side>``, ``knee_<side>``: the thigh and shank frames' origins;
      * ``ankle_<side>``, ``heel_<side>``, ``toe_<side>``: the sites of those
        names (heel and toe are the centres of the contact spheres, one
        contact radius above the sole).

    Raises:
      BipedError: if ``traj`` has no finite ``qpos`` of 9 columns.
    """
    qpos = checked_qpos(traj)
    model = build_model(spec)
    if model.nq != qpos.shape[1]:
        raise BipedError(f"trajectory qpos has {qpos.shape[1]} columns but the model has nq = {model.nq}")
    data = mujoco.MjData(model)

    def body(name: str) -> int:
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)

    def site(name: str) -> int:
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name)

    torso = body("torso")
    torso_box = int(model.body_geomadr[torso])  # the torso's one geom, its box
    half_width, half_height = model.geom_size[torso_box, 0], model.geom_size[torso_box, 2]
    bodies = {"hip": torso}
    sites = {"torso_com": site("torso_com")}
    for side in SIDES:
        bodies[f"hip_{side}"] = body(f"thigh_{side}")
        bodies[f"knee_{side}"] = body(f"shank_{side}")
        for point in ("ankle", "heel", "toe"):
            sites[f"{point}_{side}"] = site(f"{point}_{side}")

    n = len(qpos)
    xyz = {name: np.empty((n, 3)) for name in POINT_NAMES}
    corner_signs = {
        "torso_back_bottom": (-1, -1),
        "torso_front_bottom": (1, -1),
        "torso_front_top": (1, 1),
        "torso_back_top": (-1, 1),
    }
    for i in range(n):
        data.qpos[:] = qpos[i]
        mujoco.mj_kinematics(model, data)
        for name, b in bodies.items():
            xyz[name][i] = data.xpos[b]
        for name, s in sites.items():
            xyz[name][i] = data.site_xpos[s]
        centre = data.geom_xpos[torso_box]
        frame = data.geom_xmat[torso_box].reshape(3, 3)  # columns: the box's axes in world
        along_x, along_z = frame[:, 0] * half_width, frame[:, 2] * half_height
        xyz["torso_top"][i] = centre + along_z
        for name, (sx, sz) in corner_signs.items():
            xyz[name][i] = centre + sx * along_x + sz * along_z
    return {name: np.ascontiguousarray(p[:, [0, 2]]) for name, p in xyz.items()}


def nearest_ticks(time: np.ndarray, times: np.ndarray) -> np.ndarray:
    """For each of ``times`` (s), the index of the nearest tick of the increasing ``time`` (s)."""
    time = np.asarray(time, dtype=float)
    times = np.asarray(times, dtype=float)
    if len(time) == 1:
        return np.zeros(len(times), dtype=int)
    right = np.clip(np.searchsorted(time, times), 1, len(time) - 1)
    left = right - 1
    return np.where(np.abs(time[left] - times) <= np.abs(time[right] - times), left, right)


def pose_at(points: Mapping[str, np.ndarray], index: int) -> dict[str, np.ndarray]:
    """One frame of :func:`stick_points`: each name to its (2,) (x, z) in m."""
    return {name: p[index] for name, p in points.items()}


class StickFigure:
    """The artists of one stick figure on an Axes, moved in place by :meth:`set_pose`.

    The left leg is drawn behind the torso and the right leg in front of it,
    each in its own colour (:data:`LEG_COLORS`); the support foot is filled
    and marked by a triangle on the ground under its sole.
    """

    def __init__(
        self,
        ax: Axes,
        *,
        linewidth: float = 2.0,
        alpha: float = 1.0,
        zorder: float = 3.0,
        joint_size: float = 3.0,
        animated: bool = False,
    ):
        """Creates the (empty) artists.

        Args:
          ax: where to draw.
          linewidth: leg line width in points; the torso outline is 0.75 of it.
          alpha: opacity of every artist, 0..1.
          zorder: the torso's zorder; the left leg sits 0.1 below, the right
            leg 0.1 above.
          joint_size: marker size of the hip, knee and ankle dots in points.
          animated: mark the artists animated (for blitting: a plain
            ``canvas.draw()`` then leaves them out).
        """
        self.ax = ax
        z_of = {"left": zorder - 0.1, "right": zorder + 0.1}
        self.alpha = alpha
        self.torso = Polygon(
            np.zeros((4, 2)), closed=True, facecolor=to_rgba("#b9bec7", alpha), edgecolor=to_rgba(TORSO_COLOR, alpha),
            linewidth=0.75 * linewidth, zorder=zorder, animated=animated,
        )
        ax.add_patch(self.torso)
        self.legs: dict[str, Line2D] = {}
        self.feet: dict[str, Polygon] = {}
        for side in SIDES:
            color = LEG_COLORS[side]
            (self.legs[side],) = ax.plot(
                [], [], "-o", color=color, lw=linewidth, ms=joint_size, mfc="white", mew=0.8 * linewidth / 2,
                alpha=alpha, zorder=z_of[side], solid_capstyle="round", animated=animated,
            )
            self.feet[side] = Polygon(
                np.zeros((3, 2)), closed=True, facecolor="none", edgecolor=to_rgba(color, alpha),
                linewidth=0.75 * linewidth, zorder=z_of[side], joinstyle="round", animated=animated,
            )
            ax.add_patch(self.feet[side])
        (self.support_marker,) = ax.plot(
            [], [], "^", color="black", ms=1.6 * joint_size + 1, alpha=alpha, zorder=zorder + 0.2,
            clip_on=False, animated=animated,
        )

    @property
    def artists(self) -> list:
        """Every artist of the figure, back to front."""
        return [self.legs["left"], self.feet["left"], self.torso, self.legs["right"], self.feet["right"],
                self.support_marker]

    def set_pose(self, pose: Mapping[str, np.ndarray], *, support: int | None = None, shift_x: float = 0.0,
                 terrain: Terrain | None = None) -> None:  # fmt: skip
        """Moves the figure to one pose.

        Args:
          pose: name to (2,) (x, z) in m, as :func:`pose_at` returns.
          support: 0 when the right leg supports, 1 the left (the
            trajectory's ``support``), None to mark no support foot.
          shift_x: subtracted from every x in m (a following camera's position).
          terrain: the ground walked on (the support mark sits under the floor there), None for the plane.
        """
        shift = np.array([shift_x, 0.0])

        def xy(*names: str) -> np.ndarray:
            return np.array([pose[name] for name in names]) - shift

        self.torso.set_xy(xy(*TORSO_CORNERS))
        support_side = None if support is None else SIDES[int(support)]
        for side in SIDES:
            leg = xy("hip", f"knee_{side}", f"ankle_{side}")
            self.legs[side].set_data(leg[:, 0], leg[:, 1])
            self.feet[side].set_xy(xy(f"ankle_{side}", f"heel_{side}", f"toe_{side}"))
            fill = to_rgba(LEG_COLORS[side], _SUPPORT_FILL * self.alpha) if side == support_side else "none"
            self.feet[side].set_facecolor(fill)
        if support_side is None:
            self.support_marker.set_data([], [])
        else:
            sole = xy(f"heel_{support_side}", f"toe_{support_side}").mean(axis=0)
            floor = 0.0 if terrain is None else terrain.height(sole[0] + shift_x)
            self.support_marker.set_data([sole[0]], [floor - 0.018])


def draw_ground(ax: Axes, x_min: float, x_max: float, *, depth: float = 0.03, zorder: float = 1.0,
                terrain: Terrain | None = None) -> None:  # fmt: skip
    """Draws the ground from ``x_min`` to ``x_max`` (m) with a hatched band below: the line z = 0,
    or ``terrain``'s outline, its floor steps and rough pieces with their vertical edges."""
    if terrain is None:
        ax.axhline(0.0, color=GROUND_COLOR, lw=1.2, zorder=zorder)
        xs, top = np.array([x_min, x_max]), np.zeros(2)
    else:
        xs, top = profile(terrain, x_min, x_max)
        ax.plot(xs, top, color=GROUND_COLOR, lw=1.2, zorder=zorder, solid_joinstyle="miter")
    ax.fill_between(
        xs, np.minimum(top.min(), 0.0) - depth, top, facecolor="#e9e4da", edgecolor="#b3a995",
        hatch="////", linewidth=0.0, zorder=zorder - 0.1,
    )


def draw_stick(
    ax: Axes,
    points: Mapping[str, np.ndarray],
    index: int,
    *,
    support: int | None = None,
    **style,
) -> StickFigure:
    """Draws the robot at one tick of :func:`stick_points` into ``ax``.

    Args:
      ax: where to draw (set its aspect to ``"equal"`` for a true shape).
      points: what :func:`stick_points` returned.
      index: the tick to draw.
      support: 0 when the right leg supports, 1 the left, None for no mark;
        usually ``traj.support[index]``.
      **style: :class:`StickFigure` options (``linewidth``, ``alpha``, ``zorder``).

    Returns:
      the figure's artists.
    """
    figure = StickFigure(ax, **style)
    figure.set_pose(pose_at(points, index), support=support)
    return figure


def legend_handles(*, linewidth: float = 2.0) -> list:
    """Legend entries for the legs and the support mark."""
    return [
        Line2D([], [], color=LEG_COLORS["right"], lw=linewidth, label="right leg"),
        Line2D([], [], color=LEG_COLORS["left"], lw=linewidth, label="left leg"),
        Line2D([], [], color="black", marker="^", ls="none", label="support foot"),
    ]
