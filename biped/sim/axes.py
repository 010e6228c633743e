"""The perturbation axes: every way an episode can be disturbed, declared once.

An axis says what one perturbed episode changes against the nominal one: a
push on the torso, the slope, the start speed, the robot's masses, the
ground's friction, the motors' strength.  Each is declared here with
:func:`axis` (its name, its list's key, unit, meaning, value check, the
referee's held-out default values, and how a value changes a
:class:`Scenario`), as dm_control's ``@SUITE.add`` declares tasks.  Training's
``[perturbations]`` table (:class:`biped.sim.config.Perturbations`), the
referee's grid (:class:`biped.experiments.robustness.Grid`), the CLI's
robustness flags and their help, the report's labels and the survival plot
all iterate :data:`AXES`, with the same keys and units: a mass change is a
percent in training and refereeing alike.  A new axis is one declaration
here and one test.

Kinds of axis:

* ``"value"``: one episode per value, from the initial condition;
* ``"timed_push"``: values are ``(time s, impulse N s)`` pairs;
* ``"phase_push"``: values are impulses (N s), each applied at every phase
  of ``push_phases`` of the step that starts at support exchange
  ``push_step`` of the nominal walk (so a push lands in the phase meant
  whatever the gait's speed);
* ``"phase_step"``: values are floor-step heights dz (m), each met at every
  phase of ``push_phases`` of that same step: the edge is placed at
  ``x_k + toe_offset + phase L_k`` (:func:`edge_x`), ``x_k`` the stance
  ankle's x at support exchange ``push_step`` of the nominal walk,
  ``toe_offset`` the robot's toe reach ahead of the ankle (the stance foot
  stands clear of the edge) and ``L_k`` that step's length (the next
  exchange's stance ankle x minus ``x_k``): over the phases the edge takes
  every place relative to the next footfall, from under the swing foot's
  path (the foot lands beyond it) to just past the landing toe;
* ``"seeded"``: values are rough-ground heights H (m), each walked on every
  seed of ``rough_seeds`` (a value survives where every seed does).
"""

from __future__ import annotations

import dataclasses
from typing import Any, Callable

from biped.control.config import ControllerConfig
from biped.errors import BipedError, check_finite_number
from biped.robot.spec import RobotSpec
from biped.sim import limits
from biped.sim.initial import MAX_START_SPEED, InitialCondition
from biped.sim.runtime import MAX_SLOPE_DEG
from biped.sim.terrain import MAX_ROUGH_HEIGHT, MAX_STEP, Terrain


@dataclasses.dataclass(frozen=True)
class Scenario:
    """One episode: the world, the robot, its controller's constants, its start and its disturbances.

    Attributes:
      label: what it is, for summaries and plots ("nominal", "slope +2 degrees" ...).
      robot, controller, initial: as :func:`biped.simulate` takes them.
      duration: s, simulated.
      slope_deg: degrees, positive uphill.
      push: a push at a clock time, ``(time s, impulse N s)``, or None.
      phase_push: a push at a phase of a step, ``(phase, impulse N s)``, or
        None: such an episode starts from the nominal walk's state at a
        support exchange (training) or is pushed at the time that phase
        falls on in the nominal walk (the referee); see :meth:`at_time`.
      terrain: the ground (:class:`~biped.sim.terrain.Terrain`), or None for the plane.
      floor_step: a floor step met at a phase of a step, ``(phase, dz m)``, or
        None: its edge is placed from the nominal walk's stance ankle at a
        support exchange and that step's length (:meth:`edge_terrain`).
      axis, value: the axis that made it from the nominal scenario, and its value.
    """

    label: str
    robot: RobotSpec
    controller: ControllerConfig
    initial: InitialCondition
    duration: float
    slope_deg: float = 0.0
    push: tuple[float, float] | None = None
    phase_push: tuple[float, float] | None = None
    axis: str | None = None
    value: Any = None
    terrain: Terrain | None = None
    floor_step: tuple[float, float] | None = None

    @property
    def branches(self) -> bool:
        """True for a push or a floor step at a step phase (it depends on the nominal walk)."""
        return self.phase_push is not None or self.floor_step is not None

    @property
    def phase(self) -> float | None:
        if self.floor_step is not None:
            return self.floor_step[0]
        return None if self.phase_push is None else self.phase_push[0]

    @property
    def impulse(self) -> float | None:
        return None if self.phase_push is None else self.phase_push[1]

    def at_time(self, t_k: float, period: float) -> tuple[float, float]:
        """The push ``(time, impulse)`` of a phase push on a step that starts at ``t_k`` s and lasts ``period`` s."""
        phase, impulse = self.phase_push
        return t_k + phase * period, impulse

    def edge_terrain(self, x_k: float, length: float) -> Terrain:
        """The terrain of a floor step at a phase, on a step whose stance ankle is at ``x_k`` m
        (at its support exchange) and that is ``length`` m long: ``terrain`` with an edge of
        ``dz`` at :func:`edge_x`."""
        phase, dz = self.floor_step
        return (self.terrain or Terrain()).with_step(edge_x(x_k, length, phase, self.robot), dz)

    def replace(self, **changes) -> "Scenario":
        return dataclasses.replace(self, **changes)

    @property
    def kwargs(self) -> dict[str, Any]:
        """Keyword arguments for :func:`biped.simulate` (a phase push is not among them: see :meth:`at_time`)."""
        return dict(duration=self.duration, spec=self.robot, push=self.push, slope_deg=self.slope_deg,
                    controller=self.controller, initial=self.initial, terrain=self.terrain)  # fmt: skip


