"""Walking at a commanded speed: a gain schedule between anchor gaits, and step-level speed tracking.

The commanded speed (:class:`biped.control.command.SpeedCommand`, rate-limited)
enters the laws through one modulator (:mod:`biped.control.modulation`),
:class:`SpeedModulator`, in two parts:

* **a gain schedule** (feedforward): the 13 gains and the balance
  feedback's two constants interpolated, linearly and parameter by
  parameter, between *anchors*, gaits learned to walk at a few speeds
  (:class:`GainSchedule`; below the slowest anchor and above the fastest the
  end anchor's values hold).  As SIMBICON-style controllers change speed;
* **speed tracking** (feedback): at every support exchange, the last stride
  (two steps) is measured, the hip's progress since two exchanges back over
  that time, and a PI law on the error between the command and that speed
  moves the push-off gain kpo, the parameter the
  step speed answers to most and monotonically (around ``robust-v1`` kpo +-6 N
  m/rad moves the 30 s speed from 0.53 to 0.78 m/s, theta_sp2 +-0.1 rad only
  from 0.58 to 0.67 and falls at +0.1; docs/tutorials/speed.md).

A modulator writes its values on top of what other modulators changed (their
offsets are kept), and with no other modulator the entries it writes are its
values exactly: a constant command at an anchor's speed with no tracking
walks that anchor's gait bit for bit.
"""

from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

import numpy as np

from biped.control.command import SpeedCommand, check_speed
from biped.control.gains import NAMES as GAIN_NAMES
from biped.control.modulation import Modulator, param_indices
from biped.errors import BipedError, check_finite_number

#: What an anchor sets: the 13 gains, then the balance feedback's constants.
SCHEDULED = (*GAIN_NAMES, "balance_cd", "balance_cv")
#: The support exchanges after the start before the tracking acts: the first steps accelerate
#: from the initial condition and say nothing of the gait's speed.
TRACK_AFTER_STEPS = 3


#: The controller's structure: settings every anchor of a schedule must share with the controller that
#: schedules them (only the parameters of SCHEDULED are interpolated; these stay the controller's own).
STRUCTURE = ("balance_feedback", "torso_integral", "torso_damping", "retraction", "swing_timing", "push_off_end",
             "push_off_timing", "push_off_step", "loading_ankle", "loading_brake", "mirror_step",
             "knee_hold")


def anchor_structure(controller: Mapping[str, Any]) -> dict[str, Any]:
    """The :data:`STRUCTURE` settings of a ``[controller]`` table (a gain set's), the defaults where it has none."""
    import dataclasses

    from biped.control.config import ControllerConfig

    defaults = {f.name: f.default for f in dataclasses.fields(ControllerConfig)}
    return {k: controller.get(k, defaults[k]) for k in STRUCTURE if k in defaults}


def _gain_set_anchor(item: Mapping[str, Any], where: str) -> tuple[list[Any], dict[str, Any], str]:
    """An anchor named by a gain set, ``{speed = V, gains = NAME}``: its values, structure and label."""
    from biped.control.gains import load_gain_set

    unknown = sorted(set(item) - {"speed", "gains"})
    if unknown:
        raise BipedError(f"{where}: unknown key {unknown[0]!r} beside 'gains'; an anchor named by a gain set has "
                         "speed and gains only")  # fmt: skip
    if "speed" not in item:
        raise BipedError(f"{where} is missing 'speed' (m/s, the gain set's steady speed: research/cruise.py anchors)")
    if not isinstance(item["gains"], str):
        raise BipedError(f"{where}.gains must be a gain set's name or JSON file, got {item['gains']!r}")
    try:
        gain_set = load_gain_set(item["gains"])
    except BipedError as e:
        raise BipedError(f"{where}.gains: {e}") from None
    controller = gain_set.settings.get("controller", {})
    values = [item["speed"], *gain_set.gains.to_vector(), controller.get("balance_cd", 0.0),
              controller.get("balance_cv", 0.0)]  # fmt: skip
    return values, anchor_structure(controller), f"gain set {item['gains']!r}"


