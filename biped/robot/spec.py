"""RobotSpec: every physical constant of the planar biped, with its unit.

Section II and Table I of the paper fix the masses, link sizes and moments of
inertia.  Everything the paper leaves open (where the ankle sits on the foot,
spring stiffnesses, joint damping, torque limits, friction, contact stiffness)
is chosen here, once, with the reason next to it.  Change a value with
``dataclasses.replace(RobotSpec(), knee_damping=1.0)`` or from a TOML/JSON
mapping with :meth:`RobotSpec.from_mapping`.

Conventions used by the whole package: x points forward, z up, the robot moves
in the x-z plane and every joint turns about the y axis.  Joint angles are
anatomical: hip flexion (thigh forward of the torso), knee flexion (shank
behind the thigh) and ankle plantarflexion (toe down) are positive.

Table I's moments of inertia do not match its link sizes (a 1 kg, 0.25 m
shank has m L^2 / 12 = 5.2e-3 kg m^2 as a rod; the table says 34.286e-3).
The default keeps Table I as printed; :meth:`RobotSpec.with_geometric_inertia`
gives the rod/box values instead.
"""

from __future__ import annotations

import dataclasses
import json
from typing import Any, Mapping

from biped.errors import BipedError, check_finite_number, check_texts, dataclass_from_mapping
from biped.settings import UNIT, setting

GRAVITY = 9.81  # m/s^2
_MAX_TORQUE = 1e4  # N m; MuJoCo rejects (zeroes) controls above 1e10, and no motor of this robot nears 1e4
#: m, the longest length of any part (a field in m): 40 times the paper's leg.  A shank of 250 (mm meant)
#: or 1e6 m was simulated as given: a leg a thousand kilometres long stands for the 0.3 s a walk lasts.
MAX_LENGTH = 10.0
#: MuJoCo's friction cones (``<option cone=...>``), the default first.
FRICTION_CONES = ("pyramidal", "elliptic")
#: The friction coefficient past which the commands note that the pyramidal cone changes the walk:
#: robust's 20 s walk loses 0.6 % of its distance at 2 against 0.8, 4 % at 4, and falls at 5
#: (``python benchmarks/friction_cone.py``); the referee's friction axis ends at 2.
FRICTION_NOTE = 2.0
#: The hip mechanisms (``[robot] hip_mechanism``), the default first: none, or Wisse's bisecting hip mechanism.
HIP_MECHANISMS = ("none", "bisecting")

#: The fields that take one of a few names (the default first) instead of a number; each default is left
#: out of :meth:`RobotSpec.to_dict`.
_CHOICES = {"friction_cone": FRICTION_CONES, "hip_mechanism": HIP_MECHANISMS}


