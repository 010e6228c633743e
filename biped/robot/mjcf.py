"""RobotSpec -> MJCF text -> mujoco.MjModel.

The model is planar: the torso carries three root joints (slide x, slide z,
hinge y) and each leg a hip, a knee and an ankle, all hinges about y.  The
kneecap is the knee's joint limit at 0 rad; the ankle and torso-thigh springs
are joint stiffness with their rest angle at 0.  Motors sit on the hips and
ankles only.  Each foot touches the ground at two spheres, heel and toe; they
are the only geoms that collide, and only with the floor, so the legs pass each
other in the plane.  A touch sensor around each sphere gives its normal force.
With ``RobotSpec.hip_mechanism = "bisecting"`` one joint equality, hip_left =
-hip_right, keeps the torso on the bisector of the thighs (Wisse's bisecting
hip mechanism).

The ground is the plane z = 0, or, for uneven ground, a row of box geoms
given as runs of constant height ``((x_from, x_to, top), ...)`` (built by
:meth:`biped.sim.terrain.Terrain.segments`): a box's top is exactly its
run's height and its sides are the vertical edges of the floor steps.  The
boxes take the plane's friction, contact softness and collision bits.

Left and right legs are drawn 60 mm apart across the plane; every joint turns
about y, so the offset changes nothing in the planar dynamics.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import mujoco

from biped.errors import BipedError
from biped.robot.mujoco_messages import collect_warnings
from biped.robot.spec import RobotSpec

SIDES = ("right", "left")
# Sideways (y) offset of each leg, for display only.
_LEG_Y = {"right": -0.06, "left": 0.06}  # m
# Stiffness of the kneecap stop as MuJoCo's solreflimit (time constant, damping ratio).
_KNEECAP_SOLREF = "0.005 1"
# The bisecting hip mechanism's joint equality hip_left = -hip_right (MuJoCo: joint1 = polycoef[0] +
# polycoef[1] joint2 + ..., about both joints' reference angles, 0 here), as stiff as the kneecap: a 5 ms
# time constant, critically damped, the shortest MuJoCo integrates stably at the 1 ms step (as the contacts';
# RobotSpec.contact_timeconst), and an impedance of 0.99 at any violation (MuJoCo's default solimp "0.9 0.95
# 0.001" is softer). Measured on the first 0.5-0.6 s of robust, walker and p0 (steps, knee stops, falls):
# |hip_left + hip_right| at most 2.4e-4 rad and the equality's work under 2e-3 J against 10-35 J of motor work
# (on research/bisect/p1_best.json's 12 s walk, 17 steps at 0.65 m/s: 3.3e-4 rad, -0.016 J of 643 J);
# the default solimp 7.8e-4 rad, a 20 ms solref 8.8e-3 rad; a 2 ms solref 8e-5 rad, but
# that is MuJoCo's floor of two steps, with no margin left.
_BISECTING_SOLREF = "0.005 1"
_BISECTING_SOLIMP = "0.99 0.99 0.001"
# Touch-sensor site radius relative to the contact sphere: large enough to
# enclose the contact point, small enough to touch nothing else.
_TOUCH_SITE_SCALE = 1.6
# m, the ground boxes' half-width across the plane: wider than the feet (60 mm each side), narrower
# than the viewers' camera distance (2.4 m), which a 2 m half-width (the plane's) would put inside the boxes.
_GROUND_HALF_WIDTH = 0.5  # m
# m, where every ground box's bottom lies: below any terrain (biped.sim.terrain keeps |height| <= 0.3 m),
# and fixed, so a box's size and centre depend on its own run only (not on the lowest point of the
# whole ground, which would change the rounding of every box, and so the walk, with the ground's extent).
_GROUND_BOTTOM = -0.5  # m


def _ground_xml(s: RobotSpec, ground) -> str:
    """The floor: the z = 0 plane (``ground`` None) or one box per run of ``ground``."""
    surface = f'friction="{s.friction} 0.005 0.0001" solref="{s.contact_timeconst} {s.contact_dampratio}"'
    if ground is None:
        return f"""
    <geom name="floor" type="plane" size="100 2 0.1" contype="0" conaffinity="1"
          {surface}
          rgba="0.85 0.85 0.8 1"/>"""
    bottom = _GROUND_BOTTOM
    if min(top for _, _, top in ground) <= bottom:
        raise BipedError(f"the ground must stay above {bottom:g} m (the ground boxes' bottom)")
    boxes = []
    for k, (x0, x1, top) in enumerate(ground):
        # repr: every float written exactly, so a box's top is its run's height to the last bit or so
        cx, hx, cz, hz = (x0 + x1) / 2, (x1 - x0) / 2, (top + bottom) / 2, (top - bottom) / 2
        shade = "0.85 0.85 0.8 1" if k % 2 == 0 else "0.78 0.78 0.72 1"  # alternate, so each piece shows
        boxes.append(f"""
    <geom name="floor_{k}" type="box" pos="{cx!r} 0 {cz!r}" size="{hx!r} {_GROUND_HALF_WIDTH} {hz!r}"
          contype="0" conaffinity="1" {surface} rgba="{shade}"/>""")
    return "".join(boxes)


def _leg_xml(spec: RobotSpec, side: str) -> str:
    s = spec
    y = _LEG_Y[side]
    r = s.contact_radius
    sole_z = -(s.ankle_height - r)  # contact sphere centres, ankle frame
    # Sphere centres sit one radius inside the sole's ends, so the foot is
    # exactly foot_length long from the back of the heel to the tip of the toe.
    heel_x, toe_x = -s.heel_offset + r, s.toe_offset - r
    foot_com_x = (heel_x + toe_x) / 2
    foot_half = (s.foot_length / 2, s.foot_width / 2, s.ankle_height / 2)
    return f"""
    <body name="thigh_{side}" pos="0 {y} 0">
      <joint name="hip_{side}" axis="0 -1 0" stiffness="{s.hip_stiffness}" springref="0"
             damping="{s.hip_damping}"/>
      <inertial pos="0 0 {-s.thigh_length / 2}" mass="{s.thigh_mass}"
                diaginertia="{s.thigh_inertia} {s.thigh_inertia} {s.thigh_inertia}"/>
      <geom class="link" type="capsule" size="0.022" fromto="0 0 0 0 0 {-s.thigh_length}"/>
      <body name="shank_{side}" pos="0 0 {-s.thigh_length}">
        <!-- the kneecap: flexion is positive, reverse bending stops hard at 0 -->
        <joint name="knee_{side}" axis="0 1 0" limited="true" range="0 {s.knee_max_flexion}"
               solreflimit="{_KNEECAP_SOLREF}" damping="{s.knee_damping}"/>
        <inertial pos="0 0 {-s.shank_length / 2}" mass="{s.shank_mass}"
                  diaginertia="{s.shank_inertia} {s.shank_inertia} {s.shank_inertia}"/>
        <geom class="link" type="capsule" size="0.018" fromto="0 0 0 0 0 {-s.shank_length}"/>
        <body name="foot_{side}" pos="0 0 {-s.shank_length}">
          <joint name="ankle_{side}" axis="0 1 0" stiffness="{s.ankle_stiffness}" springref="0"
                 damping="{s.ankle_damping}"/>
          <inertial pos="{foot_com_x} 0 {-s.ankle_height / 2}" mass="{s.foot_mass}"
                    diaginertia="{s.foot_inertia} {s.foot_inertia} {s.foot_inertia}"/>
          <geom class="link" type="box" pos="{foot_com_x} 0 {-s.ankle_height / 2 + r / 2}"
                size="{foot_half[0]} {foot_half[1]} {foot_half[2] - r / 2}"/>
          <geom name="heel_{side}" class="contact" pos="{heel_x} 0 {sole_z}"/>
          <geom name="toe_{side}" class="contact" pos="{toe_x} 0 {sole_z}"/>
          <site name="heel_{side}" pos="{heel_x} 0 {sole_z}" size="{_TOUCH_SITE_SCALE * r}"/>
          <site name="toe_{side}" pos="{toe_x} 0 {sole_z}" size="{_TOUCH_SITE_SCALE * r}"/>
          <site name="ankle_{side}" pos="0 0 0" size="0.008"/>
        </body>
      </body>
    </body>"""


def _check_spec(spec, ground=None) -> None:
    if spec is not None and not isinstance(spec, RobotSpec):  # 'x' was an AttributeError (no contact_radius)
        raise BipedError(f"the robot must be a biped.RobotSpec or None, got {type(spec).__name__} {spec!r:.40}")
    if ground is not None:  # 'x', 5, {} or a Terrain itself were a ValueError or TypeError from deep in the model's text
        try:
            _check_ground(ground)
        except TypeError:  # unhashable (a list or dict inside): not runs either
            _check_ground.__wrapped__(ground)


@functools.lru_cache(maxsize=16)
def _check_ground(ground) -> None:
    """Refuses a ``ground`` that is not a tuple of runs of three finite numbers (cached: an episode's model is built
    from the same runs again and again, 1 ms a check for 80 m of rough ground)."""
    runs = isinstance(ground, tuple) and len(ground) > 0 and all(
        isinstance(run, tuple) and len(run) == 3
        and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in run)
        for run in ground)  # fmt: skip
    if not runs:
        raise BipedError(f"the ground must be None (the z = 0 plane) or a tuple of runs ((x_from, x_to, top), ...) of "
                         f"finite numbers in m, as Terrain.segments() gives them, got {type(ground).__name__} {ground!r:.60}")


def mjcf(spec: RobotSpec | None = None, ground=None) -> str:
    """Returns the MJCF text of the robot described by ``spec``, on ``ground``
    (runs ``((x_from, x_to, top), ...)`` in m; None: the z = 0 plane)."""
    _check_spec(spec, ground)
    s = spec or RobotSpec()
    legs = "".join(_leg_xml(s, side) for side in SIDES)
    actuators = "".join(
        f"""
    <motor name="{joint}_{side}" joint="{joint}_{side}" gear="1" ctrllimited="true"
           ctrlrange="{-limit} {limit}"/>"""
        for side in SIDES
        for joint, limit in (("hip", s.hip_torque_limit), ("ankle", s.ankle_torque_limit))
    )
    sensors = "".join(
        f"""
    <touch name="touch_{point}_{side}" site="{point}_{side}"/>"""
        for side in SIDES
        for point in ("heel", "toe")
    )
    cone = "" if s.friction_cone == "pyramidal" else f' cone="{s.friction_cone}"'  # MuJoCo's default: as before
    equality = "" if s.hip_mechanism == "none" else f"""
  <equality>
    <!-- Wisse's bisecting hip mechanism: the torso on the bisector of the thighs, hip_left = -hip_right -->
    <joint name="bisecting_hip" joint1="hip_left" joint2="hip_right" polycoef="0 -1 0 0 0"
           solref="{_BISECTING_SOLREF}" solimp="{_BISECTING_SOLIMP}"/>
  </equality>"""  # none: as before
    return f"""<mujoco model="biped">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{s.timestep}" gravity="0 0 {-s.gravity}" integrator="implicitfast"{cone}/>
  <size memory="2M"/>
  <visual>
    <global offwidth="960" offheight="540"/>
  </visual>
  <default>
    <geom contype="0" conaffinity="0" rgba="0.55 0.6 0.7 1"/>
    <default class="link">
      <geom density="0" group="1"/>
    </default>
    <default class="contact">
      <geom type="sphere" size="{s.contact_radius}" contype="1" conaffinity="0" condim="3"
            density="0" friction="{s.friction} 0.005 0.0001"
            solref="{s.contact_timeconst} {s.contact_dampratio}" rgba="0.9 0.3 0.2 1"/>
    </default>
    <site type="sphere" group="4" rgba="0.2 0.8 0.2 0.3"/>
  </default>
  <worldbody>
    <light pos="0 -2 3" dir="0 1 -1" directional="true"/>{_ground_xml(s, ground)}
    <!-- the torso's frame is at the hip axis; the root joints are absolute hip x, hip z, pitch -->
    <body name="torso" pos="0 0 0">
      <joint name="rootx" type="slide" axis="1 0 0"/>
      <joint name="rootz" type="slide" axis="0 0 1"/>
      <joint name="rooty" type="hinge" axis="0 1 0"/>
      <inertial pos="0 0 {s.torso_height / 2}" mass="{s.torso_mass}"
                diaginertia="{s.torso_inertia} {s.torso_inertia} {s.torso_inertia}"/>
      <geom class="link" type="box" pos="0 0 {s.torso_height / 2}"
            size="{s.torso_width / 2} 0.08 {s.torso_height / 2}" rgba="0.35 0.45 0.65 1"/>
      <site name="torso_com" pos="0 0 {s.torso_height / 2}" size="0.01"/>{legs}
    </body>
  </worldbody>{equality}
  <actuator>{actuators}
  </actuator>
  <sensor>{sensors}
  </sensor>