def check_anchors(raw: Any, name: str = "controller.speed_anchors", *,
                  structure: Mapping[str, Any] | None = None) -> tuple[tuple[float, ...], ...]:  # fmt: skip
    """Anchors as flat tuples ``(speed m/s, then the values of SCHEDULED)``, by increasing speed.

    Args:
      raw: a list of anchors, each a table of ``speed`` (m/s) and every name
        of :data:`SCHEDULED` (the 13 gains, ``balance_cd``, ``balance_cv``),
        or a table ``{speed = V, gains = NAME}`` that takes those 15 values
        from a gain set (a shipped name or a JSON file), or a list of the 16
        numbers in that order (what this returns).
      structure: the scheduling controller's :data:`STRUCTURE` settings; an
        anchor named by a gain set whose own differ is refused (a schedule
        interpolates gains, not controller structures).

    Raises:
      BipedError: naming the anchor and the key that is missing, unknown or bad, or the
        setting in which a gain set's anchor differs from the controller.
    """
    keys = ("speed", *SCHEDULED)
    if isinstance(raw, (str, bytes)) or not isinstance(raw, Sequence):
        raise BipedError(f"{name} must be a list of tables (speed and the {len(SCHEDULED)} parameters), got {raw!r}")
    anchors = []
    for k, item in enumerate(raw):
        where = f"{name}[{k}]"
        if isinstance(item, Mapping) and "gains" in item:
            values, own, label = _gain_set_anchor(item, where)
            for key, value in (structure or {}).items():
                if own.get(key, value) != value:
                    raise BipedError(f"{where} ({label}) has {key} {own[key]!r}, this controller {value!r}: a "
                                     "schedule interpolates gains between anchors of one controller; set [controller] "
                                     f"{key} = {own[key]!r} or use an anchor learned with {value!r}")  # fmt: skip
        elif isinstance(item, Mapping):
            unknown = sorted(set(item) - set(keys))
            if unknown:
                raise BipedError(f"{where}: unknown key {unknown[0]!r}; an anchor has {' '.join(keys)}")
            missing = [n for n in keys if n not in item]
            if missing:
                raise BipedError(f"{where} is missing {missing[0]!r}; an anchor has {' '.join(keys)}")
            values = [item[n] for n in keys]
        elif isinstance(item, Sequence) and not isinstance(item, (str, bytes)):
            if len(item) != len(keys):
                raise BipedError(f"{where} needs {len(keys)} numbers ({' '.join(keys)}), got {len(item)}")
            values = list(item)
        else:
            raise BipedError(f"{where} must be a table of {' '.join(keys)}, got {item!r}")
        values = [check_finite_number(v, f"{where}.{n}") for n, v in zip(keys, values)]
        values[0] = check_speed(values[0], f"{where}.speed")
        anchors.append(tuple(values))
    anchors.sort(key=lambda a: a[0])
    for a0, a1 in zip(anchors, anchors[1:]):
        if a1[0] == a0[0]:
            raise BipedError(f"{name}: two anchors at {a0[0]:g} m/s; give each anchor its own speed")
    return tuple(anchors)


def anchor_table(speed: float, gains, balance_cd: float, balance_cv: float) -> dict[str, float]:
    """One anchor as ``[controller] speed_anchors`` takes it: its speed, a Gains' 13 values and the balance constants."""
    return {"speed": float(speed), **gains.to_dict(), "balance_cd": float(balance_cd), "balance_cv": float(balance_cv)}


class GainSchedule:
    """The parameters of :data:`SCHEDULED` at a speed, interpolated between anchors.

    Args:
      anchors: as :func:`check_anchors` returns (or takes).
    """

    def __init__(self, anchors):
        self.anchors = check_anchors(anchors)
        if not self.anchors:
            raise BipedError("a gain schedule needs at least one anchor")
        self.speeds = np.array([a[0] for a in self.anchors])
        self.values = np.array([a[1:] for a in self.anchors])

    def at(self, speed: float) -> np.ndarray:
        """The parameters (SCHEDULED order) at ``speed`` m/s: an anchor's values exactly at its speed,
        linear per parameter between two, the end anchor's beyond them."""
        k = int(np.searchsorted(self.speeds, speed))  # speeds[k - 1] < speed <= speeds[k]
        if k == len(self.speeds):
            return self.values[-1].copy()
        if k == 0 or speed == self.speeds[k]:
            return self.values[k].copy()
        v0, v1 = self.speeds[k - 1], self.speeds[k]
        w = (speed - v0) / (v1 - v0)
        return (1.0 - w) * self.values[k - 1] + w * self.values[k]


