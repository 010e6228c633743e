"""The paper's control laws, equations (1) to (5), one function each.

Each law is written as in the paper, ``k (setpoint - theta)``, on an angle
``theta`` measured so that a positive torque increases it.  The comment on
each function says which physical angle that is (the paper does not, so each
is an interpretation, chosen as stated).  Torques are joint torques in N m:
hip flexion and ankle plantarflexion (toe down) positive.

Integral terms are discrete: ``integral`` is the running integral of the
error in rad s; each call returns the updated integral, which the controller
resets to 0 whenever the joint changes role.
"""

from __future__ import annotations

import math

from biped._jit import jitable


@jitable
def support_ankle(leg: float, leg_rate: float, ka1: float, kw1: float) -> float:
    """Eq. (1): the support ankle holds its leg vertical as an inverted pendulum.

    ``theta_ankle`` is the lean of the ankle-to-hip line, taken positive
    *backwards* (hip behind the ankle), because a plantarflexion torque on a
    planted foot pushes the leg backwards.  The ankle-to-hip line rather than
    the shank is used so a bent knee does not bias the pendulum angle.

    Args:
      leg: the support leg's forward lean (rad, hip in front of ankle > 0).
      leg_rate: its rate (rad/s).

    Returns:
      Ankle plantarflexion torque (N m), before the tipping bounds.
    """
    theta, omega = -leg, -leg_rate
    return ka1 * (0.0 - theta) + kw1 * (0.0 - omega)


@jitable
def swing_ankle(foot: float, integral: float, kp1: float, ki1: float, dt: float) -> tuple[float, float]:
    """Eq. (2): the swing ankle keeps the foot parallel to the ground (PI).

    ``theta_foot`` is the foot's pitch against the ground, toe down positive,
    which a plantarflexion torque increases on a foot in the air.

    Returns:
      (ankle torque in N m, updated integral of the error in rad s).
    """
    error = 0.0 - foot
    integral += error * dt
    return kp1 * error + ki1 * integral, integral


@jitable
def swing_ankle_pitched(
    foot: float, integral: float, kp1: float, ki1: float, setpoint: float, dt: float
) -> tuple[float, float]:
    """Beyond the paper: eq. (2) holding the swing foot at ``setpoint`` instead of parallel to the ground.

    ``tau = kp1 e + ki1 I``, ``e = setpoint - foot`` (``[controller] swing_foot_pitch``, rad in the
    foot angle's sense, toe down positive: a negative setpoint lifts the toe, so a toe skimming the
    ground clears a patch higher than the one it left).  With ``setpoint`` 0 it is eq. (2); the
    tick calls :func:`swing_ankle` then, so the paper's law stays bit for bit.

    Returns:
      (ankle torque in N m, updated integral of the error in rad s).
    """
    error = setpoint - foot
    integral += error * dt
    return kp1 * error + ki1 * integral, integral


@jitable
def push_off(new_support_leg: float, kpo: float) -> float:
    """Eq. (3): the previous support ankle pushes its toe to the ground.

    ``theta_ankle^support`` is the *new* support leg's angle in the sense of
    eq. (1) (positive while its hip is still behind its ankle), so the push is
    strongest at heel strike and fades to zero as the new support leg reaches
    vertical; it never pulls (no negative push).

    Args:
      new_support_leg: the new support leg's forward lean (rad).

    Returns:
      Plantarflexion torque (N m) for the previous support ankle.
    """
    theta = -new_support_leg
    return kpo * max(theta, 0.0)


@jitable
def swing_hip(
    thigh: float,
    thigh_rate: float,
    integral: float,
    kp2: float,
    ki2: float,
    kw2: float,
    theta_sp2: float,
    omega_sp2: float,
    dt: float,
) -> tuple[float, float]:
    """Eq. (4): the swing hip drives the thigh to the gait angle (PI + speed).

    ``theta_hip`` is the swing thigh's angle from the vertical, positive
    forward (a hip flexion torque swings it forward).  Below the gait angle the
    speed term accelerates the thigh towards ``omega_sp2``; at or past it the
    speed term brakes it towards zero.

    Returns:
      (hip flexion torque in N m, updated integral of the error in rad s).
    """
    error = theta_sp2 - thigh
    integral += error * dt
    speed_setpoint = omega_sp2 if thigh < theta_sp2 else 0.0
    return kp2 * error + ki2 * integral + kw2 * (speed_setpoint - thigh_rate), integral


