"""Every flat array the compiled controller and episode kernel work on, declared once by name.

The control tick (:mod:`biped.control.tick`) and the episode kernel
(:mod:`biped.sim.kernel`) run compiled, on plain float arrays.  Their
layouts are declared here as ordered field names, and every index anyone
uses is generated from them: no index is written by hand anywhere else.

=============  =======================================================================
layout         what it holds
=============  =======================================================================
LEG            one leg's block of the measurement (:data:`LEG_FIELDS`, names of
               :class:`biped.robot.physics.LegState` fields)
MEASUREMENT    what the controller reads each tick: torso pitch, COM height, the
               right leg's block, the left leg's block, the torso pitch's rate
STATE          the controller's memory between ticks
PARAMS         the 13 gains (Table II order), then the controller's fixed constants
RECORD         one row of an episode's record (one per control tick)
GEOMETRY       link lengths, slope and the state indices the kernel needs
=============  =======================================================================

``LAYOUT.at`` is a named tuple of the offsets (``MEASUREMENT.at.com_z``),
which numba compiles as constants; ``LAYOUT.slice(name)`` is a field's slice
for Python code (``rec[:, RECORD.slice("qpos")]``).
"""

from __future__ import annotations

import collections
from typing import Sequence

from biped.control import gains
from biped.robot.physics import LegState


class Layout:
    """Named fields of a flat float array, in order, each one or more elements wide.

    Args:
      name: the layout's name (of its named tuple of offsets).
      fields: field names, or ``(name, width)`` pairs for multi-element fields.
    """

    def __init__(self, name: str, fields: Sequence[str | tuple[str, int]]):
        offsets: dict[str, int] = {}
        self._widths: dict[str, int] = {}
        size = 0
        for field in fields:
            key, width = (field, 1) if isinstance(field, str) else field
            if key in offsets:
                raise ValueError(f"layout {name} names {key!r} twice")
            offsets[key], self._widths[key] = size, int(width)
            size += int(width)
        self.name = name
        self.names = tuple(offsets)
        self.size = size
        #: The offsets as a named tuple: compile-time constants for numba.
        self.at = collections.namedtuple(name, self.names)(*offsets.values())

    def __len__(self) -> int:
        return self.size

    def __repr__(self) -> str:
        return f"Layout({self.name!r}, {self.size} elements: {', '.join(self.names)})"

    def slice(self, field: str) -> slice:
        """The elements of ``field``."""
        start = getattr(self.at, field)
        return slice(start, start + self._widths[field])


#: One leg's block of the measurement, by LegState field.
LEG_FIELDS = ("thigh", "thigh_rate", "knee", "foot", "leg", "leg_rate", "ankle", "ankle_rate", "heel_force", "toe_force")
LEG = Layout("Leg", LEG_FIELDS)
#: Where each LEG field sits in a LegState (what ``biped.robot.physics.leg_values`` returns).
LEG_FROM_STATE = tuple(LegState._fields.index(field) for field in LEG_FIELDS)

MEASUREMENT = Layout("Measurement", [
    "torso_pitch", "com_z", ("right", LEG.size), ("left", LEG.size),
    "torso_rate",  # rad/s, the torso pitch's rate (beyond the paper: the torso damping of law (5), torso_damping)
])  # fmt: skip

STATE = Layout("State", [
    "support",  # 0 right / 1 left
    "phase",  # biped.control.fsm phase code
    "steps",  # support exchanges so far
    "force_right", "force_left",  # N, filtered foot forces
    "i_support_hip", "i_swing_hip", "i_swing_ankle",  # rad s, the role integrals
    "airborne",  # s since a foot last touched the ground
    "saturated",  # 1.0 if the last tick clipped a torque
    "release_time",  # s since the swing leg became ready (RELEASE), while retraction is on
])  # fmt: skip