def step_length(section: np.ndarray, thigh: float, shank: float) -> float:
    """The step just ended (m): the new support ankle's distance ahead of the other ankle, from a
    section point (:data:`biped.sim.section.COORDINATES`: pitch, then the support and swing legs'
    hip, knee, ankle angles) and the link lengths, with the geometry of
    :func:`biped.robot.physics.leg_values`."""
    pitch = section[1]

    def ahead(hip: float, knee: float) -> float:  # the ankle's distance ahead of the hip
        bt = hip - pitch
        return thigh * math.sin(bt) + shank * math.sin(bt - knee)

    return ahead(section[2], section[3]) - ahead(section[5], section[6])


class SpeedModulator(Modulator):
    """The commanded speed as a modulator: the gain schedule plus PI speed tracking on kpo.

    Args:
      command: the commanded speed.
      schedule: the gain schedule, or None to keep the gain set's parameters.
      self_speed: m/s; above 0, the nominal parameters (the gain set's own, at
        :meth:`reset`) join the schedule as one more anchor at this speed.
      kp: N m/rad per m/s, kpo's change per m/s of the last step's speed error.
      ki: N m/rad per m/s per step, kpo's integral of that error over steps.
      limit: N m/rad, the most the tracking moves kpo either way.
      thigh, shank: the robot's link lengths (m), for the step length.
    """

    def __init__(self, command: SpeedCommand, schedule: GainSchedule | None, *, kp: float, ki: float,
                 limit: float, thigh: float, shank: float, self_speed: float = 0.0):  # fmt: skip
        self.command, self.anchors = command, schedule
        self.self_speed = float(self_speed)
        self.schedule = schedule
        self.kp, self.ki, self.limit = float(kp), float(ki), float(limit)
        self.thigh, self.shank = float(thigh), float(shank)
        self.names = SCHEDULED if schedule is not None or self.self_speed else ("kpo",)
        self.index = param_indices(self.names)
        self.kpo = self.names.index("kpo")
        self.qpos = None  # the episode's qpos array (bind), for the hip's distance
        self.reset(None)

    def bind(self, qpos: np.ndarray) -> None:
        """Reads the hip's distance along the ground from ``qpos[0]`` (the root's x, m) at every exchange;
        unbound, the step's length comes from the legs' angles at the exchange (:func:`step_length`),
        which misses the support foot's roll over its stance (about 1 %)."""
        self.qpos = qpos

    def reset(self, params0: np.ndarray | None) -> None:
        self.written = None if params0 is None else params0[self.index].copy()  # what this modulator last wrote
        self.base = None if params0 is None else params0[self.index].copy()  # the gain set's own values
        if self.self_speed and self.base is not None:  # the gain set's own anchor joins the schedule
            own = ((self.self_speed, *self.base),)
            self.schedule = GainSchedule((self.anchors.anchors if self.anchors is not None else ()) + own)
        self.speed = math.nan  # m/s, the command the parameters were last computed for
        self.integral = 0.0  # m/s steps
        self.tracking = 0.0  # N m/rad, the tracking's kpo offset
        self.exchanges = 0
        self.marks: list[tuple[float, float]] = []  # (time s, hip distance m) at the exchanges
        self.pending_length = None  # m, the step measured at an exchange, timed at the next tick
        self.steps: list[tuple[float, float, float]] = []  # (time s, step speed m/s, command m/s)

    def at_exchange(self, section: np.ndarray, params: np.ndarray) -> None:
        self.pending_length = step_length(section, self.thigh, self.shank)

    def at_tick(self, tick: int, time: float, params: np.ndarray) -> None:
        if self.written is None:  # reset(None): the loop did not hand over the nominal array
            self.reset(np.asarray(params, dtype=float))
        command = self.command.at(time)
        changed = command != self.speed
        if self.pending_length is not None:
            changed = self._track(time, command) or changed
        if not changed:
            return
        self.speed = command
        values = self.schedule.at(command) if self.schedule is not None else self.base.copy()
        values[self.kpo] = max(0.0, values[self.kpo] + self.tracking)
        others = params[self.index] - self.written  # what other modulators add: kept
        params[self.index] = values + others if others.any() else values
        self.written = values

    def _track(self, time: float, command: float) -> bool:
        """The PI law at the tick after an exchange; True if it moved kpo."""
        length, self.pending_length = self.pending_length, None
        self.exchanges += 1
        if self.qpos is not None:
            x = float(self.qpos[0])
        else:
            x = (self.marks[-1][1] if self.marks else 0.0) + length
        self.marks.append((time, x))
        if len(self.marks) < 3:
            return False
        (t0, x0), (t1, x1) = self.marks[-3], self.marks[-1]  # the last stride: left and right steps alike
        del self.marks[:-3]
        speed = (x1 - x0) / (t1 - t0)
        self.steps.append((time, speed, command))
        if self.exchanges <= TRACK_AFTER_STEPS or (self.kp == 0.0 and self.ki == 0.0):
            return False
        error = command - speed
        self.integral += error
        raw = self.kp * error + self.ki * self.integral
        offset = min(self.limit, max(-self.limit, raw))
        if offset != raw and self.ki:  # anti-windup: hold the integral where the limit is
            self.integral = (offset - self.kp * error) / self.ki
        self.tracking = offset
        return True