@jitable
def support_hip(
    torso_pitch: float, integral: float, kp3: float, ki3: float, theta_sp3: float, dt: float
) -> tuple[float, float]:
    """Eq. (5): the support hip sets the torso's azimuth (PI).

    ``theta_hip`` is the torso's forward lean from the vertical: with the
    support leg planted, a hip flexion torque tips the torso forward.

    Returns:
      (hip flexion torque in N m, updated integral of the error in rad s).
    """
    error = theta_sp3 - torso_pitch
    integral += error * dt
    return kp3 * error + ki3 * integral, integral


@jitable
def support_hip_damped(
    torso_pitch: float, torso_rate: float, integral: float, kp3: float, ki3: float, kd3: float, theta_sp3: float,
    dt: float,
) -> tuple[float, float]:
    """Beyond the paper: eq. (5) with a torso-rate damping term (PID on the torso's azimuth).

    ``tau = kp3 e + ki3 I + kd3 (0 - torso_rate)``, ``e = theta_sp3 - torso_pitch``: the torso's only
    damping in the paper's law is the hip's passive damper; ``kd3`` (``[controller] torso_damping``)
    brakes the torso's pitch rate whichever way it turns, as a push does.

    Args:
      torso_rate: the torso pitch's rate (rad/s, forward positive).
      kd3: N m s/rad, the damping gain.

    Returns:
      (hip flexion torque in N m, updated integral of the error in rad s).
    """
    torque, integral = support_hip(torso_pitch, integral, kp3, ki3, theta_sp3, dt)
    return torque - kd3 * torso_rate, integral


@jitable
def balance_feedback(
    theta_sp2: float, support_leg: float, support_leg_rate: float, leg_length: float, cd: float, cv: float
) -> float:
    """Beyond the paper: the swing hip's gait angle moved by SIMBICON-style balance feedback.

    ``theta_sp2_eff = theta_sp2 + cd d + cv v`` (Yin, Loken and van de Panne,
    SIMBICON, 2007), with ``d`` the hip's horizontal distance ahead of the
    support ankle and ``v`` its forward speed: a robot that is ahead of its
    foot or fast places the next foot further forward, which brakes it; one
    that is behind or slow takes a shorter step.  ``d`` and ``v`` are taken
    from the support leg's lean as a straight leg of ``leg_length`` (m):
    ``d = L sin(lean)``, ``v = L cos(lean) lean_rate`` (the support knee is
    held straight by the kneecap through most of stance).

    Args:
      theta_sp2: the learned gait angle (rad).
      support_leg, support_leg_rate: the support leg's forward lean (rad) and rate (rad/s).
      leg_length: m, hip to ankle with the knee straight.
      cd: rad/m, the gain on the hip's distance ahead of the ankle.
      cv: rad/(m/s), the gain on its forward speed.

    Returns:
      The effective gait angle (rad).
    """
    d = leg_length * math.sin(support_leg)
    v = leg_length * math.cos(support_leg) * support_leg_rate
    return theta_sp2 + cd * d + cv * v


@jitable
def retraction(theta_sp2: float, elapsed: float, delay: float, rate: float) -> tuple[float, float]:
    """Beyond the paper: swing-leg retraction, the swing hip's setpoint moved back late in swing.

    Once the swing leg is ready (at the gait angle with its knee stretched,
    the FSM's RELEASE) and ``delay`` s have passed, the setpoint of law (4)
    moves back at ``rate`` until the foot lands (Wisse, Atkeson and
    Kloimwieder 2005; Seyfarth et al. 2003): a floor lower than expected is
    met later, with a steeper leg and a shorter step, a higher one earlier,
    with a longer step.  The setpoint is continuous (no jump at the onset).

    Args:
      theta_sp2: the gait angle before retraction (rad; the balance feedback's when it is on).
      elapsed: s since the swing leg became ready.
      delay: s after that before the setpoint starts moving.
      rate: rad/s, how fast it moves back (>= 0).

    Returns:
      (setpoint in rad, its rate in rad/s): ``theta_sp2 - rate (elapsed - delay)`` and ``-rate``
      once ``elapsed > delay``, else ``theta_sp2`` and 0.
    """
    moving = elapsed - delay
    if moving <= 0.0:
        return theta_sp2, 0.0
    return theta_sp2 - rate * moving, -rate