@dataclasses.dataclass(frozen=True)
class Axis:
    """One perturbation axis (see the module docstring).

    Attributes:
      name: the axis' name: the referee's case kind and the word in labels ("slope").
      key: the list's key in ``[perturbations]``, the referee grid's field and
        the CLI flag (``--`` + key with hyphens): ``"slopes"``.
      unit: the values' unit ("degrees", "%", "N s", "m/s", "-").
      doc: what a value means, one line.
      kind: ``"value"``, ``"timed_push"``, ``"phase_push"``, ``"phase_step"`` or ``"seeded"``.
      apply: ``apply(scenario, value) -> scenario``.
      nominal: ``nominal(scenario) -> value`` of the unperturbed scenario (the
        referee always includes it in the axis' values).
      check: ``check(value, name) -> value``: the value checked (BipedError naming ``name``).
      referee: the referee's default values (held out from the shipped training sets).
      summary: the referee's summary of the axis: ``"range"`` (the contiguous
        survived range around nominal) or ``"largest"`` (the largest push
        survived in each direction, per phase).
    """

    name: str
    key: str
    unit: str
    doc: str
    kind: str
    apply: Callable[[Scenario, Any], Scenario]
    nominal: Callable[[Scenario], Any]
    check: Callable[[Any, str], Any]
    referee: tuple = ()
    summary: str = "range"

    @property
    def refereed(self) -> bool:
        """True if the referee (``biped robustness``) has this axis: every axis but clock-time
        pushes, which the referee places at phases of a step instead."""
        return self.kind != "timed_push"

    @property
    def phased(self) -> bool:
        """True if each value is tried at every phase of ``push_phases`` (pushes and floor steps at a phase)."""
        return self.kind in ("phase_push", "phase_step")

    @property
    def flag(self) -> str:
        """The command line's flag for this axis' values."""
        return "--" + self.key.replace("_", "-")

    def label(self, value: Any) -> str:
        """A case's label: ``"slope +2 degrees"``, ``"push +3 N s at 1.2 s"``."""
        if self.kind == "timed_push":
            return f"push {value[1]:+g} {self.unit} at {value[0]:g} s"
        if self.kind == "seeded":
            return f"{self.name.replace('_', ' ')} {value:g} {self.unit}"
        return f"{self.name.replace('_', ' ')} {value:+g} {self.unit}"

    def values(self, raw: Any, *, where: str = "perturbations") -> tuple:
        """``raw`` (a list) checked value by value, as a tuple."""
        name = f"{where}.{self.key}"
        if isinstance(raw, (str, bytes)) or not isinstance(raw, (list, tuple)):
            raise BipedError(f"{name} must be a list, got {raw!r}")
        return tuple(self.check(v, name) for v in raw)


#: Every axis, in declaration order (training's episodes follow it).
AXES: dict[str, Axis] = {}