def speed_modulator(config, spec) -> SpeedModulator | None:
    """The modulator of ``config``'s commanded speed (``[controller] speed``), or None when it has none.

    Args:
      config: a :class:`~biped.control.config.ControllerConfig`.
      spec: the :class:`~biped.robot.spec.RobotSpec` (its link lengths).
    """
    if config.speed == "":
        return None
    schedule = GainSchedule(config.speed_anchors) if config.speed_anchors else None
    command = SpeedCommand.parse(config.speed, config.speed_rate, config.speed_start)
    return SpeedModulator(command, schedule, self_speed=config.speed_self, kp=config.speed_kp,
                          ki=config.speed_ki, limit=config.speed_limit, thigh=spec.thigh_length,
                          shank=spec.shank_length)  # fmt: skip


#: How long after a segment's start (its command's change) its speed is not yet counted (s).
SETTLE_TIME = 5.0  # s


def segment_speeds(command: SpeedCommand, time: np.ndarray, x: np.ndarray, end_time: float, *,
                   settle: float = SETTLE_TIME) -> list[dict[str, float | None]]:  # fmt: skip
    """Each segment's measured mean speed after ``settle`` s against its command.

    Args:
      command: the commanded speed.
      time: s, shape (n,), the ticks' times.
      x: m, shape (n,), the torso COM's distance along the ground at those ticks (smooth over a
        step, unlike the support ankle's, which jumps at every exchange).
      end_time: s, the episode's end (a fall's time or its duration).
      settle: s after each segment's start before its speed counts.

    Returns:
      One entry per segment: ``from_s``, ``to_s``, ``command_mps``, ``measured_mps`` (None when
      less than a second of it is left after settling) and ``error`` (measured / command - 1).
    """
    out = []
    ends = [t for t, _ in command.segments[1:]] + [end_time]
    for (start, speed), end in zip(command.segments, ends):
        end = min(end, end_time)
        a, b = np.searchsorted(time, [start + settle, end])
        b = min(int(b), len(time)) - 1
        measured = None
        if a < len(time) and b > a and time[b] - time[a] >= 1.0:
            measured = float((x[b] - x[a]) / (time[b] - time[a]))
        out.append({"from_s": float(start), "to_s": float(end), "command_mps": float(speed),
                    "measured_mps": measured, "error": None if measured is None else measured / speed - 1.0})  # fmt: skip
    return out
