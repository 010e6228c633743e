"""The control tick on plain arrays: one implementation, run by Python or compiled.

:func:`control_tick` is the whole controller of section III for one control
period: it filters the foot forces, evaluates the paper's events, steps the
FSM and applies the laws (1)-(5), reading the measurement from a flat array
and keeping its memory in another.  It is written in the subset of Python
that numba compiles (numbers, arrays, tuples), and calls the same
:mod:`~biped.control.laws`, :mod:`~biped.control.events` and
:func:`~biped.control.fsm.next_phase` functions as everything else, so

* :class:`biped.control.Controller` runs it as ordinary Python, one tick at a
  time, for anyone who wants to inspect or test the controller;
* the simulation loop (:mod:`biped.sim.kernel`) runs it compiled, which is
  what makes an evaluation cost little more than the physics.

Both give bit-identical torques (tests/test_kernel.py checks it).

Which law drives which joint follows from the FSM phase alone:

=========  =====================  ==========================
phase      support leg            other leg
=========  =====================  ==========================
LOADING    hip eq. (5), ankle 0   hip eq. (4), ankle eq. (3)
BALANCE    hip eq. (5), eq. (1)   hip eq. (4), ankle eq. (2)
RELEASE    hip eq. (5), ankle 0   hip eq. (4), ankle eq. (2)
FALLEN     all torques 0
=========  =====================  ==========================

The integral terms belong to roles (support hip, swing hip, swing ankle), so
an integrator starts from zero whenever a joint takes a new role: both hips
at Support Exchange, the old support ankle when it starts swinging.
"""

from __future__ import annotations

from biped._jit import jitable

from biped.control import events as ev
from biped.control import laws
from biped.control.fsm import BALANCE, FALLEN, LOADING, next_phase

# --- the measurement vector ---------------------------------------------------------
M_TORSO_PITCH, M_COM_Z = 0, 1  # rad, m
M_RIGHT, M_LEFT = 2, 12  # where each leg's block starts
# within a leg's block (see biped.robot.physics.LegState for the meaning)
L_THIGH, L_THIGH_RATE, L_KNEE, L_FOOT, L_LEG, L_LEG_RATE, L_ANKLE, L_ANKLE_RATE, L_HEEL, L_TOE = range(10)
MEASUREMENT_SIZE = 22

# --- the controller's memory ---------------------------------------------------------
S_SUPPORT, S_PHASE, S_STEPS = 0, 1, 2  # 0 right / 1 left, fsm code, count
S_FORCE_RIGHT, S_FORCE_LEFT = 3, 4  # N, filtered foot forces
S_I_SUPPORT_HIP, S_I_SWING_HIP, S_I_SWING_ANKLE = 5, 6, 7  # rad s, error integrals
S_AIRBORNE = 8  # s since a foot last touched the ground
S_SATURATED = 9  # 1.0 if the last tick clipped a torque
STATE_SIZE = 10

# --- the parameters ------------------------------------------------------------------
# 0..12: the 13 gains in Table II order (biped.control.gains.NAMES)
G_KP1, G_KI1, G_KA1, G_KW1, G_KW2, G_KP2, G_KI2, G_THETA_SP2, G_OMEGA_SP2, G_KP3, G_KI3, G_THETA_SP3, G_KPO = range(13)
P_DT, P_ALPHA, P_CONTACT, P_LEAN_TOL, P_KNEE_TOL, P_FALL_HEIGHT, P_MAX_AIRBORNE = range(13, 20)
P_DORSI, P_PLANTAR, P_LOAD_BOUND, P_COP_MARGIN, P_HIP_LIMIT, P_ANKLE_LIMIT = range(20, 26)
P_TOE_LEVER, P_HEEL_LEVER, P_ANKLE_STIFFNESS, P_ANKLE_DAMPING = range(26, 30)
# beyond the paper: balance feedback on the swing hip's gait angle (laws.balance_feedback)
P_BALANCE, P_BALANCE_CD, P_BALANCE_CV, P_LEG_LENGTH = range(30, 34)  # 1.0 on / 0.0 off, rad/m, rad s/m, m
PARAMS_SIZE = 34