PARAMS = Layout("Params", [
    *gains.NAMES,  # the 13 gains in Table II order
    "dt",  # s, the control period
    "alpha",  # -, the force filter's update weight
    "contact",  # N, a heel or toe touches above this
    "lean_tol",  # rad, Support Ready's "near vertical"
    "knee_tol",  # rad, Knee Stretched's tolerance
    "fall_height",  # m, Robot Falling's torso COM height
    "max_airborne",  # s, Robot Falling's time off the ground
    "dorsi", "plantar",  # N m, the support ankle's constant bounds
    "load_bound",  # 1.0: the bounds follow the foot's load
    "cop_margin",  # -, of the heel/toe levers
    "hip_limit", "ankle_limit",  # N m, motor limits
    "toe_lever", "heel_lever",  # m
    "ankle_stiffness",  # N m/rad
    "ankle_damping",  # N m s/rad
    # beyond the paper: swing-leg retraction (laws.retraction)
    "retraction",  # 1.0 on ("release"), 0.0 off
    "retraction_rate",  # rad/s, how fast the swing hip's setpoint moves back
    "retraction_delay",  # s after the swing leg is ready before it starts
    # beyond the paper: balance feedback on the swing hip's gait angle (laws.balance_feedback)
    "balance",  # 1.0 on, 0.0 off
    "balance_cd",  # rad/m, per metre the hip is ahead of the support ankle
    "balance_cv",  # rad s/m, per m/s of the hip's speed over the support ankle
    "leg_length",  # m, thigh + shank
    # beyond the paper: the support hip's torso integral carried across support exchanges (torso_integral)
    "torso_carry",  # 1.0 "walk", 0.0 "step" (the paper's reset)
    # beyond the paper: a torso-rate damping term in law (5) (torso_damping)
    "torso_kd",  # N m s/rad, 0.0 off (the paper's law)
    # beyond the paper: law (4)'s swing-speed setpoint moved by the support leg's rotation (laws.swing_timing)
    "swing_timing",  # 0.0 off, 1.0 "stance-rate", 2.0 "stance-energy"
    "swing_timing_gain",  # (rad/s)/(rad/s), the support leg's rate above swing_timing_ref
    "swing_timing_gain_below",  # (rad/s)/(rad/s), below it
    "swing_timing_ref",  # rad/s, the support leg's rate at which omega_sp2 is unchanged
    "g_over_l",  # 1/s^2, gravity over leg_length ("stance-energy")
    # beyond the paper: the push-off ends when its foot leaves the ground, and a swing-foot pitch setpoint (eq. 2)
    "push_off_toe_off",  # 1.0 "toe-off", 0.0 "ready" (the paper's: the push lasts until Support Ready)
    "swing_pitch",  # rad, eq. (2)'s foot setpoint, toe down positive (0.0: parallel, the paper's)
    # beyond the paper: law (3)'s gain moved by the support leg's rotation (laws.push_off_gain)
    "push_off_timing",  # 0.0 off, 1.0 "stance-rate"
    "push_off_timing_gain",  # s/rad, the fraction of kpo added per rad/s below push_off_timing_ref
    "push_off_timing_ref",  # rad/s
    # beyond the paper: the new support ankle active in LOADING (laws.loading_ankle)
    "loading_ankle",  # 0.0 off, 1.0 "stance-rate"
    "loading_ankle_gain",  # N m/(rad/s), dorsiflexion per rad/s below loading_ankle_ref
    "loading_ankle_ref",  # rad/s
    # beyond the paper: the new support ankle braking a fast leg in LOADING (laws.loading_brake)
    "loading_brake",  # 0.0 off, 1.0 "stance-rate"
    "loading_brake_gain",  # N m/(rad/s), plantarflexion per rad/s above loading_brake_ref
    "loading_brake_ref",  # rad/s
    "loading_brake_from",  # support exchanges of the walk before the brake acts
    # beyond the paper: the gait angle capped by the support leg's lean while the stance is slow (laws.mirror_step)
    "mirror_step",  # 0.0 off, 1.0 "stance-lean"
    "mirror_step_gain",  # rad/rad, the cap's rise per rad of the support leg's |lean|
    "mirror_step_offset",  # rad, the cap with the support leg vertical
    "mirror_step_ref",  # rad/s, the support leg's rate at and above which there is no cap
    # beyond the paper: the support hip holding the stance knee straight in LOADING (laws.knee_hold)
    "knee_hold",  # 0.0 off, 1.0 "loading", 2.0 "support"
    "knee_hold_gain",  # N m/rad, the support hip's torque taken off per rad of support knee flexion
    "knee_hold_threshold",  # rad, the support knee flexion above which the hold acts
])  # fmt: skip

RECORD = Layout("Record", [
    "time",  # s, at the tick's start
    ("qpos", 9), ("qvel", 9),  # biped.sim.trajectory.QPOS_NAMES
    ("touch", 4),  # N, heel right, toe right, heel left, toe left
    ("torque", 4),  # N m, ctrl order: hip right, ankle right, hip left, ankle left
    "support",  # 0 right, 1 left (after this tick's transition)
    "saturated",
    ("filtered", 2),  # N, right, left
    ("modes", 2),  # LegMode codes, right, left
    ("com", 2),  # m, torso COM x and height
    "ankle_x",  # m, the support leg's ankle x
])  # fmt: skip

#: Each leg's indices in the geometry vector: qpos of hip, knee, ankle; touch of heel, toe.
LEG_INDICES = ("hip", "knee", "ankle", "heel", "toe")
GEOMETRY = Layout("Geometry", ["thigh", "shank", "torso_half", "slope", ("right", len(LEG_INDICES)), ("left", len(LEG_INDICES))])