def axis(name: str, *, key: str, unit: str, doc: str, nominal: Callable[[Scenario], Any], check: Callable[[Any, str], Any],
         referee: tuple = (), kind: str = "value", summary: str = "range"):  # fmt: skip
    """Declares a perturbation axis: decorates its ``apply(scenario, value) -> scenario``."""

    def register(apply: Callable[[Scenario, Any], Scenario]) -> Callable:
        if name in AXES or any(a.key == key for a in AXES.values()):
            raise ValueError(f"axis {name!r} (key {key!r}) is declared twice")
        AXES[name] = Axis(name, key, unit, doc, kind, apply, nominal, check, tuple(referee), summary)
        return apply

    return register


def by_key(key: str) -> Axis:
    """The axis whose list is ``key``."""
    for a in AXES.values():
        if a.key == key:
            return a
    raise KeyError(key)


def case_count(table, axes) -> int:
    """How many perturbed walks ``table`` makes over ``axes``: each value of an axis once, at every
    ``push_phases`` value for the phased ones, on every ``rough_seeds`` value for the seeded ones.
    ``table`` is anything with an attribute per axis key and those two (a ``[perturbations]`` table,
    a robustness grid)."""
    repeats = {"phase_push": len(table.push_phases), "phase_step": len(table.push_phases), "seeded": len(table.rough_seeds)}
    return sum(len(getattr(table, a.key)) * repeats.get(a.kind, 1) for a in axes)


# --- value checks -----------------------------------------------------------------------


def _finite(value, name):
    return check_finite_number(value, name)


def _positive(value, name):
    value = check_finite_number(value, name)
    if value <= 0:
        raise BipedError(f"{name} must be > 0, got {value:g}")
    return value


def _start_speed(value, name):
    """A start speed: > 0 and at most :data:`biped.sim.initial.MAX_START_SPEED`."""
    value = _positive(value, name)
    if value > MAX_START_SPEED:
        raise BipedError(f"{name} must be at most {MAX_START_SPEED:g} m/s, got {value:g}; from {MAX_START_SPEED:g} m/s "
                         "every walk ends within 0.07 s (the referee's starts are 0.2-1.4 m/s)")
    return value


def _change(value, name):
    """A change in percent: more than -100 % (nothing left) and at most +1000 %."""
    value = check_finite_number(value, name)
    if not -100 < value <= 1000:
        raise BipedError(f"{name} is a change in percent, in (-100, 1000], got {value:g}")
    return value


def _slope(value, name):
    value = check_finite_number(value, name)
    if abs(value) >= MAX_SLOPE_DEG:
        raise BipedError(f"{name} must be within +-{MAX_SLOPE_DEG:g} degrees, got {value:g}")
    return value


def _impulse(value, name):
    return limits.check_push_impulse(value, name)


def _step_height(value, name):
    value = check_finite_number(value, name)
    if abs(value) > MAX_STEP:
        raise BipedError(f"{name} is a floor step's height in m, within +-{MAX_STEP:g}, got {value:g}")
    return value


def _rough_height(value, name):
    value = check_finite_number(value, name)
    if not 0 <= value <= MAX_ROUGH_HEIGHT:
        raise BipedError(f"{name} is a rough ground's height in m, in [0, {MAX_ROUGH_HEIGHT:g}], got {value:g}")
    return value


def _timed_push(value, name):
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 2:
        raise BipedError(f"{name} entries must be [time_s, impulse_Ns], got {value!r}")
    t = check_finite_number(value[0], f"{name} time")
    if t < 0:
        raise BipedError(f"{name} time must be >= 0 s, got {t:g}")
    return (t, limits.check_push_impulse(value[1], f"{name} impulse"))


def _scale(change: float) -> float:
    """The factor a change of ``change`` percent multiplies by."""
    return 1 + change / 100


def scaled_masses(spec: RobotSpec, factor: float, links: tuple[str, ...] = ("foot", "shank", "thigh", "torso")) -> RobotSpec:
    """``spec`` with the mass and inertia of ``links`` times ``factor``."""
    changes = {}
    for link in links:
        changes[f"{link}_mass"] = getattr(spec, f"{link}_mass") * factor
        changes[f"{link}_inertia"] = getattr(spec, f"{link}_inertia") * factor
    return dataclasses.replace(spec, **changes)