@jitable
def clip(value: float, low: float, high: float) -> float:
    return low if value < low else high if value > high else value


@jitable
def tipping_bounds(
    load: float,
    ankle: float,
    ankle_rate: float,
    dorsi: float,
    plantar: float,
    margin: float,
    toe_lever: float,
    heel_lever: float,
    stiffness: float,
    damping: float,
) -> tuple[float, float]:
    """The support ankle's motor bounds that keep the centre of pressure on the sole.

    The foot stays flat while the total ankle torque on it (motor plus the
    ankle's spring and damper) is below ``margin`` times the foot's ``load``
    (N) times the lever to the toe (plantarflexion) or heel (dorsiflexion),
    in m.  Returns ``(dorsi, plantar)``, never above the constant limits given
    and never below zero.
    """
    passive = -stiffness * ankle - damping * ankle_rate  # plantarflexion positive
    plantar = min(plantar, max(0.0, margin * load * toe_lever - passive))
    dorsi = min(dorsi, max(0.0, margin * load * heel_lever + passive))
    return dorsi, plantar


@jitable
def gait_angle(meas, sup: int, p) -> float:
    """The swing hip's gait angle (rad): theta_sp2, moved by the balance feedback when it is on.

    ``sup`` is where the support leg's block starts in ``meas``.  Both the
    swing-hip law (4) and the gait-angle half of the swing leg's readiness
    event use this angle, so with the feedback on the support ankle is
    released once the swing thigh reaches the angle it is driven to (with
    the nominal angle instead, a target moved back could never be reached,
    and one moved forward would release the robot before its foot is there).
    """
    if p[P_BALANCE] > 0.0:
        return laws.balance_feedback(
            p[G_THETA_SP2], meas[sup + L_LEG], meas[sup + L_LEG_RATE], p[P_LEG_LENGTH], p[P_BALANCE_CD], p[P_BALANCE_CV]
        )
    return p[G_THETA_SP2]


