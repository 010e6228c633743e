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

With ``[controller] retraction`` on (beyond the paper, off by default), the
swing hip's setpoint moves back in RELEASE once ``retraction_delay`` s have
passed (:func:`~biped.control.laws.retraction`), tracked by
:func:`~biped.control.laws.swing_hip_tracking` instead of eq. (4).  With ``[controller] swing_timing``
on (beyond the paper, off by default), eq. (4)'s swing-speed setpoint ``omega_sp2`` moves with the
support leg's rotation rate (:func:`swing_speed`); with ``[controller] push_off_timing`` on, eq. (3)'s
gain ``kpo`` grows as the new support leg rotates slower than a reference (:func:`push_off_gain`); with
``[controller] loading_ankle`` on, the new support ankle, passive in LOADING in the paper's FSM, pushes its
leg forward while its foot is flat and the leg rotates slower than a reference (:func:`loading_ankle`), and
with ``[controller] loading_brake`` on it pushes the leg back while the leg rotates faster than another; with
``[controller] knee_hold`` on, the support hip's torque in LOADING is lowered in proportion to the support
knee's flexion (:func:`~biped.control.laws.knee_hold`).

The integral terms belong to roles (support hip, swing hip, swing ankle), so
an integrator starts from zero whenever a joint takes a new role: both hips
at Support Exchange, the old support ankle when it starts swinging.
"""

from __future__ import annotations

from biped._jit import jitable

from biped.control import events as ev
from biped.control import laws
from biped.control.fsm import BALANCE, FALLEN, LOADING, RELEASE, next_phase
from biped.control.layout import LEG, MEASUREMENT, PARAMS, STATE

# The arrays' layouts (biped.control.layout): offsets as compile-time constants.
M, L, S, P = MEASUREMENT.at, LEG.at, STATE.at, PARAMS.at
MEASUREMENT_SIZE, STATE_SIZE, PARAMS_SIZE = MEASUREMENT.size, STATE.size, PARAMS.size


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
    With ``[controller] mirror_step`` on (beyond the paper, off by default) the angle is then capped by the
    support leg's lean while it turns slowly (:func:`~biped.control.laws.mirror_step`).
    """
    theta = p[P.theta_sp2]
    if p[P.balance] > 0.0:
        theta = laws.balance_feedback(
            theta, meas[sup + L.leg], meas[sup + L.leg_rate], p[P.leg_length], p[P.balance_cd], p[P.balance_cv]
        )
    if p[P.mirror_step] > 0.0:  # mirror_step: beyond the paper, off by default
        theta = laws.mirror_step(
            theta, meas[sup + L.leg], meas[sup + L.leg_rate], p[P.mirror_step_gain], p[P.mirror_step_offset],
            p[P.mirror_step_ref],
        )  # fmt: skip
    return theta


@jitable
def swing_speed(meas, sup: int, p) -> float:
    """Law (4)'s swing-speed setpoint (rad/s): omega_sp2, moved by the swing timing when it is on.

    ``[controller] swing_timing`` (beyond the paper, off by default): ``omega_sp2 + swing_timing_gain
    (rate - swing_timing_ref)`` (``swing_timing_gain_below`` below the reference), the rate the support
    leg's (:func:`~biped.control.laws.stance_rate`).
    """
    if p[P.swing_timing] > 0.0:
        rate = laws.stance_rate(meas[sup + L.leg], meas[sup + L.leg_rate], p[P.swing_timing] > 1.5, p[P.g_over_l])
        return laws.swing_timing(
            p[P.omega_sp2], rate, p[P.swing_timing_gain], p[P.swing_timing_gain_below], p[P.swing_timing_ref]
        )
    return p[P.omega_sp2]


