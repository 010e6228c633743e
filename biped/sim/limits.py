"""What one episode may cost, and how long it is: checked before anything is allocated.

An episode of ``duration`` s at control period Ts runs ``duration / Ts``
control ticks, rounded to the nearest with halves up (:func:`episode_ticks`), and each tick ``Ts / timestep`` physics
steps.  The simulation allocates its record up front, one row of 36 float64
(288 bytes) per tick, so a duration is a memory request: ``--duration 1e9``
would ask for 87 TiB.  :func:`check_episode` refuses, with one line naming
the limit and what to do instead, an episode

* longer than :data:`MAX_DURATION` (600 s: 200,000 ticks at the paper's
  3 ms, a 58 MB record; it simulates in about 7 s, `walker` measured);
* of more than :data:`MAX_TICKS` control ticks or :data:`MAX_PHYSICS_STEPS`
  physics steps, whatever the duration (a 1e-7 s timestep makes a 5.5 s
  episode 55 million steps);
* shorter than one control period (nothing would be simulated, and a
  summary of 1e-9 s would report a speed of kilometres per second).

A longer walk is simulated in pieces, each continuing from the last one's
final state, bit for bit as one long episode::

    traj = simulate(gains, duration=600)
    more = simulate(gains, duration=600, start=traj.final_state)

How many ticks, and when the episode ends: an episode of T s has
``n = T / Ts`` ticks to the nearest whole number, halves rounded up
(:func:`episode_ticks`); the trajectory's rows are at 0, Ts, ...,
(n - 1) Ts (each tick's state before its controller acts), and the episode
ends, with its ``final_state``, at n Ts, which is within Ts / 2 of T.  The
paper's 5.5 s episode is 1833 ticks: rows up to 5.496 s, the final state at
5.499 s.  A walk that does not fall reports T_b = T, the duration asked for
(5.5 s), not n Ts.
"""

from __future__ import annotations

import math
from typing import Any

from biped.errors import BipedError, check_finite_number

#: The longest episode one simulation runs (s).
MAX_DURATION = 600.0  # s
#: The most control ticks of one episode: MAX_DURATION at the paper's 3 ms.
MAX_TICKS = 200_000
#: The most physics steps of one episode: MAX_DURATION at a tenth of the
#: default 1 ms timestep; at the measured ~8.5 us per step, about a minute.
MAX_PHYSICS_STEPS = 6_000_000
#: The largest torso push one episode applies (N s, either sign): it would throw the
#: whole default robot (13.3 kg) at 75 m/s, far past any fall, while its force over one
#: control tick stays finite for MuJoCo.  The referee's largest default push is 20 N s.
MAX_PUSH_IMPULSE = 1000.0  # N s


def _count(n: float) -> str:
    """A count for a message: 55,000,000, or 5.5e+302 when that would be a screenful of digits."""
    return f"{n:,.0f}" if n < 1e12 else f"{n:.3g}"


#: How close (in ticks) ``T / Ts`` must come to a half for :func:`episode_ticks` to
#: count it as one: ``0.0045 / 0.003`` is 1.4999999999999998 in floating point.
HALF_TICK_TOLERANCE = 1e-9  # ticks


def episode_ticks(duration: float, control_period: float) -> int:
    """The number of control ticks of an episode: ``T / Ts`` to the nearest whole number, halves up.

    Halves round up (not to even, as Python's ``round`` does), within
    :data:`HALF_TICK_TOLERANCE`: 0.0075 s at 3 ms is 3 ticks (0.009 s), 0.0045 s
    is 2, and a duration never simulates more than Ts / 2 short of what was asked.

    Args:
      duration: the episode's length T in s (at least one control period).
      control_period: Ts in s.
    """
    return math.floor(duration / control_period + 0.5 + HALF_TICK_TOLERANCE)


def simulated_duration(duration: float, control_period: float) -> float:
    """s, the time an episode of ``duration`` s really simulates: its ticks times Ts."""
    return episode_ticks(duration, control_period) * control_period


def episode_end(duration: float, control_period: float, *, start: float = 0.0) -> float:
    """When the episode ends (s): ``start + episode_ticks(...) * control_period``."""
    return start + episode_ticks(duration, control_period) * control_period


def check_duration(duration, name: str = "duration") -> float:
    """Returns ``duration`` (s) if it is finite, > 0 and at most :data:`MAX_DURATION`.

    Raises:
      BipedError: naming ``name`` and, for a long one, how to walk longer.
    """
    duration = check_finite_number(duration, name)
    if duration <= 0:
        raise BipedError(f"{name} must be > 0 s, got {duration:g}")
    if duration > MAX_DURATION:
        raise BipedError(
            f"{name} {duration:g} s is more than the {MAX_DURATION:g} s one episode may simulate; "
            "simulate a longer walk in pieces (simulate(..., start=traj.final_state), see biped.sim.limits)"
        )
    return duration