@jitable
def control_tick(meas, st, p) -> tuple[float, float, float, float]:
    """One control period: events -> FSM -> laws -> torques.

    Args:
      meas: the measurement vector, shape (22,) (M_* and L_* offsets).
      st: the controller's memory, shape (10,), updated in place.
      p: the parameters, shape (30,).

    Returns:
      Motor torques (N m) in ``ctrl`` order: hip right, ankle right, hip left, ankle left.
    """
    dt = p[P_DT]
    force_right = meas[M_RIGHT + L_HEEL] + meas[M_RIGHT + L_TOE]
    force_left = meas[M_LEFT + L_HEEL] + meas[M_LEFT + L_TOE]
    st[S_FORCE_RIGHT] += p[P_ALPHA] * (force_right - st[S_FORCE_RIGHT])
    st[S_FORCE_LEFT] += p[P_ALPHA] * (force_left - st[S_FORCE_LEFT])
    st[S_AIRBORNE] = 0.0 if force_right + force_left > p[P_CONTACT] else st[S_AIRBORNE] + dt

    # --- events, and the FSM transition they cause ---------------------------------
    phase, support, steps = int(st[S_PHASE]), int(st[S_SUPPORT]), int(st[S_STEPS])
    if phase == FALLEN:
        st[S_SATURATED] = 0.0
        return 0.0, 0.0, 0.0, 0.0
    sup = M_RIGHT if support == 0 else M_LEFT
    swg = M_LEFT if support == 0 else M_RIGHT
    f_sup = st[S_FORCE_RIGHT] if support == 0 else st[S_FORCE_LEFT]
    f_swg = st[S_FORCE_LEFT] if support == 0 else st[S_FORCE_RIGHT]
    falling = ev.robot_falling(meas[M_COM_Z], st[S_AIRBORNE], p[P_FALL_HEIGHT], p[P_MAX_AIRBORNE])
    # Each event is evaluated only in the phase that can use it; the others
    # cannot change the state (see next_phase).
    exchange = phase != LOADING and ev.support_exchange(f_sup, f_swg)
    ready = phase == LOADING and ev.support_ready(
        meas[sup + L_HEEL], meas[sup + L_TOE], meas[sup + L_LEG], p[P_CONTACT], p[P_LEAN_TOL]
    )
    swing_ready = (
        phase == BALANCE
        and ev.gait_angle_reached(meas[swg + L_THIGH], gait_angle(meas, sup, p))
        and ev.knee_stretched(meas[swg + L_KNEE], p[P_KNEE_TOL])
    )
    if falling or exchange or ready or swing_ready:
        new_phase, new_support, steps = next_phase(phase, support, steps, exchange, ready, swing_ready, falling)
        if new_support != support:  # Support Exchange: both hips take new roles
            st[S_I_SUPPORT_HIP] = 0.0
            st[S_I_SWING_HIP] = 0.0
        if new_phase == BALANCE and phase == LOADING:  # the push-off ankle starts swinging
            st[S_I_SWING_ANKLE] = 0.0
        phase, support = new_phase, new_support
        st[S_PHASE], st[S_SUPPORT], st[S_STEPS] = phase, support, steps
        if phase == FALLEN:
            st[S_SATURATED] = 0.0
            return 0.0, 0.0, 0.0, 0.0
        sup = M_RIGHT if support == 0 else M_LEFT
        swg = M_LEFT if support == 0 else M_RIGHT

    # --- the laws --------------------------------------------------------------------
    tipping = False
    hip_sup, st[S_I_SUPPORT_HIP] = laws.support_hip(
        meas[M_TORSO_PITCH], st[S_I_SUPPORT_HIP], p[G_KP3], p[G_KI3], p[G_THETA_SP3], dt
    )
    hip_swg, st[S_I_SWING_HIP] = laws.swing_hip(
        meas[swg + L_THIGH], meas[swg + L_THIGH_RATE], st[S_I_SWING_HIP],
        p[G_KP2], p[G_KI2], p[G_KW2], gait_angle(meas, sup, p), p[G_OMEGA_SP2], dt,
    )  # fmt: skip
    if phase == LOADING:
        ankle_sup = 0.0  # landing: passive until Support Ready
        ankle_swg = laws.push_off(meas[sup + L_LEG], p[G_KPO])
    else:
        if phase == BALANCE:
            ankle_sup = laws.support_ankle(meas[sup + L_LEG], meas[sup + L_LEG_RATE], p[G_KA1], p[G_KW1])
            dorsi, plantar = p[P_DORSI], p[P_PLANTAR]
            if p[P_LOAD_BOUND] > 0.0:
                dorsi, plantar = tipping_bounds(
                    meas[sup + L_HEEL] + meas[sup + L_TOE], meas[sup + L_ANKLE], meas[sup + L_ANKLE_RATE],
                    dorsi, plantar, p[P_COP_MARGIN], p[P_TOE_LEVER], p[P_HEEL_LEVER],
                    p[P_ANKLE_STIFFNESS], p[P_ANKLE_DAMPING],
                )  # fmt: skip
            tipping = ankle_sup <= -dorsi or ankle_sup >= plantar
            ankle_sup = clip(ankle_sup, -dorsi, plantar)
        else:
            ankle_sup = 0.0  # released: the robot falls forward onto the swing foot
        ankle_swg, st[S_I_SWING_ANKLE] = laws.swing_ankle(
            meas[swg + L_FOOT], st[S_I_SWING_ANKLE], p[G_KP1], p[G_KI1], dt
        )

    hip_limit, ankle_limit = p[P_HIP_LIMIT], p[P_ANKLE_LIMIT]
    saturated = (
        tipping
        or not -hip_limit < hip_sup < hip_limit
        or not -hip_limit < hip_swg < hip_limit
        or not -ankle_limit < ankle_sup < ankle_limit
        or not -ankle_limit < ankle_swg < ankle_limit
    )
    st[S_SATURATED] = 1.0 if saturated else 0.0
    hip_sup = clip(hip_sup, -hip_limit, hip_limit)
    hip_swg = clip(hip_swg, -hip_limit, hip_limit)
    ankle_sup = clip(ankle_sup, -ankle_limit, ankle_limit)
    ankle_swg = clip(ankle_swg, -ankle_limit, ankle_limit)
    if support == 0:
        return hip_sup, ankle_sup, hip_swg, ankle_swg
    return hip_swg, ankle_swg, hip_sup, ankle_sup