@dataclasses.dataclass(frozen=True)
class RobotSpec:
    """The physical robot.  All lengths in m (each at most 10 m, :data:`MAX_LENGTH`), masses in kg, inertias in kg m^2
    (about the link's own centre of mass, for rotation in the walking plane),
    stiffness in N m/rad, damping in N m s/rad, torques in N m, angles in rad."""

    # --- Table I -----------------------------------------------------------
    foot_mass: float = setting(0.7, unit="kg", doc="Foot mass (Table I).")
    foot_length: float = setting(0.150, unit="m", doc="Foot length, heel to toe (Table I).")
    foot_width: float = setting(0.070, unit="m", doc="Foot width across the walking plane (Table I); display only.")
    foot_inertia: float = setting(3.289e-3, unit="kg m^2", doc="Foot moment of inertia about its COM (Table I).")
    shank_mass: float = setting(1.0, unit="kg", doc="Shank mass (Table I).")
    shank_length: float = setting(0.250, unit="m", doc="Shank length, knee to ankle (Table I).")
    shank_inertia: float = setting(34.286e-3, unit="kg m^2", doc="Shank moment of inertia about its COM (Table I as printed).")
    thigh_mass: float = setting(2.45, unit="kg", doc="Thigh mass (Table I).")
    thigh_length: float = setting(0.250, unit="m", doc="Thigh length, hip to knee (Table I).")
    thigh_inertia: float = setting(34.286e-3, unit="kg m^2", doc="Thigh moment of inertia about its COM (Table I as printed).")
    torso_mass: float = setting(5.0, unit="kg", doc="Torso mass (Table I).")
    torso_width: float = setting(0.120, unit="m", doc="Torso width, front to back (Table I).")
    torso_height: float = setting(
        0.220, unit="m", doc="Torso height (Table I); the hip is at its bottom, its COM at its middle."
    )
    torso_inertia: float = setting(200.305e-3, unit="kg m^2", doc="Torso moment of inertia about its COM (Table I).")

    # --- foot geometry (the paper only gives 150 x 70 mm) ------------------
    heel_offset: float = setting(
        0.050, unit="m",
        doc="Heel contact point behind the ankle. The ankle sits a third of the foot behind the toe's lever: "
        "50 mm in front of the heel and 100 mm behind the toe, as in a human foot; with the robot's weight this "
        "puts the tipping torques at about 5.9 N m (heel) and 12.4 N m (toe).",
    )
    ankle_height: float = setting(0.050, unit="m", doc="Ankle axis above the sole.")
    contact_radius: float = setting(
        0.005, unit="m",
        doc="Radius of the heel and toe contact spheres; they sit one radius inside the sole's ends.",
    )

    # --- passive elements --------------------------------------------------
    ankle_stiffness: float = setting(
        10.0, unit="N m/rad",
        doc="Ankle spring (the paper's Achilles tendon), rest angle with the foot square to the shank. Soft "
        "enough that the controller, not the spring, sets the posture: at the largest ankle deflection in "
        "walking (about 0.3 rad) it gives 3 N m, a quarter of the ankle's tipping torque.",
    )
    hip_stiffness: float = setting(
        5.0, unit="N m/rad", doc="Torso-thigh spring, rest angle with the thigh in line with the torso."
    )
    knee_damping: float = setting(
        2.0, unit="N m s/rad",
        doc="Knee joint damping (not in the paper): about 2 lets a bent knee land without buckling.",
    )
    hip_damping: float = setting(
        2.0, unit="N m s/rad",
        doc="Hip joint damping: 2 steadies the heavy torso under a PI-only support-hip law (measured on the "
        "prototype). The robust gaits' geared robot uses 0.3.",
    )
    ankle_damping: float = setting(
        2.0, unit="N m s/rad",
        doc="Ankle joint damping: 2 steadies the foot as it lands and rolls. `python benchmarks/variants.py "
        "--field robot.ankle_damping --values 0.2,2.0` (300 random gains around `walker`, 20 s walks) walked "
        "5 with 0.2, 90 with 2.0.",
    )
    knee_max_flexion: float = setting(
        2.6, unit="rad",
        doc="The kneecap's second stop, at full flexion, so the shank cannot pass through the thigh "
        "(the first is a hard stop at 0 rad against reverse bending).",
    )
    hip_range: tuple[float, float] = setting(
        (-1.0, 1.5), unit="rad", doc="Hip range, extension to flexion, for reporting (\"did a joint leave its range\"), not a stop."
    )
    ankle_range: tuple[float, float] = setting(
        (-0.7, 0.7), unit="rad", doc="Ankle range, dorsi- to plantarflexion, for reporting, not a stop."
    )

    hip_mechanism: str = setting(
        "none", unit="",
        doc='A kinematic coupling of the hips: "none" (every shipped result: the torso turns freely about the hip '
        'axis, set by the support hip\'s torque) or "bisecting", Wisse\'s bisecting hip mechanism (Wisse, Schwab and '
        "van der Linde's passive walkers; the Delft robots Meta and Denise), which keeps the torso on the bisector of "
        "the two thighs: hip left = -hip right, so torso pitch = -(thigh right + thigh left) / 2 in this package's "
        "angles. It is a MuJoCo joint equality as stiff as the kneecap (solref 5 ms, critically damped; impedance "
        "0.99): it left |hip left + hip right| under 3.4e-4 rad through steps and falls (research/bisect's 12 s walk "
        "at 0.65 m/s included) and did under 1e-4 of the motors' work. The hips' motors then move only the angle between the thighs (their common torque goes into "
        "the coupling), and the walk starts with the torso on the bisector, not at [initial] torso_pitch. Why: a "
        "torso that stays upright with no torque to keep it there (issue 17).",
    )

    # --- actuators (hips and ankles only; knees are passive) ---------------
    hip_torque_limit: float = setting(40.0, unit="N m", doc="Hip motor torque limit (both directions).")
    ankle_torque_limit: float = setting(20.0, unit="N m", doc="Ankle motor torque limit (both directions).")

    # --- ground and numerics ----------------------------------------------
    friction: float = setting(0.8, unit="-", doc="Sliding friction coefficient, rubber on floor.")
    friction_cone: str = setting(
        "pyramidal", unit="",
        doc='MuJoCo\'s friction cone: "pyramidal" (MuJoCo\'s default, every shipped result) or "elliptic". A pyramidal '
        "cone's edges mix the contact's normal and friction directions, so a larger friction coefficient also softens "
        "the contact (MuJoCo issue 1649): robust's 20 s walk covers 13.05 m at friction 0.8, 12.97 at 2, 12.52 at 4 and "
        "falls at 5; with \"elliptic\" it covers 13.05-13.10 m from 0.5 to 20 (`python benchmarks/friction_cone.py`). "
        'Take "elliptic" to study friction beyond about 2.',
    )
    contact_timeconst: float = setting(
        0.005, unit="s",
        doc="Contact stiffness as MuJoCo's solref time constant: a stiff contact; 5 ms is five physics steps, "
        "the shortest MuJoCo integrates stably at 1 ms.",
    )
    contact_dampratio: float = setting(1.0, unit="-", doc="Contact damping ratio (solref): critically damped.")
    timestep: float = setting(
        0.001, unit="s", doc="Physics step (the paper's controller runs every 3 ms, `[controller] control_period`)."
    )
    gravity: float = setting(GRAVITY, unit="m/s^2", doc="Gravitational acceleration.")

    def __post_init__(self):
        check_texts(self, "robot")  # an array for a mode text
        for name, choices in _CHOICES.items():
            if getattr(self, name) not in choices:
                raise BipedError(f"RobotSpec.{name} must be one of {', '.join(map(repr, choices))}, "
                                 f"got {getattr(self, name)!r}")
        for field in dataclasses.fields(self):
            if field.name in _CHOICES:
                continue
            value = getattr(self, field.name)
            if isinstance(value, tuple):
                if len(value) != 2:
                    raise BipedError(f"RobotSpec.{field.name} must be a (low, high) pair, got {value!r}")
                low = check_finite_number(value[0], f"RobotSpec.{field.name}[0]")
                high = check_finite_number(value[1], f"RobotSpec.{field.name}[1]")
                if not low < high:
                    raise BipedError(f"RobotSpec.{field.name} must have low < high, got {value!r}")
                object.__setattr__(self, field.name, (low, high))
                continue
            value = check_finite_number(value, f"RobotSpec.{field.name}")
            object.__setattr__(self, field.name, value)
            if field.name.endswith(("_damping", "_stiffness")):
                if value < 0:
                    raise BipedError(f"RobotSpec.{field.name} must be >= 0, got {value}")
            elif value <= 0:
                raise BipedError(f"RobotSpec.{field.name} must be > 0, got {value}")
        for field in dataclasses.fields(self):
            if field.metadata.get(UNIT) == "m" and getattr(self, field.name) > MAX_LENGTH:
                raise BipedError(f"RobotSpec.{field.name} must be at most {MAX_LENGTH:g} m, got {getattr(self, field.name):g}; "
                                 f"lengths are in m (the default is {field.default:g} m)")
        for name in ("hip_torque_limit", "ankle_torque_limit"):
            if getattr(self, name) > _MAX_TORQUE:
                raise BipedError(f"RobotSpec.{name} must be at most {_MAX_TORQUE:g} N m, got {getattr(self, name):g}")
        if self.heel_offset >= self.foot_length:
            raise BipedError(
                f"RobotSpec.heel_offset ({self.heel_offset} m) must be shorter than "
                f"foot_length ({self.foot_length} m)"
            )
        if self.contact_radius >= self.ankle_height:
            raise BipedError("RobotSpec.contact_radius must be smaller than ankle_height")
        if self.contact_timeconst < 2 * self.timestep:
            raise BipedError(
                f"RobotSpec.contact_timeconst ({self.contact_timeconst} s) must be at least twice "
                f"the timestep ({self.timestep} s) or MuJoCo softens it"
            )

    # --- derived quantities ------------------------------------------------
    @property
    def toe_offset(self) -> float:
        """m, toe contact point in front of the ankle."""
        return self.foot_length - self.heel_offset

    @property
    def leg_length(self) -> float:
        """m, hip axis to sole with the leg straight."""
        return self.thigh_length + self.shank_length + self.ankle_height

    @property
    def total_mass(self) -> float:
        """kg."""
        return self.torso_mass + 2 * (self.thigh_mass + self.shank_mass + self.foot_mass)

    @property
    def standing_torso_com_height(self) -> float:
        """m, torso COM above the ground when standing straight."""
        return self.leg_length + self.torso_height / 2

    @property
    def heel_lever(self) -> float:
        """m, ankle to the heel's contact point along the ground."""
        return self.heel_offset - self.contact_radius

    @property
    def toe_lever(self) -> float:
        """m, ankle to the toe's contact point along the ground."""
        return self.toe_offset - self.contact_radius

    @property
    def heel_tipping_torque(self) -> float:
        """N m, dorsiflexion torque at which the whole robot's weight lifts the toe."""
        return self.total_mass * self.gravity * self.heel_lever

    @property
    def toe_tipping_torque(self) -> float:
        """N m, plantarflexion torque at which the whole robot's weight lifts the heel."""
        return self.total_mass * self.gravity * self.toe_lever

    # --- alternatives and I/O ---------------------------------------------
    def with_geometric_inertia(self) -> "RobotSpec":
        """Returns a copy whose inertias follow the link sizes instead of Table I.

        Shank and thigh are uniform rods (m L^2 / 12); foot and torso uniform
        boxes in the walking plane (m (a^2 + b^2) / 12, the foot's height taken
        as ankle_height).
        """
        return dataclasses.replace(
            self,
            foot_inertia=self.foot_mass * (self.foot_length**2 + self.ankle_height**2) / 12,
            shank_inertia=self.shank_mass * self.shank_length**2 / 12,
            thigh_inertia=self.thigh_mass * self.thigh_length**2 / 12,
            torso_inertia=self.torso_mass * (self.torso_width**2 + self.torso_height**2) / 12,
        )

    def to_dict(self) -> dict[str, Any]:
        """The spec as a JSON-ready mapping (tuples become lists; ``friction_cone`` and ``hip_mechanism``
        only when they are not their defaults, "pyramidal" and "none", so a run journalled before they
        existed keeps its identity)."""
        out = {}
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if field.name in _CHOICES and value == _CHOICES[field.name][0]:
                continue
            out[field.name] = list(value) if isinstance(value, tuple) else value
        return out

    def to_json(self) -> str:
        """The spec as a JSON object of :meth:`to_dict` (what ``biped model --json`` prints)."""
        return json.dumps(self.to_dict(), indent=2)

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any], *, source: str = "robot") -> "RobotSpec":
        """Builds a spec from defaults overridden by ``mapping``.

        Args:
          mapping: field names to values; the key ``inertia = "geometric"``
            (or ``"table"``) picks the inertia source first.
          source: where the mapping came from, for error messages.

        Raises:
          BipedError: on an unknown key or a bad value.
        """
        if not isinstance(mapping, Mapping):  # None was "'NoneType' object is not iterable", as the other tables say
            raise BipedError(f"the robot parameters in {source} must be a table of key = value lines")
        mapping = dict(mapping)
        inertia = mapping.pop("inertia", "table")
        if inertia not in ("table", "geometric"):
            raise BipedError(f"robot inertia must be 'table' or 'geometric', got {inertia!r} in {source}")
        spec = dataclass_from_mapping(cls, mapping, what="robot parameter", source=source)
        if inertia == "geometric":  # the link sizes' inertias, then the mapping's own values on top
            given = {k: getattr(spec, k) for k in mapping}
            spec = dataclasses.replace(spec.with_geometric_inertia(), **given)
        return spec
