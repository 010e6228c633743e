"""The initial condition: a consistent posture on the ground, moving at 0.75 m/s.

The paper imposes 0.75 m/s on the torso in x.  Here the whole state is made
consistent with that: the support leg stands straight with its foot flat on
the ground (contact spheres touching the floor, no penetration, so nothing
drops), and rotates about its ankle so that the hip and torso move forward
at ``speed`` while the support foot stays still.  The swing leg is carried
along rigidly with the torso (all its joint rates zero), its foot parallel to
the ground and clear of it.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Mapping

from biped.errors import BipedError, check_finite_number, check_texts, dataclass_from_mapping
from biped.robot.physics import Physics
from biped.robot.spec import RobotSpec
from biped.settings import setting


#: m/s, the largest start speed either way.  Measured on p0 and robust-floor-start (2 s walks,
#: research/hostile/start_speeds.py): every start beyond the referee's 1.4 m/s falls within 0.4 s, from
#: 5 m/s on the walk ends within 0.07 s (the robot leaves the ground or the torso falls), and 1e4 m/s
#: diverges at the first tick.
MAX_START_SPEED = 5.0


@dataclasses.dataclass(frozen=True)
class InitialCondition:
    """Posture and speed at t = 0 (angles in rad, in the ground's frame)."""

    speed: float = setting(0.75, unit="m/s", doc="Torso velocity along the ground at t = 0 (the paper's value), within +-5 m/s.")
    support: str = setting("right", unit="", doc='The leg on the ground: "right" or "left".')
    support_lean: float = setting(
        0.0, unit="rad", doc="Support leg's forward lean (0: hip above ankle), within +-0.5 rad."
    )
    torso_pitch: float = setting(
        0.0, unit="rad",
        doc='Forward lean of the torso, within +-pi (with [robot] hip_mechanism = "bisecting" the torso starts on the '
        "thighs' bisector instead, (support_lean - swing_thigh) / 2).",
    )
    swing_thigh: float = setting(-0.25, unit="rad", doc="Swing thigh's angle from the vertical (negative: behind the hip), within +-pi.")
    swing_knee: float = setting(0.4, unit="rad", doc="Swing knee flexion, from 0 (the kneecap) to pi.")

    def __post_init__(self):
        check_texts(self, "initial")  # an array for a mode text
        if self.support not in ("right", "left"):
            raise BipedError(f"initial.support must be 'right' or 'left', got {self.support!r}")
        for field in dataclasses.fields(self):
            if field.name != "support":
                object.__setattr__(self, field.name, check_finite_number(getattr(self, field.name), f"initial.{field.name}"))
        if abs(self.speed) > MAX_START_SPEED:
            raise BipedError(f"initial.speed must be within +-{MAX_START_SPEED:g} m/s, got {self.speed:g}; from "
                             f"{MAX_START_SPEED:g} m/s every walk ends within 0.07 s (the referee's starts are 0.2-1.4 m/s)")
        if self.swing_knee < 0:
            raise BipedError(f"initial.swing_knee must be >= 0 (the kneecap), got {self.swing_knee}")
        for name in ("torso_pitch", "swing_thigh", "swing_knee"):  # 1e6 rad diverged at the first tick
            if abs(getattr(self, name)) > math.pi:
                raise BipedError(f"initial.{name} must be within +-pi rad (half a turn either way), got {getattr(self, name):g}; "
                                 "give the angle in radians, not degrees")
        if abs(self.support_lean) >= 0.5:
            raise BipedError(f"initial.support_lean must be within +-0.5 rad, got {self.support_lean}")

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any], *, source: str = "initial") -> "InitialCondition":
        """Builds the condition from an ``[initial]`` table; an unknown key or bad value is a BipedError naming ``source``."""
        return dataclass_from_mapping(cls, mapping, what="initial-condition key", source=source)


def apply_initial_condition(physics: Physics, initial: InitialCondition, spec: RobotSpec) -> None:
    """Writes the initial state into ``physics.data`` (call ``mj_forward`` after).

    Raises:
      BipedError: if the swing foot would be below the ground.
    """
    lean, pitch = initial.support_lean, initial.torso_pitch
    length = spec.thigh_length + spec.shank_length
    # Support leg: straight, foot flat, sole on the floor with its ankle at x = 0.
    hip_x = length * math.sin(lean)
    hip_z = spec.ankle_height + length * math.cos(lean)
    # Rotation about the ankle that moves the hip forward at `speed`.
    lean_rate = initial.speed / (length * math.cos(lean))
    vz = -initial.speed * math.tan(lean)
    support, swing = initial.support, ("left" if initial.support == "right" else "right")
    pitch_rate, support_hip_rate, swing_hip_rate = 0.0, -lean_rate, 0.0
    if spec.hip_mechanism == "bisecting":
        # The mechanism holds the torso on the thighs' bisector, pitch = -(thigh_support + thigh_swing) / 2:
        # the support thigh is at -lean turning at -lean_rate, the swing thigh at swing_thigh, still; so the
        # torso starts there, not at initial.torso_pitch (a start off the bisector would be jerked onto it).
        pitch, pitch_rate = (lean - initial.swing_thigh) / 2, lean_rate / 2
        support_hip_rate, swing_hip_rate = pitch_rate - lean_rate, pitch_rate
    # A straight leg leaning forward by `lean` has its thigh and shank at -lean
    # from vertical (they point from the hip back down to the ankle).
    joints = {
        ("hip", support): (pitch - lean, support_hip_rate),
        ("knee", support): (0.0, 0.0),
        ("ankle", support): (-lean, -lean_rate),
    }
    thigh = initial.swing_thigh
    shank = thigh - initial.swing_knee
    joints[("hip", swing)] = (thigh + pitch, swing_hip_rate)  # the thigh still in the world
    joints[("knee", swing)] = (initial.swing_knee, 0.0)
    joints[("ankle", swing)] = (shank, 0.0)  # foot parallel to the ground
    swing_ankle_z = hip_z - spec.thigh_length * math.cos(thigh) - spec.shank_length * math.cos(shank)
    clearance = swing_ankle_z - spec.ankle_height
    if clearance < 0.005:
        raise BipedError(
            f"the initial swing foot is {clearance * 1000:.1f} mm above the ground; "
            "bend initial.swing_knee more or move initial.swing_thigh"
        )
    physics.set_state((hip_x, hip_z, pitch), (initial.speed, vz, pitch_rate), joints)