# --- the axes ---------------------------------------------------------------------------
_MAGNITUDES = (0.5, 1.0, 1.5, 2.0, 3.0, 3.5, 4.0, 5.0, 6.0, 8.0, 10.0, 12.0, 15.0, 20.0)  # N s, finer where gaits give way
_SLOPES = (0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 15.0, 20.0)  # degrees
_MASS_CHANGES = (-50.0, -40.0, -30.0, -20.0, -10.0, -5.0, 0.0, 5.0) + tuple(float(v) for v in range(10, 101, 10))  # %


@axis("timed_push", key="pushes", unit="N s", kind="timed_push", nominal=lambda s: None, check=_timed_push,
      doc="a push on the torso COM along the ground, [time s, impulse N s], + forward, over the control tick "
          "that holds its time")  # fmt: skip
def _apply_timed_push(scenario: Scenario, value) -> Scenario:
    return scenario.replace(push=tuple(value))


@axis("slope", key="slopes", unit="degrees", nominal=lambda s: s.slope_deg, check=_slope,
      referee=tuple(sorted(-m for m in _SLOPES)) + (0.0,) + _SLOPES,
      doc="the ground's slope, + uphill (gravity is tilted)")  # fmt: skip
def _apply_slope(scenario: Scenario, value: float) -> Scenario:
    return scenario.replace(slope_deg=value)


@axis("mass", key="mass_changes", unit="%", nominal=lambda s: 0.0, check=_change, referee=_MASS_CHANGES,
      doc="every link's mass and inertia changed by this percent (the same motors)")  # fmt: skip
def _apply_mass(scenario: Scenario, value: float) -> Scenario:
    return scenario.replace(robot=scaled_masses(scenario.robot, _scale(value)))


@axis("torso_mass", key="torso_mass_changes", unit="%", nominal=lambda s: 0.0, check=_change, referee=_MASS_CHANGES,
      doc="the torso's mass and inertia changed by this percent (a payload)")  # fmt: skip
def _apply_torso_mass(scenario: Scenario, value: float) -> Scenario:
    return scenario.replace(robot=scaled_masses(scenario.robot, _scale(value), ("torso",)))


@axis("start_speed", key="start_speeds", unit="m/s", nominal=lambda s: s.initial.speed, check=_start_speed,
      referee=(0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.75, 0.8, 0.9, 1.0, 1.1, 1.2, 1.4),
      doc="the initial condition's forward speed (the paper's is 0.75 m/s)")  # fmt: skip
def _apply_start_speed(scenario: Scenario, value: float) -> Scenario:
    return scenario.replace(initial=dataclasses.replace(scenario.initial, speed=value))


@axis("friction", key="frictions", unit="-", nominal=lambda s: s.robot.friction, check=_positive,
      referee=(0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.5, 0.6, 0.8, 1.0, 1.2, 1.5, 2.0),
      doc="the ground's sliding friction coefficient")  # fmt: skip
def _apply_friction(scenario: Scenario, value: float) -> Scenario:
    return scenario.replace(robot=dataclasses.replace(scenario.robot, friction=value))


@axis("motor_strength", key="motor_strength_changes", unit="%", nominal=lambda s: 0.0, check=_change,
      referee=(-60.0, -50.0, -40.0, -30.0, -20.0, -10.0, 0.0),
      doc="every motor's torque limit changed by this percent (weaker motors, a low battery)")  # fmt: skip
def _apply_motor_strength(scenario: Scenario, value: float) -> Scenario:
    robot, factor = scenario.robot, _scale(value)
    return scenario.replace(robot=dataclasses.replace(robot, hip_torque_limit=robot.hip_torque_limit * factor,
                                                      ankle_torque_limit=robot.ankle_torque_limit * factor))  # fmt: skip


@axis("push", key="push_impulses", unit="N s", kind="phase_push", summary="largest", nominal=lambda s: 0.0,
      check=_impulse, referee=tuple(sorted(-m for m in _MAGNITUDES)) + _MAGNITUDES,
      doc="a push on the torso COM along the ground, + forward, at every phase of push_phases of the step that "
          "starts at support exchange push_step")  # fmt: skip
