"""Where the feet touch the ground: a contact diagnostic replayed from a trajectory.

A trajectory records each heel and toe sphere's normal force (its touch
sensor), which says *that* a foot touches, not *where* or *how*.  On uneven
ground the question is which contact it was: a heel strike on the top of a
patch, a toe stubbing the riser of a higher patch in mid-swing, a sphere
caught on a box's corner.  :func:`foot_contacts` replays a full trajectory's
recorded positions through the same world model (:func:`biped.sim.runtime.world_model`:
robot, slope, terrain) and asks MuJoCo's collision detection, tick by tick,
which ground geom each contact sphere touches and along which normal; it also
gives every sphere's height above the ground right below it (its clearance).
:func:`swing_steps` turns that into one record per step of the swing foot:
when it lifts off, every contact it makes before it lands (a *scuff*, on a
box's top, or a *stub*, on a face or an edge), how it lands, on what, and how
the step ends.

Nothing is simulated: the replay reads positions (the kinematics and the
collision pass of ``mj_forward``), so it costs a fraction of the walk.

The contact normal's angle from the vertical (:data:`FACE_ANGLE`) tells a top
from a face: MuJoCo's contact frame points from the ground geom to the
sphere, so a sphere resting on a box has angle 0, one pressed against the
riser of a higher patch ahead of it -pi/2 (the normal points back, -x), and a
box's corner anything between.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import mujoco
import numpy as np

from biped.control.fsm import LegMode
from biped.errors import BipedError
from biped.robot.mjcf import SIDES
from biped.robot.spec import RobotSpec
from biped.sim.runtime import world_model
from biped.sim.terrain import Terrain, check_terrain, terrain_of
from biped.sim.trajectory import QPOS_NAMES, Trajectory

#: The contact spheres in the order of a trajectory's ``contact_force`` columns.
POINTS = tuple(f"{point}_{side}" for side in SIDES for point in ("heel", "toe"))
#: rad, a contact whose normal leans further than this from the vertical is on a face or an edge
#: of a ground box, not on its top (45 degrees: halfway; a top gives 0, a riser pi/2).
FACE_ANGLE = math.pi / 4  # rad
#: s, a touchdown's bounces: contacts of the swing foot this close to each other, and to the support
#: exchange they end in, are one landing (a heel strike bounces for a few ms; the FSM's force filter
#: takes about 15 ms to hand the support over).
BOUNCE_GAP = 0.03  # s
#: m, how far before an edge the ground's height is read for the piece that ends there (the height is
#: right-continuous: at the edge's own x it is already the next piece's).
_SIDE_TOLERANCE = 1e-9  # m


@dataclasses.dataclass(frozen=True)
class FootContacts:
    """Each contact sphere's place and ground contact at every recorded tick.

    Arrays have N rows (the trajectory's ticks) and 4 columns in :data:`POINTS`
    order (heel right, toe right, heel left, toe left).

    Attributes:
      time: (N,) s.
      x, z: (N, 4) m, each sphere's centre along the ground and across it (the ground's frame).
      clearance: (N, 4) m, the sphere's lowest point above the highest ground within its radius
        either side of its centre (negative: it is below a patch's top, against its face or on it).
      depth: (N, 4) m, the deepest penetration of its contacts (0: no contact).
      angle: (N, 4) rad, the signed angle from the vertical of its contact normal (ground to
        sphere; negative: the normal points back, -x), that of the contact leaning most;
        NaN with no contact.
      geom: (N, 4) int, the ground geom of that contact (-1: none).
      ankle_x: (N, 2) m, each ankle's x (right, left).
      radius: m, the contact spheres' radius.
    """

    time: np.ndarray
    x: np.ndarray
    z: np.ndarray
    clearance: np.ndarray
    depth: np.ndarray
    angle: np.ndarray
    geom: np.ndarray
    ankle_x: np.ndarray
    radius: float

    @property
    def touching(self) -> np.ndarray:
        """(N, 4) bool, the sphere has a contact with the ground."""
        return self.depth > 0.0

    @property
    def on_face(self) -> np.ndarray:
        """(N, 4) bool, the sphere touches a face or an edge (its normal beyond :data:`FACE_ANGLE`)."""
        with np.errstate(invalid="ignore"):
            return np.abs(self.angle) > FACE_ANGLE


def _ground_clearance(terrain: Terrain | None, x: np.ndarray, z: np.ndarray, r: float) -> np.ndarray:
    """m, a sphere's lowest point above the highest ground within ``r`` of its centre's x."""
    if terrain is None:
        return z - r
    ground = np.maximum(terrain.height(x - r), terrain.height(x + r))
    edges = terrain.edges()
    if edges.size:  # an edge strictly inside the span: the higher side of it counts too
        lo, hi = np.searchsorted(edges, x - r, side="right"), np.searchsorted(edges, x + r, side="left")
        for i in np.nonzero(hi > lo)[0]:
            inside = edges[lo[i]:hi[i]]
            ground[i] = max(ground[i], float(np.max(np.maximum(terrain.height(inside), terrain.height(inside - _SIDE_TOLERANCE)))))
    return z - r - ground


def foot_contacts(traj: Trajectory, spec: RobotSpec | None = None, *, terrain: Terrain | None | str = "recorded",
                  slope_deg: float | None = None) -> FootContacts:  # fmt: skip
    """Replays ``traj``'s positions and finds every contact sphere's ground contact (module doc).

    Args:
      traj: a full trajectory (``record="full"``: it needs ``qpos``).
      spec: the robot it was walked with (default ``RobotSpec()``; only its geometry matters).
      terrain: the ground (default: the one in ``traj.info``, the plane if none).
      slope_deg: the slope (default: ``traj.info``'s).

    Returns:
      :class:`FootContacts`.

    Raises:
      BipedError: for a fitness-only trajectory.
    """
    if traj.qpos is None:
        raise BipedError("foot_contacts needs a full trajectory (simulate(..., record='full')), not a fitness-only one")
    spec = spec or RobotSpec()
    terrain = terrain_of(traj.info) if isinstance(terrain, str) and terrain == "recorded" else check_terrain(terrain)
    slope = math.radians(traj.info.get("slope_deg", 0.0) if slope_deg is None else slope_deg)
    if terrain is not None and len(traj.qpos):  # the ground as far as the walk got, as simulate builds it
        terrain = terrain.within(float(np.max(traj.qpos[:, 0])) + 2.0)
    model = world_model(spec, slope, terrain)
    data = mujoco.MjData(model)
    spheres = [model.geom(name).id for name in POINTS]
    ankles = [model.site(f"ankle_{side}").id for side in SIDES]
    column = {g: k for k, g in enumerate(spheres)}
    n = len(traj.time)
    x, z, ankle_x = np.zeros((n, 4)), np.zeros((n, 4)), np.zeros((n, 2))
    depth, angle, geom = np.zeros((n, 4)), np.full((n, 4), np.nan), np.full((n, 4), -1, dtype=int)
    for i in range(n):
        data.qpos[:] = traj.qpos[i]
        mujoco.mj_kinematics(model, data)
        mujoco.mj_collision(model, data)
        x[i], z[i] = data.geom_xpos[spheres, 0], data.geom_xpos[spheres, 2]
        ankle_x[i] = data.site_xpos[ankles, 0]
        for c in data.contact[: data.ncon]:
            sphere, ground, sign = (c.geom1, c.geom2, -1.0) if c.geom1 in column else (c.geom2, c.geom1, 1.0)
            k = column.get(sphere)
            if k is None:
                continue
            nx, nz = sign * c.frame[0], sign * c.frame[2]  # the normal from the ground to the sphere
            a = math.atan2(nx, nz)
            depth[i, k] = max(depth[i, k], -c.dist)
            if np.isnan(angle[i, k]) or abs(a) > abs(angle[i, k]):
                angle[i, k], geom[i, k] = a, ground
    r = spec.contact_radius
    clearance = np.column_stack([_ground_clearance(terrain, x[:, k], z[:, k], r) for k in range(4)])
    return FootContacts(traj.time.copy(), x, z, clearance, depth, angle, geom, ankle_x, r)


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """The ``(first, last + 1)`` index ranges where ``mask`` is True."""
    padded = np.concatenate([[False], mask, [False]]).astype(np.int8)
    change = np.flatnonzero(np.diff(padded))
    return list(zip(change[::2].tolist(), change[1::2].tolist()))


def _contact_record(fc: FootContacts, traj: Trajectory, cols: list[int], first: int, last: int, sup: int,
                    terrain: Terrain | None, modes_at: int) -> dict[str, Any]:  # fmt: skip
    """One run of contact of the swing foot, ticks ``first`` .. ``last - 1``: which sphere, top or face, where,
    on what; the legs' modes at tick ``modes_at`` (the record's modes are after each tick's transition, so a
    touchdown at the exchange's own tick takes the tick before's)."""
    swg = 1 - sup
    touching = [k for k in cols if fc.depth[first, k] > 0.0]
    point = max(touching, key=lambda k: abs(fc.angle[first, k]))
    with np.errstate(invalid="ignore"):
        face = bool(np.any(np.abs(fc.angle[first:last][:, cols]) > FACE_ANGLE))
    support_x = float(fc.ankle_x[first, sup])
    ground_here = 0.0 if terrain is None else float(terrain.height(fc.x[first, point]))
    ground_support = 0.0 if terrain is None else float(terrain.height(support_x))
    return {
        "time_s": float(fc.time[first]),
        "duration_s": float(fc.time[last - 1] - fc.time[first]) + _tick(traj),
        "point": POINTS[point].split("_")[0],  # the sphere that touched first ("heel" or "toe")
        "on": "face" if face else "top",  # "face": a riser or a box's edge at some tick of the run
        "x_ahead_m": float(fc.x[first, point]) - support_x,  # that sphere ahead of the support ankle
        "ground_dz_m": ground_here - ground_support,  # the ground under it over the ground under the support ankle
        "swing_mode": LegMode(int(traj.leg_mode[modes_at, swg])).name,
        "support_mode": LegMode(int(traj.leg_mode[modes_at, sup])).name,
        "knee_rad": float(traj.qpos[first, QPOS_NAMES.index(f"knee_{SIDES[swg]}")]),
    }


def _tick(traj: Trajectory) -> float:
    """s, the record's sampling period."""
    return float(traj.info.get("control_period_s", traj.time[1] - traj.time[0] if len(traj.time) > 1 else 0.0))


def swing_steps(traj: Trajectory, contacts: FootContacts | None = None, spec: RobotSpec | None = None) -> list[dict[str, Any]]:
    """One record per step: every contact the swing foot made, and how the step ended.

    A step runs from one support exchange (or the start) to the next (or the
    trajectory's end); its swing foot is the other leg's.  Each run of ticks
    at which a sphere of the swing foot touches the ground is one contact
    (:func:`_contact_record`): while the swing leg is still ``PUSH_OFF`` they
    are its push-off, in ``SWING`` before the last run a scuff (``on`` "top")
    or a stub (``on`` "face"), and the landing that a support exchange ends
    (its bounces, :data:`BOUNCE_GAP`, merged) is the touchdown.

    Args:
      traj: a full trajectory.
      contacts: its :func:`foot_contacts` (computed if not given, with ``spec``).
      spec: the robot, for the contacts.

    Returns:
      Dicts with: ``step`` (1 for the first), ``swing`` (side), ``start_s``, ``duration_s``,
      ``ended`` ("exchange", or "end": a fall or the walk's end), ``ready_s`` and ``release_s``
      (s into the step when the support leg reached BALANCE, Support Ready, and RELEASED; None if
      it did not), ``support_dz_m`` (the ground under the support foot's toe sphere over that under
      its heel sphere at the step's start: the foot landed across an edge), ``support_slide_m`` (the
      farthest a support sphere's centre moved along the ground between ticks at which it touched:
      a slip, or the foot rolling on it), ``contacts`` (every run, in
      order: ``time_s``, ``duration_s``, ``point``, ``on``, ``x_ahead_m``, ``ground_dz_m``,
      ``swing_mode``, ``support_mode``, ``knee_rad``), ``touchdown`` (the run the exchange ended
      on, or one still going at the record's end; None if the swing foot was in the air),
      ``swing_clearance_m`` (the swing spheres' lowest clearance while the leg was in SWING
      before its touchdown; None if it never swung), ``step_length_m`` (the new support ankle
      ahead of the old at the exchange; None without one) and ``speed_mps`` (the hip's mean
      speed along the ground over the step).
    """
    if traj.qpos is None or traj.leg_mode is None:
        raise BipedError("swing_steps needs a full trajectory (simulate(..., record='full')), not a fitness-only one")
    fc = contacts if contacts is not None else foot_contacts(traj, spec)
    terrain = terrain_of(traj.info)
    support = traj.support.astype(int)
    exchanges = (np.flatnonzero(np.diff(support)) + 1).tolist()
    out = []
    for number, (a, b) in enumerate(zip([0] + exchanges, exchanges + [len(support)]), start=1):
        sup = int(support[a])
        cols = [2 * (1 - sup), 2 * (1 - sup) + 1]
        ended = "exchange" if b < len(support) else "end"
        end = b + 1 if ended == "exchange" else b  # a heel strike can hand the support over at its first tick
        touch = fc.touching[a:end][:, cols].any(axis=1)
        runs = [(a + s, a + e) for s, e in _runs(touch)]
        contacts_ = [_contact_record(fc, traj, cols, s, e, sup, terrain, modes_at=min(s, b - 1)) for s, e in runs]
        touchdown = None
        if runs and (ended == "exchange" and fc.time[b] - fc.time[runs[-1][1] - 1] <= BOUNCE_GAP or runs[-1][1] == end):
            first = len(runs) - 1  # the landing, its bounces included
            while first > 0 and fc.time[runs[first][0]] - fc.time[runs[first - 1][1] - 1] <= BOUNCE_GAP \
                    and traj.leg_mode[runs[first - 1][0], 1 - sup] == LegMode.SWING:
                first -= 1
            touchdown = contacts_[first]
            runs = runs[:first + 1]
        swinging = np.flatnonzero(traj.leg_mode[a:b, 1 - sup] == LegMode.SWING)
        flight_end = runs[-1][0] if touchdown is not None else b
        modes = traj.leg_mode[a:b, sup]
        ready, released = np.flatnonzero(modes == LegMode.BALANCE), np.flatnonzero(modes == LegMode.RELEASED)
        heel, toe = 2 * sup, 2 * sup + 1
        support_dz = 0.0 if terrain is None else float(terrain.height(fc.x[a, toe]) - terrain.height(fc.x[a, heel]))
        swinging = a + swinging[a + swinging < flight_end]
        slide = 0.0  # how far a support sphere moved along the ground while it touched: a slip
        for k in (heel, toe):
            on = fc.touching[a:b, k]
            if on.any():
                xs = fc.x[a:b, k][on]
                slide = max(slide, float(xs.max() - xs.min()))
        out.append({
            "step": number,
            "swing": SIDES[1 - sup],
            "start_s": float(traj.time[a]),
            "duration_s": float(traj.time[b - 1] - traj.time[a]) + _tick(traj),
            "ended": ended,
            "ready_s": float(fc.time[a + ready[0]] - fc.time[a]) if ready.size else None,
            "release_s": float(fc.time[a + released[0]] - fc.time[a]) if released.size else None,
            "support_dz_m": support_dz,
            "support_slide_m": slide,
            "contacts": contacts_,
            "touchdown": touchdown,
            "swing_clearance_m": float(np.min(fc.clearance[swinging][:, cols])) if swinging.size else None,
            "step_length_m": float(fc.ankle_x[b, 1 - sup] - fc.ankle_x[b, sup]) if ended == "exchange" else None,
            "speed_mps": float((traj.qpos[b - 1, 0] - traj.qpos[a, 0]) / max(traj.time[b - 1] - traj.time[a], _tick(traj))),
        })  # fmt: skip
    return out