</mujoco>
"""


@functools.lru_cache(maxsize=16)
def _compiled(spec: RobotSpec, ground=None) -> tuple[mujoco.MjModel | None, str | None]:
    """(model, None), or (None, what MuJoCo objects to) for a robot it cannot simulate."""
    with collect_warnings() as warnings:
        try:
            model = mujoco.MjModel.from_xml_string(mjcf(spec, ground))
        except ValueError as exc:  # MuJoCo's compile errors
            return None, _first_line(str(exc))
    # Compiling runs MuJoCo's forward dynamics once (for the model's constants);
    # a warning there means a robot it cannot integrate.
    if warnings:  # e.g. "Inertia matrix is too close to singular": a robot MuJoCo cannot integrate
        return None, _first_line(warnings[0])
    if ground is not None and _compiled(spec)[0] is not None:
        # MuJoCo sizes its views by the model's extent, which 200 m of boxes make hundreds of metres
        # (a viewer's camera then frames the ground, not the robot): the plane model's, for the display only.
        plane = _compiled(spec)[0]
        model.stat.extent, model.stat.center[:] = plane.stat.extent, plane.stat.center
    return model, None


def _first_line(message: str) -> str:
    """The first sentence of MuJoCo's message, e.g. "mass and inertia of moving bodies must be ..."."""
    line = next((text for text in message.strip().splitlines() if text.strip()), message).strip()
    return line.removeprefix("Error: ").removeprefix("WARNING: ").split(". ")[0].rstrip(".")