def _apply_push(scenario: Scenario, value) -> Scenario:
    return scenario.replace(phase_push=tuple(value))  # (phase, impulse)


# The referee's floor steps (m): every cm down to -5 cm, finer up (a toe stubs on a step up); -3 cm
# down and +1.5 cm up are the issue 17 targets.  At 8 phases each, 80 walks.
_FLOOR_STEPS = (-0.05, -0.04, -0.03, -0.02, -0.01, 0.005, 0.01, 0.015, 0.02, 0.03)


@axis("floor_step", key="floor_steps", unit="m", kind="phase_step", nominal=lambda s: 0.0, check=_step_height,
      referee=_FLOOR_STEPS,
      doc="a floor step of this height, + up, met at every phase of push_phases of the step that starts at "
          "support exchange push_step: its edge is at that exchange's stance ankle x + phase x the step's length")  # fmt: skip
def _apply_floor_step(scenario: Scenario, value) -> Scenario:
    return scenario.replace(floor_step=tuple(value))  # (phase, dz)


@axis("rough", key="rough_heights", unit="m", kind="seeded", nominal=lambda s: 0.0, check=_rough_height,
      referee=(0.005, 0.01, 0.015, 0.02),
      doc="rough ground from the start, heights uniform in +-this, pieces 0.1 m long, walked on every seed of "
          "rough_seeds")  # fmt: skip
def _apply_rough(scenario: Scenario, value) -> Scenario:
    height, seed = value
    terrain = scenario.terrain or Terrain()
    return scenario.replace(terrain=dataclasses.replace(terrain, rough_height=height, rough_seed=seed))


def _commanded_speed(value, name):
    """A commanded speed (m/s, as [controller] speed takes it), or 0: no command."""
    from biped.control.command import check_speed

    if check_finite_number(value, name) == 0:
        return 0.0
    return check_speed(value, name)


def _nominal_command(scenario: Scenario) -> float:
    """The scenario's commanded speed at its start (m/s), 0 without one."""
    from biped.control.command import parse_speed

    speed = scenario.controller.speed
    return 0.0 if speed == "" else parse_speed(speed)[0][1]


@axis("commanded_speed", key="commanded_speeds", unit="m/s", nominal=_nominal_command, check=_commanded_speed,
      doc="the controller's commanded walking speed ([controller] speed) for the whole episode, 0 for none: F_v "
          "scores each episode against its own command")  # fmt: skip
def _apply_commanded_speed(scenario: Scenario, value: float) -> Scenario:
    speed = "" if value == 0 else float(value)
    return scenario.replace(controller=dataclasses.replace(scenario.controller, speed=speed))


#: The referee's default rough-ground seeds (training's default is 0 alone: these are held out).
ROUGH_SEEDS = (101, 102, 103)


def check_seeds(values: Any, name: str) -> tuple[int, ...]:
    """Rough-ground seeds: integers >= 0."""
    if isinstance(values, (str, bytes)) or not isinstance(values, (list, tuple)):
        raise BipedError(f"{name} must be a list, got {values!r}")
    for v in values:
        if isinstance(v, bool) or not isinstance(v, int) or v < 0:
            raise BipedError(f"{name} are seeds, integers >= 0, got {v!r}")
    return tuple(values)


#: The referee's default push phases: eighths of the step after the exchange.
PUSH_PHASES = tuple(k / 8 for k in range(8))
#: The referee's default step the push phases count from (0-based support exchange).
PUSH_STEP = 5


def edge_x(x_k: float, length: float, phase: float, robot: RobotSpec) -> float:
    """m, where a floor step met at ``phase`` of a step goes: ``x_k + toe_offset + phase * length``,
    ``x_k`` the stance ankle's x at the step's support exchange, ``length`` the step's length
    (never before the start's flat, :data:`biped.sim.terrain.FLAT_START`)."""
    from biped.sim.terrain import FLAT_START

    return max(x_k + robot.toe_offset + phase * length, FLAT_START)


