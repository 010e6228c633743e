"""The paper's four events (section III, Fig. 2), as pure functions of measured quantities.

Each takes plain numbers (positionally, so that the compiled control tick
can call the same functions), and each can be tested on a constructed
situation without MuJoCo.
"""

from __future__ import annotations

from biped._jit import jitable

import math


def filter_alpha(period: float, tau: float) -> float:
    """Update weight of a first-order low-pass filter sampled every ``period`` s.

    The filter is the exact discretisation of ``tau dy/dt = u - y`` with ``u``
    held over the period: ``y += alpha (u - y)``.
    """
    return 1.0 - math.exp(-period / tau)


@jitable
def support_exchange(support_force: float, other_force: float) -> bool:
    """Support Exchange: the other foot's filtered contact force (N) exceeds the support foot's."""
    return other_force > support_force


@jitable
def support_ready(heel_force: float, toe_force: float, leg: float, contact_threshold: float, lean_tolerance: float) -> bool:
    """Support Ready: the support foot is flat and its leg is near vertical.

    Flat means both heel and toe touch (force above ``contact_threshold``, N);
    near vertical means the leg's forward lean (rad) is within
    ``lean_tolerance`` of vertical or past it (the hip has come over the ankle).
    """
    return heel_force > contact_threshold and toe_force > contact_threshold and leg >= -lean_tolerance


@jitable
def knee_stretched(knee: float, tolerance: float) -> bool:
    """Knee Stretched: the swing knee's flexion (rad) has reached zero, within ``tolerance``."""
    return knee <= tolerance


@jitable
def gait_angle_reached(thigh: float, theta_sp2: float) -> bool:
    """The swing thigh (rad from vertical, forward positive) is at or past the gait angle."""
    return thigh >= theta_sp2


@jitable
def robot_falling(com_height: float, airborne_time: float, fall_height: float, max_airborne_time: float) -> bool:
    """Robot Falling: the torso COM (m above ground) is below ``fall_height``, or
    both feet have been off the ground for longer than ``max_airborne_time`` (s)."""
    return com_height < fall_height or airborne_time > max_airborne_time


#: Why an episode ended early: Robot Falling's two conditions, and a simulation that went bad.
FALL_REASONS = ("torso fell", "left the ground", "diverged")


def fall_reason(airborne_time: float, max_airborne_time: float) -> str:
    """Which of Robot Falling's conditions fired: ``"left the ground"`` if both feet have been
    off the ground for longer than ``max_airborne_time`` (s), else ``"torso fell"``."""
    return FALL_REASONS[1] if airborne_time > max_airborne_time else FALL_REASONS[0]
