"""Named views of the simulation state: nothing else in biped indexes qpos.

:class:`Physics` wraps an ``MjModel``/``MjData`` pair and answers in the terms
the paper uses: hip, knee and ankle angles, the swing thigh's angle from the
vertical, the support leg's lean, the foot's pitch against the ground, the
torso COM, the foot contact forces.  :meth:`Physics.measure` returns all of
them at once as plain floats (the controller calls it every 3 ms, so it reads
each MuJoCo array once and does the planar geometry in Python).

Angle conventions (radians):

* joint angles are anatomical: hip flexion, knee flexion, ankle
  plantarflexion (toe down) positive;
* ``torso_pitch`` is the torso's forward lean from the true vertical;
* ``thigh`` is the thigh's angle from the true vertical, positive when the
  knee is in front of the hip;
* ``leg`` is the lean of the line from ankle to hip, positive when the hip is
  in front of the ankle (the support leg's inverted-pendulum angle);
* ``foot`` is the foot's pitch against the ground, positive toe down.

A slope is simulated by tilting gravity (the floor stays the model's z = 0
plane), so "true vertical" is the direction of gravity and x is distance
along the slope.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import mujoco
import numpy as np

from biped._jit import jitable
from biped.robot.mjcf import SIDES
from biped.robot.spec import RobotSpec


class LegState(NamedTuple):
    """One leg's measured state; angles in rad, rates in rad/s, forces in N, positions in m."""

    hip: float
    hip_rate: float
    knee: float
    knee_rate: float
    ankle: float
    ankle_rate: float
    thigh: float
    thigh_rate: float
    leg: float
    leg_rate: float
    foot: float
    foot_rate: float
    ankle_x: float
    ankle_z: float
    heel_force: float
    toe_force: float

    @property
    def force(self) -> float:
        """N, total normal contact force on the foot."""
        return self.heel_force + self.toe_force


class Measurement(NamedTuple):
    """The whole robot's measured state at ``time`` (s)."""

    time: float
    torso_pitch: float
    torso_rate: float
    com_x: float  # m, torso COM along the ground
    com_z: float  # m, torso COM above the ground
    right: LegState
    left: LegState

    def leg_state(self, side: str) -> LegState:
        return self.right if side == "right" else self.left