@jitable
def push_off_gain(meas, sup: int, p) -> float:
    """Law (3)'s gain (N m/rad): kpo, moved by the push-off timing when it is on.

    ``[controller] push_off_timing`` (beyond the paper, off by default): ``kpo (1 + push_off_timing_gain
    max(push_off_timing_ref - rate, 0))``, held at 0 or more, the rate the new support leg's lean rate
    (:func:`~biped.control.laws.push_off_gain`).
    """
    if p[P.push_off_timing] > 0.0:
        return laws.push_off_gain(p[P.kpo], meas[sup + L.leg_rate], p[P.push_off_timing_gain], p[P.push_off_timing_ref])
    return p[P.kpo]


@jitable
def support_ankle_bounds(meas, sup: int, p) -> tuple[float, float]:
    """The support ankle's motor bounds (dorsi, plantar) in N m: the constant limits, and with the "load" bound
    (``[controller] support_ankle_bound``) those that keep the centre of pressure on the sole (:func:`tipping_bounds`)."""
    dorsi, plantar = p[P.dorsi], p[P.plantar]
    if p[P.load_bound] > 0.0:
        dorsi, plantar = tipping_bounds(
            meas[sup + L.heel_force] + meas[sup + L.toe_force], meas[sup + L.ankle], meas[sup + L.ankle_rate],
            dorsi, plantar, p[P.cop_margin], p[P.toe_lever], p[P.heel_lever],
            p[P.ankle_stiffness], p[P.ankle_damping],
        )  # fmt: skip
    return dorsi, plantar


@jitable
def loading_ankle(meas, sup: int, p, steps: int) -> tuple[float, bool]:
    """The new support ankle's torque in LOADING (N m) and whether a bound clipped it.

    ``[controller] loading_ankle`` and ``loading_brake`` (beyond the paper, off by default: the ankle is passive,
    0): while the support foot is flat (heel and toe above the contact threshold), the sum of
    :func:`~biped.control.laws.loading_ankle` and :func:`~biped.control.laws.loading_brake` (each while on) on the
    support leg's lean rate, bounded as eq. (1)'s (:func:`support_ankle_bounds`); 0 while it is not.  The brake
    acts once ``steps`` (the walk's support exchanges so far) has reached ``loading_brake_from``.
    """
    if meas[sup + L.heel_force] > p[P.contact] and meas[sup + L.toe_force] > p[P.contact]:
        rate = meas[sup + L.leg_rate]
        torque = 0.0
        if p[P.loading_ankle] > 0.0:
            torque += laws.loading_ankle(rate, p[P.loading_ankle_gain], p[P.loading_ankle_ref])
        if p[P.loading_brake] > 0.0 and steps >= p[P.loading_brake_from]:
            torque += laws.loading_brake(rate, p[P.loading_brake_gain], p[P.loading_brake_ref])
        dorsi, plantar = support_ankle_bounds(meas, sup, p)
        return clip(torque, -dorsi, plantar), torque < -dorsi or torque > plantar
    return 0.0, False


@jitable
def swing_ankle(meas, swg: int, st, p, dt: float) -> tuple[float, float]:
    """Law (2) on the swing foot (``swg``: where its block starts in ``meas``): (torque N m, new integral).

    With ``[controller] swing_foot_pitch`` (beyond the paper, 0 by default) the foot is held at that
    pitch instead of parallel (:func:`~biped.control.laws.swing_ankle_pitched`); at 0 the paper's law
    itself runs, bit for bit.
    """
    if p[P.swing_pitch] != 0.0:
        return laws.swing_ankle_pitched(
            meas[swg + L.foot], st[S.i_swing_ankle], p[P.kp1], p[P.ki1], p[P.swing_pitch], dt
        )
    return laws.swing_ankle(meas[swg + L.foot], st[S.i_swing_ankle], p[P.kp1], p[P.ki1], dt)