@jitable
def swing_hip_tracking(
    thigh: float,
    thigh_rate: float,
    integral: float,
    kp2: float,
    ki2: float,
    kw2: float,
    setpoint: float,
    setpoint_rate: float,
    dt: float,
) -> tuple[float, float]:
    """Law (4) tracking a moving setpoint (retraction): PI on the angle, kw2 on the rate error.

    ``kp2 (setpoint - thigh) + ki2 integral + kw2 (setpoint_rate - thigh_rate)``: the speed term
    drives the thigh at the setpoint's own rate, where law (4) would drive it to ``omega_sp2``
    below the gait angle and to rest past it.

    Returns:
      (hip flexion torque in N m, updated integral of the error in rad s).
    """
    error = setpoint - thigh
    integral += error * dt
    return kp2 * error + ki2 * integral + kw2 * (setpoint_rate - thigh_rate), integral


@jitable
def stance_rate(support_leg: float, support_leg_rate: float, energy: bool, g_over_l: float) -> float:
    """Beyond the paper: the support leg's rotation rate that the swing timing (:func:`swing_timing`) reads.

    With ``energy`` false, the support leg's lean rate as it is (rad/s).  With ``energy`` true, the rate
    the leg would have at vertical as an inverted pendulum of length L: its orbital energy
    ``rate^2 / 2 + (g/L) cos(lean)`` is conserved along a passive stance, so
    ``r^2 = rate^2 - 2 (g/L) (1 - cos(lean))``, returned as ``sign(r^2) sqrt(|r^2|)``: nearly constant
    along an unpushed stance, and negative when the leg would stall before vertical and fall back.

    Args:
      support_leg, support_leg_rate: the support leg's forward lean (rad) and its rate (rad/s).
      energy: the pendulum's rate at vertical instead of the rate itself.
      g_over_l: 1/s^2, gravity over the leg's length (used only with ``energy``).

    Returns:
      rad/s.
    """
    if not energy:
        return support_leg_rate
    r2 = support_leg_rate * support_leg_rate - 2.0 * g_over_l * (1.0 - math.cos(support_leg))
    return math.sqrt(r2) if r2 >= 0.0 else -math.sqrt(-r2)


@jitable
def swing_timing(omega_sp2: float, rate: float, gain: float, gain_below: float, ref: float) -> float:
    """Beyond the paper: law (4)'s swing-speed setpoint moved with the support leg's rotation.

    ``omega_sp2_eff = omega_sp2 + gain (rate - ref)`` while ``rate >= ref``, ``omega_sp2 + gain_below
    (rate - ref)`` below it (continuous at ``ref``; equal gains make it linear).  With positive gains
    a robot tipping forward over its support foot faster than ``ref`` swings its leg faster, and one
    that rotates slower (a stall after a backward push) swings slower; the two sides have their own
    gains because a push either way asks for its own answer
    (docs/explanation/research/swing_timing.md).  ``rate`` is :func:`stance_rate`'s.

    Args:
      omega_sp2: the learned swing-speed setpoint (rad/s).
      rate: the support leg's rotation rate (rad/s).
      gain, gain_below: (rad/s)/(rad/s), above and below ``ref``.
      ref: rad/s, the rate at which the setpoint is omega_sp2.

    Returns:
      The effective swing-speed setpoint (rad/s).
    """
    return omega_sp2 + (gain if rate >= ref else gain_below) * (rate - ref)


@jitable
def push_off_gain(kpo: float, rate: float, gain: float, ref: float) -> float:
    """Beyond the paper: law (3)'s gain moved with the new support leg's rotation rate.

    ``kpo_eff = kpo max(1 + gain max(ref - rate, 0), 0)``: a support leg rotating slower than ``ref``
    (a stall after a backward push) is pushed harder by the trailing ankle, one at or above ``ref``
    as the paper's; the factor is never negative, so the push never pulls whatever the gain's sign.

    Args:
      kpo: law (3)'s learned gain (N m/rad).
      rate: the new support leg's lean rate (rad/s).
      gain: s/rad, the fraction of kpo added per rad/s below ``ref``.
      ref: rad/s.

    Returns:
      The effective push-off gain (N m/rad).
    """
    return kpo * max(1.0 + gain * max(ref - rate, 0.0), 0.0)


