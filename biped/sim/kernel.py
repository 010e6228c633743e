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

from biped._jit import compiled
from biped.control import tick as T
from biped.control.fsm import FALLEN, leg_mode_code
from biped.control.layout import GEOMETRY, LEG_FROM_STATE, MEASUREMENT, RECORD, STATE
from biped.robot.physics import LegState, leg_values

# The arrays' layouts (biped.control.layout): offsets as compile-time constants.
R, G, M, S = RECORD.at, GEOMETRY.at, MEASUREMENT.at, STATE.at
RECORD_SIZE, GEO_SIZE = RECORD.size, GEOMETRY.size
_ANKLE_X = LegState._fields.index("ankle_x")  # in leg_values' fields

# --- status bits returned by episode_tick -----------------------------------------------
EXCHANGED = 1  # this tick's controller fired Support Exchange
FELL = 2  # the controller's Robot Falling fired
DIVERGED = 4  # the state (qpos, qvel) is not finite: nothing of this tick is recorded
BAD_TORQUE = 8  # with DIVERGED: the controller's torques are not finite; recorded (and set) as zero


@compiled
def episode_tick(qpos, qvel, touch, time, st, p, geo, meas, rec, k, ctrl):
    """One control tick of an episode; returns the status bits.

    Args:
      qpos, qvel, touch: MjData's qpos, qvel and sensordata (read).
      time: MjData's time, s.
      st: the controller's memory (layout STATE), updated in place.
      p: the controller's parameters (layout PARAMS).
      geo: the geometry vector (layout GEOMETRY).
      meas: scratch space for the measurement vector (layout MEASUREMENT).
      rec: the record, shape (n_ticks, RECORD.size); row ``k`` is written (layout RECORD).
      ctrl: MjData's ctrl, written.

    Returns:
      The status bits: EXCHANGED and FELL; DIVERGED alone if the state is
      not finite (then nothing is written); DIVERGED | BAD_TORQUE if the
      controller's torques are not finite (then ``rec[k]`` and ``ctrl`` hold
      zero torques).
    """
    x, z, pitch, pitch_rate = qpos[0], qpos[1], qpos[2], qvel[2]
    lt, ls, half, slope = geo[G.thigh], geo[G.shank], geo[G.torso_half], geo[G.slope]
    r = leg_values(
        qpos, qvel, touch, int(geo[G.right]), int(geo[G.right + 1]), int(geo[G.right + 2]),
        int(geo[G.right + 3]), int(geo[G.right + 4]), x, z, pitch, pitch_rate, lt, ls, slope,
    )  # fmt: skip
    l = leg_values(
        qpos, qvel, touch, int(geo[G.left]), int(geo[G.left + 1]), int(geo[G.left + 2]),
        int(geo[G.left + 3]), int(geo[G.left + 4]), x, z, pitch, pitch_rate, lt, ls, slope,
    )  # fmt: skip
    for j in range(qpos.shape[0]):
        if not math.isfinite(qpos[j]):
            return DIVERGED
    for j in range(qvel.shape[0]):
        if not math.isfinite(qvel[j]):
            return DIVERGED
    com_x = x + half * math.sin(pitch)
    com_z = z + half * math.cos(pitch)
    meas[M.torso_pitch] = pitch - slope
    meas[M.com_z] = com_z
    meas[M.torso_rate] = pitch_rate
    for j in range(len(LEG_FROM_STATE)):  # the tick's leg block, from leg_values' LegState fields
        meas[M.right + j] = r[LEG_FROM_STATE[j]]
        meas[M.left + j] = l[LEG_FROM_STATE[j]]

    steps_before = st[S.steps]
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
    row[R.time] = time
    for j in range(9):
        row[R.qpos + j] = qpos[j]
        row[R.qvel + j] = qvel[j]
    for j in range(4):
        row[R.touch + j] = touch[j]
        row[R.torque + j] = torques[j]
    support, phase = int(st[S.support]), int(st[S.phase])
    row[R.support] = support
    row[R.saturated] = st[S.saturated]
    row[R.filtered], row[R.filtered + 1] = st[S.force_right], st[S.force_left]
    row[R.modes], row[R.modes + 1] = leg_mode_code(phase, support, 0), leg_mode_code(phase, support, 1)
    row[R.com], row[R.com + 1] = com_x, com_z
    row[R.ankle_x] = r[_ANKLE_X] if support == 0 else l[_ANKLE_X]

    if st[S.steps] != steps_before:
        status |= EXCHANGED
    if phase == FALLEN:
        status |= FELL
    return status
