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
  whatever the gait's speed).
"""

from __future__ import annotations

import dataclasses
from typing import Any, Callable

from biped.control.config import ControllerConfig
from biped.errors import BipedError, check_finite_number
from biped.robot.spec import RobotSpec
from biped.sim import limits
from biped.sim.initial import InitialCondition
from biped.sim.runtime import MAX_SLOPE_DEG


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

    @property
    def branches(self) -> bool:
        """True for a push at a step phase (it depends on the nominal walk's timing)."""
        return self.phase_push is not None

    @property
    def phase(self) -> float | None:
        return None if self.phase_push is None else self.phase_push[0]

    @property
    def impulse(self) -> float | None:
        return None if self.phase_push is None else self.phase_push[1]

    def at_time(self, t_k: float, period: float) -> tuple[float, float]:
        """The push ``(time, impulse)`` of a phase push on a step that starts at ``t_k`` s and lasts ``period`` s."""
        phase, impulse = self.phase_push
        return t_k + phase * period, impulse

    def replace(self, **changes) -> "Scenario":
        return dataclasses.replace(self, **changes)

    @property
    def kwargs(self) -> dict[str, Any]:
        """Keyword arguments for :func:`biped.simulate` (a phase push is not among them: see :meth:`at_time`)."""
        return dict(duration=self.duration, spec=self.robot, push=self.push, slope_deg=self.slope_deg,
                    controller=self.controller, initial=self.initial)  # fmt: skip


@dataclasses.dataclass(frozen=True)
class Axis:
    """One perturbation axis (see the module docstring).

    Attributes:
      name: the axis' name: the referee's case kind and the word in labels ("slope").
      key: the list's key in ``[perturbations]``, the referee grid's field and
        the CLI flag (``--`` + key with hyphens): ``"slopes"``.
      unit: the values' unit ("degrees", "%", "N s", "m/s", "-").
      doc: what a value means, one line.
      kind: ``"value"``, ``"timed_push"`` or ``"phase_push"``.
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
    def flag(self) -> str:
        """The command line's flag for this axis' values."""
        return "--" + self.key.replace("_", "-")

    def label(self, value: Any) -> str:
        """A case's label: ``"slope +2 degrees"``, ``"push +3 N s at 1.2 s"``."""
        if self.kind == "timed_push":
            return f"push {value[1]:+g} {self.unit} at {value[0]:g} s"
        return f"{self.name.replace('_', ' ')} {value:+g} {self.unit}"

    def values(self, raw: Any, *, where: str = "perturbations") -> tuple:
        """``raw`` (a list) checked value by value, as a tuple."""
        name = f"{where}.{self.key}"
        if isinstance(raw, (str, bytes)) or not isinstance(raw, (list, tuple)):
            raise BipedError(f"{name} must be a list, got {raw!r}")
        return tuple(self.check(v, name) for v in raw)


#: Every axis, in declaration order (training's episodes follow it, phase pushes last).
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


# --- value checks -----------------------------------------------------------------------


def _finite(value, name):
    return check_finite_number(value, name)


def _positive(value, name):
    value = check_finite_number(value, name)
    if value <= 0:
        raise BipedError(f"{name} must be > 0, got {value:g}")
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


@axis("start_speed", key="start_speeds", unit="m/s", nominal=lambda s: s.initial.speed, check=_positive,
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


#: The referee's default push phases: eighths of the step after the exchange.
PUSH_PHASES = tuple(k / 8 for k in range(8))
#: The referee's default step the push phases count from (0-based support exchange).
PUSH_STEP = 5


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


def case(scenario: Scenario, axis_name: str, value: Any, *, phase: float | None = None) -> Scenario:
    """``scenario`` perturbed along one axis, labelled (a phase push needs its ``phase``)."""
    a = AXES[axis_name]
    if a.kind == "phase_push":
        out = a.apply(scenario, (phase, value))
        label = f"{a.label(value)} at phase {phase:g}"
    else:
        out = a.apply(scenario, value)
        label = a.label(value)
    return out.replace(label=label, axis=axis_name, value=value)