class Physics:
    """Named, read-only views of one simulation's state.

    Args:
      model: the compiled robot (from :func:`biped.robot.mjcf.build_model`).
      data: its MjData.
      spec: the RobotSpec the model was built from (for link lengths).
      slope: ground slope in rad, positive uphill.
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, spec: RobotSpec, slope: float = 0.0):
        self.model = model
        self.data = data
        self.spec = spec
        self.slope = float(slope)
        self._root = [model.jnt_qposadr[model.joint(name).id] for name in ("rootx", "rootz", "rooty")]
        if self._root != [0, 1, 2] or model.nq != model.nv:
            # measure() reads qpos and qvel at the same addresses: true while
            # every joint is a 1-dof slide or hinge.
            raise RuntimeError("the robot model must have only 1-dof joints, the root's first")
        self._joint_adr = {
            side: tuple(model.jnt_qposadr[model.joint(f"{j}_{side}").id] for j in ("hip", "knee", "ankle"))
            for side in SIDES
        }
        self._touch_adr = {
            side: tuple(model.sensor_adr[model.sensor(f"touch_{p}_{side}").id] for p in ("heel", "toe"))
            for side in SIDES
        }
        self.actuator_ids = {
            (joint, side): model.actuator(f"{joint}_{side}").id for side in SIDES for joint in ("hip", "ankle")
        }
        # Cached for measure(): views on MjData's memory and plain-float constants.
        self._qpos, self._qvel, self._touch = data.qpos, data.qvel, data.sensordata
        self._right_adr = self._joint_adr["right"] + self._touch_adr["right"]
        self._left_adr = self._joint_adr["left"] + self._touch_adr["left"]
        self._thigh_length, self._shank_length = spec.thigh_length, spec.shank_length
        self._torso_half_height = 0.5 * spec.torso_height
        self.raw: tuple[list, list, list] = ([], [], [])
        # qpos columns of the motor joints, and of the knees (for records)
        self.motor_qpos = [self._joint_adr[side][j] for side in SIDES for j in (0, 2)]  # hip, ankle per side
        self.knee_qpos = [self._joint_adr[side][1] for side in SIDES]

    # --- the hot path --------------------------------------------------------
    def measure(self) -> Measurement:
        """All measured quantities at the current state, as plain floats.

        Contact forces are those of the last physics step (MuJoCo computes
        sensors before it integrates); every angle and position is current.
        """
        qpos = self._qpos.tolist()
        qvel = self._qvel.tolist()
        touch = self._touch.tolist()
        self.raw = (qpos, qvel, touch)  # what this measurement was made from, for cheap logging
        x, z, pitch, pitch_rate = qpos[0], qpos[1], qpos[2], qvel[2]
        lt, ls, slope = self._thigh_length, self._shank_length, self.slope
        right = _new_tuple(LegState, leg_values(qpos, qvel, touch, *self._right_adr, x, z, pitch, pitch_rate, lt, ls, slope))
        left = _new_tuple(LegState, leg_values(qpos, qvel, touch, *self._left_adr, x, z, pitch, pitch_rate, lt, ls, slope))
        half = self._torso_half_height
        return _new_tuple(
            Measurement,
            (self.data.time, pitch - slope, pitch_rate, x + half * math.sin(pitch), z + half * math.cos(pitch), right, left),
        )

    def leg_indices(self, side: str) -> tuple[int, int, int, int, int]:
        """qpos indices of the leg's hip, knee, ankle, then touch indices of its heel, toe."""
        return self._right_adr if side == "right" else self._left_adr

    def angles(self, qpos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Torso pitch (N,) and both thighs' angles (N, 2; right, left) of a qpos record (N, 9).

        The same angles as :meth:`measure`'s ``torso_pitch`` and ``thigh``,
        for a whole recorded episode at once.
        """
        pitch = qpos[:, 2]
        hips = qpos[:, [self._joint_adr["right"][0], self._joint_adr["left"][0]]]
        return pitch - self.slope, hips - pitch[:, None] + self.slope

    # --- named accessors (for tests, analysis and plots) ---------------------
    def leg(self, side: str) -> LegState:
        return self.measure().leg_state(side)

    def hip_angle(self, side: str) -> float:
        return self.leg(side).hip

    def knee_angle(self, side: str) -> float:
        return self.leg(side).knee

    def ankle_angle(self, side: str) -> float:
        return self.leg(side).ankle

    def thigh_angle(self, side: str) -> float:
        return self.leg(side).thigh

    def leg_angle(self, side: str) -> float:
        return self.leg(side).leg

    def foot_pitch(self, side: str) -> float:
        return self.leg(side).foot

    def foot_force(self, side: str) -> float:
        return self.leg(side).force

    def ankle_x(self, side: str) -> float:
        return self.leg(side).ankle_x

    def torso_pitch(self) -> float:
        return self.measure().torso_pitch

    def torso_com(self) -> tuple[float, float]:
        m = self.measure()
        return m.com_x, m.com_z

    # --- writing the state ----------------------------------------------------
    def set_state(
        self,
        root: tuple[float, float, float],
        root_rate: tuple[float, float, float],
        joints: dict[tuple[str, str], tuple[float, float]],
    ) -> None:
        """Sets the generalised state.

        Args:
          root: hip x (m), hip z (m) and torso pitch (rad, forward lean) in the
            model frame (x along the ground).
          root_rate: their rates (m/s, m/s, rad/s).
          joints: ``(joint, side) -> (angle, rate)`` for joint in hip, knee,
            ankle (anatomical angles); joints not named are set to 0.
        """
        d = self.data
        d.qpos[:3] = root
        d.qvel[:3] = root_rate
        for side in SIDES:
            for joint, adr in zip(("hip", "knee", "ankle"), self._joint_adr[side]):
                angle, rate = joints.get((joint, side), (0.0, 0.0))
                d.qpos[adr] = angle
                d.qvel[adr] = rate

    # --- actuation -----------------------------------------------------------
    def set_torques(self, hip_right: float, ankle_right: float, hip_left: float, ankle_left: float) -> None:
        """Writes motor torques (N m; hip flexion and ankle plantarflexion positive)."""
        self.data.ctrl[:] = (hip_right, ankle_right, hip_left, ankle_left)


_new_tuple = tuple.__new__  # builds a NamedTuple without its Python-level __new__ (hot path)


@jitable
def leg_values(qpos, qvel, touch, ih, ik, ia, i_heel, i_toe, x, z, pitch, pitch_rate, lt, ls, slope):
    """One leg's LegState fields, in order, from the raw state (lists or arrays).

    Args:
      qpos, qvel, touch: the generalised state and the touch sensors.
      ih, ik, ia: qpos (= qvel) indices of the leg's hip, knee and ankle.
      i_heel, i_toe: touch indices of its heel and toe.
      x, z, pitch, pitch_rate: hip position (m), torso pitch (rad) and rate.
      lt, ls: thigh and shank lengths (m).
      slope: ground slope (rad).
    """
    hip, knee, ankle = qpos[ih], qpos[ik], qpos[ia]
    hip_rate, knee_rate, ankle_rate = qvel[ih], qvel[ik], qvel[ia]
    # forward angles of the down-pointing thigh and shank in the model frame
    bt = hip - pitch
    bt_rate = hip_rate - pitch_rate
    bs = bt - knee
    bs_rate = bt_rate - knee_rate
    st, ct, ss, cs = math.sin(bt), math.cos(bt), math.sin(bs), math.cos(bs)
    # hip -> ankle vector and its rate
    dx = lt * st + ls * ss
    dz = -(lt * ct + ls * cs)
    ddx = lt * ct * bt_rate + ls * cs * bs_rate
    ddz = lt * st * bt_rate + ls * ss * bs_rate
    # lean of the ankle -> hip line, atan2(-dx, -dz), and its rate
    lean = math.atan2(-dx, -dz)
    lean_rate = (dz * ddx - dx * ddz) / (dx * dx + dz * dz)
    return (
        hip, hip_rate, knee, knee_rate, ankle, ankle_rate,
        bt + slope, bt_rate, lean - slope, lean_rate, ankle - bs, ankle_rate - bs_rate,
        x + dx, z + dz, touch[i_heel], touch[i_toe],
    )  # fmt: skip


def actuator_order() -> tuple[tuple[str, str], ...]:
    """(joint, side) of each motor in ``ctrl`` order."""
    return tuple((joint, side) for side in SIDES for joint in ("hip", "ankle"))