@jitable
def control_tick(meas, st, p) -> tuple[float, float, float, float]:
    """One control period: events -> FSM -> laws -> torques.

    Args:
      meas: the measurement vector (layout MEASUREMENT).
      st: the controller's memory (layout STATE), updated in place.
      p: the parameters (layout PARAMS).

    Returns:
      Motor torques (N m) in ``ctrl`` order: hip right, ankle right, hip left, ankle left.
    """
    dt = p[P.dt]
    force_right = meas[M.right + L.heel_force] + meas[M.right + L.toe_force]
    force_left = meas[M.left + L.heel_force] + meas[M.left + L.toe_force]
    st[S.force_right] += p[P.alpha] * (force_right - st[S.force_right])
    st[S.force_left] += p[P.alpha] * (force_left - st[S.force_left])
    st[S.airborne] = 0.0 if force_right + force_left > p[P.contact] else st[S.airborne] + dt

    # --- events, and the FSM transition they cause ---------------------------------
    phase, support, steps = int(st[S.phase]), int(st[S.support]), int(st[S.steps])
    if phase == FALLEN:
        st[S.saturated] = 0.0
        return 0.0, 0.0, 0.0, 0.0
    if phase == RELEASE and p[P.retraction] > 0.0:  # retraction's clock: s since the swing leg became ready
        st[S.release_time] += dt
    sup = M.right if support == 0 else M.left
    swg = M.left if support == 0 else M.right
    f_sup = st[S.force_right] if support == 0 else st[S.force_left]
    f_swg = st[S.force_left] if support == 0 else st[S.force_right]
    falling = ev.robot_falling(meas[M.com_z], st[S.airborne], p[P.fall_height], p[P.max_airborne])
    # Each event is evaluated only in the phase that can use it; the others
    # cannot change the state (see next_phase).
    exchange = phase != LOADING and ev.support_exchange(f_sup, f_swg)
    ready = phase == LOADING and ev.support_ready(
        meas[sup + L.heel_force], meas[sup + L.toe_force], meas[sup + L.leg], p[P.contact], p[P.lean_tol]
    )
    swing_ready = (
        phase == BALANCE
        and ev.gait_angle_reached(meas[swg + L.thigh], gait_angle(meas, sup, p))
        and ev.knee_stretched(meas[swg + L.knee], p[P.knee_tol])
    )
    if falling or exchange or ready or swing_ready:
        new_phase, new_support, steps = next_phase(phase, support, steps, exchange, ready, swing_ready, falling)
        if new_support != support:  # Support Exchange: both hips take new roles
            if p[P.torso_carry] == 0.0:  # torso_integral "walk": the torso's integral is the torso's, kept
                st[S.i_support_hip] = 0.0
            st[S.i_swing_hip] = 0.0
        if new_phase == BALANCE and phase == LOADING:  # the push-off ankle starts swinging
            st[S.i_swing_ankle] = 0.0
        if new_phase == RELEASE and p[P.retraction] > 0.0:  # the swing leg is ready: retraction's clock starts
            st[S.release_time] = 0.0
        phase, support = new_phase, new_support
        st[S.phase], st[S.support], st[S.steps] = phase, support, steps
        if phase == FALLEN:
            st[S.saturated] = 0.0
            return 0.0, 0.0, 0.0, 0.0
        sup = M.right if support == 0 else M.left
        swg = M.left if support == 0 else M.right

    # --- the laws --------------------------------------------------------------------
    tipping = False
    if p[P.torso_kd] != 0.0:  # torso_damping: beyond the paper, off by default (the paper's law below)
        hip_sup, st[S.i_support_hip] = laws.support_hip_damped(
            meas[M.torso_pitch], meas[M.torso_rate], st[S.i_support_hip], p[P.kp3], p[P.ki3], p[P.torso_kd],
            p[P.theta_sp3], dt,
        )  # fmt: skip
    else:
        hip_sup, st[S.i_support_hip] = laws.support_hip(
            meas[M.torso_pitch], st[S.i_support_hip], p[P.kp3], p[P.ki3], p[P.theta_sp3], dt
        )
    if phase == RELEASE and p[P.retraction] > 0.0 and st[S.release_time] > p[P.retraction_delay]:
        # retraction: beyond the paper, off by default; law (4) below until the onset
        setpoint, setpoint_rate = laws.retraction(
            gait_angle(meas, sup, p), st[S.release_time], p[P.retraction_delay], p[P.retraction_rate]
        )
        hip_swg, st[S.i_swing_hip] = laws.swing_hip_tracking(
            meas[swg + L.thigh], meas[swg + L.thigh_rate], st[S.i_swing_hip],
            p[P.kp2], p[P.ki2], p[P.kw2], setpoint, setpoint_rate, dt,
        )  # fmt: skip
    else:
        hip_swg, st[S.i_swing_hip] = laws.swing_hip(
            meas[swg + L.thigh], meas[swg + L.thigh_rate], st[S.i_swing_hip],
            p[P.kp2], p[P.ki2], p[P.kw2], gait_angle(meas, sup, p), swing_speed(meas, sup, p), dt,
        )  # fmt: skip
    if p[P.knee_hold] > 0.0 and (phase == LOADING or p[P.knee_hold] > 1.0):
        # knee_hold: beyond the paper, off by default; "loading" (1) in LOADING, "support" (2) in every support phase
        hip_sup = laws.knee_hold(hip_sup, meas[sup + L.knee], p[P.knee_hold_gain], p[P.knee_hold_threshold])
    if phase == LOADING:
        ankle_sup = 0.0  # landing: passive until Support Ready (the paper's)
        if p[P.loading_ankle] > 0.0 or p[P.loading_brake] > 0.0:  # beyond the paper, off by default
            ankle_sup, tipping = loading_ankle(meas, sup, p, steps)
        if p[P.push_off_toe_off] > 0.0 and meas[swg + L.heel_force] + meas[swg + L.toe_force] <= p[P.contact]:
            # push_off_end "toe-off" (beyond the paper, off by default): nothing to push against in the air
            ankle_swg, st[S.i_swing_ankle] = swing_ankle(meas, swg, st, p, dt)
        else:
            ankle_swg = laws.push_off(meas[sup + L.leg], push_off_gain(meas, sup, p))
    else:
        if phase == BALANCE:
            ankle_sup = laws.support_ankle(meas[sup + L.leg], meas[sup + L.leg_rate], p[P.ka1], p[P.kw1])
            dorsi, plantar = support_ankle_bounds(meas, sup, p)
            # Clipped only if the command lies beyond a bound: a bound of 0 (a foot
            # without load) does not clip a command of 0.
            tipping = ankle_sup < -dorsi or ankle_sup > plantar
            ankle_sup = clip(ankle_sup, -dorsi, plantar)
        else:
            ankle_sup = 0.0  # released: the robot falls forward onto the swing foot
        ankle_swg, st[S.i_swing_ankle] = swing_ankle(meas, swg, st, p, dt)

    hip_limit, ankle_limit = p[P.hip_limit], p[P.ankle_limit]
    # A torque is clipped if it lies beyond its limit (a NaN counts too); one
    # exactly at the limit, 0 at a limit of 0 included, passes unchanged.
    saturated = (
        tipping
        or not -hip_limit <= hip_sup <= hip_limit
        or not -hip_limit <= hip_swg <= hip_limit
        or not -ankle_limit <= ankle_sup <= ankle_limit
        or not -ankle_limit <= ankle_swg <= ankle_limit
    )
    st[S.saturated] = 1.0 if saturated else 0.0
    hip_sup = clip(hip_sup, -hip_limit, hip_limit)
    hip_swg = clip(hip_swg, -hip_limit, hip_limit)
    ankle_sup = clip(ankle_sup, -ankle_limit, ankle_limit)
    ankle_swg = clip(ankle_swg, -ankle_limit, ankle_limit)
    if support == 0:
        return hip_sup, ankle_sup, hip_swg, ankle_swg
    return hip_swg, ankle_swg, hip_sup, ankle_sup