@jitable
def loading_ankle(rate: float, gain: float, ref: float) -> float:
    """Beyond the paper: the new support ankle in LOADING pushes its leg forward when the leg rotates too slowly.

    ``tau = -gain max(ref - rate, 0)``: a dorsiflexion torque (negative, toe up: on a planted foot it pushes
    the leg forward, the sense of eq. (1)) proportional to how far the support leg's lean rate is below
    ``ref``; 0 at or above it, so an unpushed stance that rotates fast enough keeps the paper's passive
    ankle.  After a backward push the leg stalls behind vertical in LOADING with its foot flat and loaded
    (about 100 N) while the trailing foot has left the ground (docs/explanation/research/swing_timing.md
    section 7); this is the torque at a foot on the ground.  The tick bounds it as eq. (1)'s (the "load"
    bound keeps the centre of pressure on the sole) and applies it only while the foot is flat.

    Args:
      rate: the support leg's lean rate (rad/s, forward positive).
      gain: N m/(rad/s); a negative one acts as 0 (a learned gain may cross zero; the ankle never pushes
        the leg back).
      ref: rad/s.

    Returns:
      Ankle plantarflexion torque (N m, so <= 0 here), before the bounds.
    """
    return -max(gain, 0.0) * max(ref - rate, 0.0)


@jitable
def loading_brake(rate: float, gain: float, ref: float) -> float:
    """Beyond the paper: the new support ankle in LOADING brakes its leg when the leg rotates too fast.

    ``tau = gain max(rate - ref, 0)``: a plantarflexion torque (positive, toe down: on a planted foot it pushes
    the leg back, the sense of eq. (1)) proportional to how far the support leg's lean rate is above ``ref``;
    0 at or below it, so an unpushed stance keeps the paper's passive ankle.  After a forward push early in
    the step the support leg rotates fast while its ankle is still passive in LOADING; the swing foot then
    strikes before the passive swing knee has stretched and that knee folds under the next step
    (docs/explanation/research/loading_brake.md).  The tick bounds it as eq. (1)'s (the "load" bound keeps
    the centre of pressure on the sole) and applies it only while the foot is flat, as :func:`loading_ankle`.

    Args:
      rate: the support leg's lean rate (rad/s, forward positive).
      gain: N m/(rad/s); a negative one acts as 0 (a learned gain may cross zero; the brake never pushes
        the leg forward).
      ref: rad/s.

    Returns:
      Ankle plantarflexion torque (N m, so >= 0 here), before the bounds.
    """
    return max(gain, 0.0) * max(rate - ref, 0.0)


@jitable
def mirror_step(theta_sp2: float, lean: float, rate: float, gain: float, offset: float, ref: float) -> float:
    """Beyond the paper: the swing leg's gait angle capped by the support leg's lean while the stance is slow.

    ``min(theta_sp2, gain |lean| + offset)`` while ``rate < ref``, else ``theta_sp2``.  After an early backward
    push the support leg stalls behind vertical while the swing leg waits at its full gait angle; once the leg
    gets over its foot the machine releases and that foot lands far ahead of a hip that has just crawled over
    the rear foot, and the robot falls back (docs/explanation/research/swing_timing.md sections 7-8).  With
    straight legs of one length the swing foot meets the support foot's level where its angle equals the support
    leg's (a mirrored step), and is above it while its angle exceeds ``|lean|``: a cap rising with ``|lean|``
    lands the foot about as far ahead as the hip is past the rear foot once ``lean > 0``, and keeps the foot off
    the ground behind while ``lean < 0`` (a cap on the signed lean scuffs it there).

    Args:
      theta_sp2: the gait angle before the cap (rad; the balance feedback's when it is on).
      lean, rate: the support leg's forward lean (rad) and lean rate (rad/s).
      gain: rad/rad; offset: rad, the cap with the support leg vertical.
      ref: rad/s, the rate at and above which the gait angle is not capped.

    Returns:
      The gait angle (rad).
    """
    if rate >= ref:
        return theta_sp2
    return min(theta_sp2, gain * abs(lean) + offset)


@jitable
def knee_hold(hip_sup: float, knee: float, gain: float, threshold: float) -> float:
    """Beyond the paper: the support hip's torque lowered to hold the stance knee straight.

    ``hip_sup - max(gain, 0) knee`` while ``knee > threshold``, else ``hip_sup``.  The robot has no knee motor;
    after a backward push the support leg stalls behind vertical in LOADING and its passive knee folds
    (0.02 -> 1.07 rad in 0.3 s), Support Ready fires over a crouched hip and the swing foot lands early
    (docs/explanation/research/swing_timing.md sections 8-9).  Taking torque off the support hip in proportion
    to the flexion keeps the knee straight through that stall (section 8's trial, section 9's measurements).

    Args:
      hip_sup: the support hip's torque from eq. (5) (N m).
      knee: the support knee's flexion (rad, 0 straight, positive bent).
      gain: N m/rad (a negative one acts as 0); threshold: rad, the flexion above which the hold acts.

    Returns:
      The support hip's torque (N m), before its limit.
    """
    if knee > threshold:
        return hip_sup - max(gain, 0.0) * knee
    return hip_sup
