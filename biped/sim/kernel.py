"""The per-tick work of an episode, compiled: measure, control, actuate, record.

:func:`episode_tick` is everything the simulation loop does between two
``mj_step`` calls: the planar geometry of both legs
(:func:`biped.robot.physics.leg_values`), the controller
(:func:`biped.control.tick.control_tick`), the motor torques into ``ctrl``,
and one row of the record.  It is compiled with numba (through
:mod:`biped._jit`), so the Python left per tick is two calls: this one and
``mj_step``.  Without numba the same code runs as plain Python.
"""

from __future__ import annotations

import math

from biped._jit import compiled, jitable
from biped.control import tick as T
from biped.control.fsm import FALLEN, leg_mode_code
from biped.robot.physics import leg_values

# --- one row of the record ----------------------------------------------------------
R_TIME = 0
R_QPOS = slice(1, 10)
R_QVEL = slice(10, 19)
R_TOUCH = slice(19, 23)  # heel right, toe right, heel left, toe left
R_TORQUE = slice(23, 27)  # ctrl order: hip right, ankle right, hip left, ankle left
R_SUPPORT = 27  # 0 right, 1 left (after this tick's transition)
R_SATURATED = 28
R_FILTERED = slice(29, 31)  # N, right, left
R_MODES = slice(31, 33)  # LegMode codes, right, left
R_COM = slice(33, 35)  # m, torso COM x and height
R_ANKLE_X = 35  # m, the support leg's ankle x
RECORD_SIZE = 36

# --- the geometry vector --------------------------------------------------------------
GEO_THIGH, GEO_SHANK, GEO_TORSO_HALF, GEO_SLOPE = 0, 1, 2, 3
GEO_RIGHT, GEO_LEFT = 4, 9  # each: qpos index of hip, knee, ankle; touch index of heel, toe
GEO_SIZE = 14

# --- status bits returned by episode_tick -----------------------------------------------
EXCHANGED = 1  # this tick's controller fired Support Exchange
FELL = 2  # the controller's Robot Falling fired
DIVERGED = 4  # the state (qpos, qvel) is not finite: nothing of this tick is recorded
BAD_TORQUE = 8  # with DIVERGED: the controller's torques are not finite; recorded (and set) as zero


@jitable
def leg_block(v):
    """The tick's per-leg measurement block (L_* order) from leg_values' fields."""
    # leg_values: hip, hip_rate, knee, knee_rate, ankle, ankle_rate, thigh, thigh_rate,
    #             leg, leg_rate, foot, foot_rate, ankle_x, ankle_z, heel_force, toe_force
    return v[6], v[7], v[2], v[10], v[8], v[9], v[4], v[5], v[14], v[15]


@compiled
def episode_tick(qpos, qvel, touch, time, st, p, geo, meas, rec, k, ctrl):
    """One control tick of an episode; returns the status bits.

    Args:
      qpos, qvel, touch: MjData's qpos, qvel and sensordata (read).
      time: MjData's time, s.
      st: the controller's memory (tick.S_*), updated in place.
      p: the controller's parameters (tick.P_*).
      geo: the geometry vector (GEO_*).
      meas: scratch space for the measurement vector, shape (22,).
      rec: the record, shape (n_ticks, RECORD_SIZE); row ``k`` is written.
      ctrl: MjData's ctrl, written.

    Returns:
      The status bits: EXCHANGED and FELL; DIVERGED alone if the state is
      not finite (then nothing is written); DIVERGED | BAD_TORQUE if the
      controller's torques are not finite (then ``rec[k]`` and ``ctrl`` hold
      zero torques).
    """
    x, z, pitch, pitch_rate = qpos[0], qpos[1], qpos[2], qvel[2]
    lt, ls, half, slope = geo[GEO_THIGH], geo[GEO_SHANK], geo[GEO_TORSO_HALF], geo[GEO_SLOPE]
    r = leg_values(
        qpos, qvel, touch, int(geo[GEO_RIGHT]), int(geo[GEO_RIGHT + 1]), int(geo[GEO_RIGHT + 2]),
        int(geo[GEO_RIGHT + 3]), int(geo[GEO_RIGHT + 4]), x, z, pitch, pitch_rate, lt, ls, slope,
    )  # fmt: skip
    l = leg_values(
        qpos, qvel, touch, int(geo[GEO_LEFT]), int(geo[GEO_LEFT + 1]), int(geo[GEO_LEFT + 2]),
        int(geo[GEO_LEFT + 3]), int(geo[GEO_LEFT + 4]), x, z, pitch, pitch_rate, lt, ls, slope,
    )  # fmt: skip
    for j in range(qpos.shape[0]):
        if not math.isfinite(qpos[j]):
            return DIVERGED
    for j in range(qvel.shape[0]):
        if not math.isfinite(qvel[j]):
            return DIVERGED
    com_x = x + half * math.sin(pitch)
    com_z = z + half * math.cos(pitch)
    meas[T.M_TORSO_PITCH] = pitch - slope
    meas[T.M_COM_Z] = com_z
    block_r, block_l = leg_block(r), leg_block(l)
    for j in range(10):
        meas[T.M_RIGHT + j] = block_r[j]
        meas[T.M_LEFT + j] = block_l[j]

    steps_before = st[T.S_STEPS]
    torques = T.control_tick(meas, st, p)
    status = 0
    # Gains near the float range give inf - inf = NaN, which clipping keeps.
    # MuJoCo would zero such a control and go on; the episode ends instead,
    # with this tick recorded at zero torque (the pose it diverged in).
    if not (math.isfinite(torques[0]) and math.isfinite(torques[1])
            and math.isfinite(torques[2]) and math.isfinite(torques[3])):  # fmt: skip
        torques = (0.0, 0.0, 0.0, 0.0)
        status = DIVERGED | BAD_TORQUE
    for j in range(4):
        ctrl[j] = torques[j]

    row = rec[k]
    row[R_TIME] = time
    for j in range(9):
        row[1 + j] = qpos[j]
        row[10 + j] = qvel[j]
    for j in range(4):
        row[19 + j] = touch[j]
        row[23 + j] = torques[j]
    support, phase = int(st[T.S_SUPPORT]), int(st[T.S_PHASE])
    row[R_SUPPORT] = support
    row[R_SATURATED] = st[T.S_SATURATED]
    row[29], row[30] = st[T.S_FORCE_RIGHT], st[T.S_FORCE_LEFT]
    row[31], row[32] = leg_mode_code(phase, support, 0), leg_mode_code(phase, support, 1)
    row[33], row[34] = com_x, com_z
    row[R_ANKLE_X] = r[12] if support == 0 else l[12]

    if st[T.S_STEPS] != steps_before:
        status |= EXCHANGED
    if phase == FALLEN:
        status |= FELL
    return status