def model_problem(spec: RobotSpec) -> str | None:
    """What MuJoCo objects to in ``spec`` (the first sentence of its message), or None if it compiles."""
    return _compiled(spec)[1]


def check_model(spec: RobotSpec, *, what: str = "the robot") -> None:
    """Raises BipedError, naming the RobotSpec field to change, if MuJoCo cannot simulate ``spec``.

    MuJoCo refuses a model that does not compile (a mass or inertia below
    its mjMINVAL, 1e-15) and one whose first forward pass it warns about (a
    mass so large that the inertia matrix is singular in floating point).
    The field to blame is found by trying each field that differs from
    ``RobotSpec()`` at its default value: the ones whose reset makes the
    robot compile are named.

    Args:
      spec: the robot.
      what: how the user knows this robot, for the message.

    Raises:
      BipedError: naming MuJoCo's objection and the field(s) causing it.
    """
    problem = model_problem(spec)
    if problem is None:
        return
    default = RobotSpec()
    culprits = []
    for field in dataclasses.fields(spec):
        value = getattr(spec, field.name)
        if value == getattr(default, field.name):
            continue
        try:
            fixed = dataclasses.replace(spec, **{field.name: getattr(default, field.name)})
        except BipedError:  # that value alone is inconsistent with the others
            continue
        if _compiled(fixed)[1] is None:
            culprits.append(f"RobotSpec.{field.name} = {value!r}")
    if culprits:
        blame = f"{' or '.join(culprits)} is the cause: give a physically possible value"
    else:
        changed = [f.name for f in dataclasses.fields(spec) if getattr(spec, f.name) != getattr(default, f.name)]
        blame = f"no one field is the cause: change some of RobotSpec.{', RobotSpec.'.join(changed) or '(none)'}"
    raise BipedError(f"{what} cannot be simulated (MuJoCo: {problem}); {blame}")


def build_model(spec: RobotSpec | None = None, ground=None) -> mujoco.MjModel:
    """Compiles ``spec`` into a fresh ``mujoco.MjModel`` (a copy the caller may modify).

    Args:
      spec: the robot (default ``RobotSpec()``).
      ground: the floor's runs of constant height ``((x_from, x_to, top), ...)``
        in m (a tuple, hashable), or None for the z = 0 plane.

    Raises:
      BipedError: if MuJoCo cannot simulate ``spec`` (see :func:`check_model`).
    """
    import copy

    _check_spec(spec, ground)
    spec = spec or RobotSpec()
    model = _compiled(spec, ground)[0]
    if model is None:
        check_model(spec)
        raise BipedError(f"the ground cannot be simulated (MuJoCo: {_compiled(spec, ground)[1]}); give a smaller terrain")
    return copy.copy(model)