def check_episode(duration, *, control_period: float, timestep: float, name: str = "duration") -> int:
    """Checks that an episode can be simulated; returns its number of ticks.

    Args:
      duration: the episode's length in s, as the user gave it.
      control_period: the controller's period Ts in s.
      timestep: the physics timestep in s.
      name: how the user knows the duration, for the message.

    Raises:
      BipedError: if the duration is not a finite number > 0, is longer than
        :data:`MAX_DURATION`, shorter than one control period, or the
        episode would exceed :data:`MAX_TICKS` or :data:`MAX_PHYSICS_STEPS`.
    """
    duration = check_duration(duration, name)
    if duration < control_period:
        raise BipedError(
            f"{name} {duration:g} s is shorter than one control period ({control_period:g} s), "
            f"so nothing would be simulated; give at least {control_period:g} s"
        )
    ticks = episode_ticks(duration, control_period)
    if ticks > MAX_TICKS:
        raise BipedError(
            f"{name} {duration:g} s at a {control_period:g} s control period is {_count(ticks)} control ticks, "
            f"more than the {MAX_TICKS:,} one episode may have; shorten it or lengthen the control period"
        )
    steps = duration / timestep
    if not math.isfinite(steps) or steps > MAX_PHYSICS_STEPS:
        raise BipedError(
            f"{name} {duration:g} s at a {timestep:g} s physics timestep is {_count(steps)} physics steps, "
            f"more than the {MAX_PHYSICS_STEPS:,} one episode may take; raise robot.timestep or shorten it"
        )
    return ticks


def push_tick(push_time: float, *, control_period: float, start: float = 0.0) -> int:
    """The control tick (0 = the episode's first) over which a push at ``push_time`` s acts."""
    return int((push_time - start) // control_period)


def check_push_time(push_time: float, *, duration: float, control_period: float, start: float = 0.0) -> None:
    """Checks that a push at ``push_time`` (s, on the episode's clock) falls inside the episode.

    The push acts over the control tick that contains its time
    (:func:`push_tick`), so it must come at or after ``start`` and before
    the episode's end (:func:`episode_end`); any other push would never be
    applied.

    Raises:
      BipedError: naming the episode's start or end.
    """
    push_time = check_finite_number(push_time, "the push time")
    tick = (push_time - start) // control_period  # push_tick's, as a float: a time near 1e308 s is inf ticks, not an int
    if tick < 0:
        raise BipedError(
            f"the push at {push_time:g} s comes before the episode starts ({start:g} s), so it would never "
            "be applied; push at or after the start"
        )
    if tick >= episode_ticks(duration, control_period):
        end = episode_end(duration, control_period, start=start)
        raise BipedError(
            f"the push at {push_time:g} s comes after the episode ends ({end:.6g} s: {duration:g} s in "
            f"{control_period:g} s ticks), so it would never be applied; push earlier or simulate longer"
        )


def check_push_impulse(impulse, name: str = "push impulse") -> float:
    """``impulse`` as a finite float within +-:data:`MAX_PUSH_IMPULSE` N s, or a BipedError."""
    value = check_finite_number(impulse, name)
    if abs(value) > MAX_PUSH_IMPULSE:
        raise BipedError(f"{name} must be within +-{MAX_PUSH_IMPULSE:g} N s (1000 N s throws the default robot at "
                         f"75 m/s), got {value:g}")  # fmt: skip
    return value


def check_config_types(*, spec: Any = None, controller: Any = None, initial: Any = None) -> None:
    """Checks that the configs given to :func:`biped.simulate` are of their types (or None).

    A dict, say, is refused rather than read as "not given": ``spec={}`` ran the
    default robot quietly.

    Args:
      spec: a :class:`~biped.robot.spec.RobotSpec`, or None for the gain set's (or default) robot.
      controller: a :class:`~biped.control.config.ControllerConfig`, or None.
      initial: a :class:`~biped.sim.initial.InitialCondition`, or None.

    Raises:
      BipedError: naming the argument, the type wanted and how to build one from a table.
    """
    from biped.control.config import ControllerConfig
    from biped.robot.spec import RobotSpec
    from biped.sim.initial import InitialCondition

    for name, value, cls in (("spec", spec, RobotSpec), ("controller", controller, ControllerConfig),
                             ("initial", initial, InitialCondition)):  # fmt: skip
        if value is not None and not isinstance(value, cls):
            raise BipedError(f"{name} must be a {cls.__name__} or None, got {type(value).__name__}; build one with "
                             f"{cls.__name__}(...) or, from a table of keys, {cls.__name__}.from_mapping({{...}})")  # fmt: skip