def step_at(traj, k: int) -> tuple[float, float, float, float] | None:
    """``(t_k s, T_k s, x_k m, L_k m)`` of step ``k`` of a walk, or None if it has fewer than ``k + 2`` exchanges.

    ``t_k`` is support exchange ``k``'s time (0-based; its Poincare-section
    tick), ``T_k`` the step's period (to the next exchange), ``x_k`` the
    stance ankle's x at it (m, from the start's support ankle: x = 0 at the
    initial condition) and ``L_k`` the step's length (the next stance
    ankle's x minus ``x_k``): where the phase pushes and floor steps go.
    """
    import numpy as np

    states = traj.exchange_states
    if len(states) < k + 2:
        return None
    t_k, t_next = states[k].time, states[k + 1].time
    i, j = np.searchsorted(traj.time, [t_k - 1e-9, t_next - 1e-9])
    x = traj.support_ankle_x
    if j >= len(x):  # the next exchange is the walk's last tick, not recorded: no length
        return None
    return float(t_k), float(t_next - t_k), float(x[i]), float(x[j] - x[i])


def check_phases(values: Any, name: str) -> tuple[float, ...]:
    """Push phases: fractions of a step in [0, 1)."""
    if isinstance(values, (str, bytes)) or not isinstance(values, (list, tuple)):
        raise BipedError(f"{name} must be a list, got {values!r}")
    phases = tuple(check_finite_number(v, f"{name} value") for v in values)
    if any(not 0.0 <= p < 1.0 for p in phases):
        raise BipedError(f"{name} are fractions of a step in [0, 1), got {list(phases)}")
    return phases


def check_push_step(value: Any, name: str) -> int:
    """A support exchange, counted from 0."""
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise BipedError(f"{name} must be an integer >= 0 (a support exchange), got {value!r}")
    return value


def case(scenario: Scenario, axis_name: str, value: Any, *, phase: float | None = None,
         seed: int | None = None) -> Scenario:  # fmt: skip
    """``scenario`` perturbed along one axis, labelled (a phase push or floor step needs its
    ``phase``, rough ground its ``seed``)."""
    a = AXES[axis_name]
    if a.phased:
        out = a.apply(scenario, (phase, value))
        label = f"{a.label(value)} at phase {phase:g}"
    elif a.kind == "seeded":
        out = a.apply(scenario, (value, seed))
        label = f"{a.label(value)} seed {seed}"
    else:
        out = a.apply(scenario, value)
        label = a.label(value)
    return out.replace(label=label, axis=axis_name, value=value)


def combined(scenario: Scenario, values: dict[str, Any], *, label: str | None = None) -> Scenario:
    """``scenario`` perturbed along several axes at once, each as :func:`case` would alone.

    ``values`` maps an axis name to its value, as that axis' ``apply`` takes
    it: a number for a ``"value"`` axis, ``(phase, value)`` for a push or a
    floor step at a phase, ``(height, seed)`` for rough ground, ``(time,
    impulse)`` for a clock push.  The axes are applied in :data:`AXES` order;
    each changes only its own part of the scenario (the slope, the robot's
    masses or friction or motors, the start, the terrain's roughness, the
    phase push, the floor step), so the disturbances add up: every link's mass
    change and the torso's multiply (a torso +10 % on every link +10 % is
    +21 %), rough ground keeps the floor steps and a floor step the rough ground.
    A push at a clock time and one at a phase are two pushes, which one
    episode cannot hold: giving both is an error.

    Raises:
      BipedError: for an axis that does not exist, or both pushes.
    """
    unknown = [name for name in values if name not in AXES]
    if unknown:
        raise BipedError(f"no perturbation axis {unknown[0]!r}; the axes are {', '.join(AXES)}")
    if "timed_push" in values and "push" in values:
        raise BipedError("an episode holds one push: give timed_push (a clock time) or push (a phase), not both")
    out, labels = scenario, []
    for name, a in AXES.items():
        if name not in values:
            continue
        value = values[name]
        out = a.apply(out, value)
        if a.phased:
            labels.append(f"{a.label(value[1])} at phase {value[0]:g}")
        elif a.kind == "seeded":
            labels.append(f"{a.label(value[0])} seed {value[1]}")
        else:
            labels.append(a.label(value))
    return out.replace(label=label if label is not None else (", ".join(labels) or scenario.label), axis=None, value=None)
