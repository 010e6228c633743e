"""The commanded walking speed: a number or a schedule, and the rate-limited command the laws see.

A user asks for a speed as one number of m/s (``"0.6"``) or as a schedule of
segments ``"V1@T1,V2@T2,..."``: V m/s from T s on (the first T is 0 or left
out; the times increase).  :func:`parse_speed` checks every token and says in
one line which one is wrong and how to fix it.

The laws never see the schedule's jumps: :class:`SpeedCommand` rate-limits
the command, which moves toward each segment's speed at ``rate`` m/s per s
(:data:`DEFAULT_RATE`) and so changes smoothly.  :meth:`SpeedCommand.at` is a
closed form of the time (no state), so the command at any time is the same
however often it is asked for; :meth:`SpeedCommand.changed` appends a change
(the viewer's ``+``/``-`` keys).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Sequence

from biped.errors import BipedError

#: The fastest speed a command may ask for (m/s): Froude number v^2 / (g l) = 0.39 on the default
#: robot's 0.6 m leg, past the 0.3 where the most careful passive-based walkers stop and well past
#: every gait this package ships (the fastest walks 0.73 m/s).
MAX_SPEED = 1.5  # m/s
#: The command's default rate limit (m/s per s): 0.05 m/s per s moves the command 0.03 m/s over one
#: step of about 0.6 s, about 5 % of a walking speed, so a step never sees its setpoints jump; a
#: change of 0.2 m/s takes 4 s.
DEFAULT_RATE = 0.05  # m/s per s
#: The longest schedule accepted (segments): a command line's schedule is read by a person.
MAX_SEGMENTS = 100
_FIX = 'write a speed as V (m/s) or a schedule as "V1@T1,V2@T2,..." (V m/s from T s on), e.g. "0.5,0.8@15"'


def _number(text: str, what: str, token: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise BipedError(f"speed schedule token {token!r}: {what} {text!r} is not a number; {_FIX}") from None
    if not math.isfinite(value):
        raise BipedError(f"speed schedule token {token!r}: {what} must be finite, got {text!r}; {_FIX}")
    return value


def check_speed(value: Any, name: str = "speed") -> float:
    """A commanded speed checked: a finite number with 0 < value <= :data:`MAX_SPEED` m/s."""
    try:
        finite = not isinstance(value, bool) and isinstance(value, (int, float)) and math.isfinite(value)
    except OverflowError:  # an integer beyond the float range (was Python's OverflowError)
        finite = False
    if not finite:
        raise BipedError(f"{name} must be a finite number of m/s, got {value!r:.40}")
    if not 0.0 < value <= MAX_SPEED:
        raise BipedError(f"{name} must be above 0 and at most {MAX_SPEED:g} m/s, got {value:g}")
    return float(value)


def parse_speed(text: Any) -> tuple[tuple[float, float], ...]:
    """A speed or schedule as segments ``((T s, V m/s), ...)``, the first at T = 0.

    Args:
      text: ``0.6`` (a number, or its text), or ``"V1@T1,V2@T2,..."``: V m/s
        from T s on; the first ``@T`` may be left out (it is 0) and must be 0
        if given; the times must increase.

    Raises:
      BipedError: naming the first bad token and the fix.
    """
    if isinstance(text, (int, float)) and not isinstance(text, bool):
        return ((0.0, check_speed(text)),)
    if not isinstance(text, str):
        raise BipedError(f"speed must be a number or a schedule text, got {text!r}; {_FIX}")
    tokens = [t.strip() for t in text.split(",")]
    if not text.strip() or any(not t for t in tokens):
        raise BipedError(f"speed schedule {text!r} has an empty segment; {_FIX}")
    if len(tokens) > MAX_SEGMENTS:
        raise BipedError(f"speed schedule has {len(tokens)} segments, at most {MAX_SEGMENTS}; {_FIX}")
    segments: list[tuple[float, float]] = []
    for k, token in enumerate(tokens):
        speed_text, at, time_text = token.partition("@")
        speed = _number(speed_text.strip(), "the speed", token)
        if not 0.0 < speed <= MAX_SPEED:
            raise BipedError(f"speed schedule token {token!r}: the speed must be above 0 and at most "
                             f"{MAX_SPEED:g} m/s, got {speed:g}")  # fmt: skip
        if not at:
            if k:
                raise BipedError(f"speed schedule token {token!r} has no time: write it V@T (V m/s from T s on)")
            time = 0.0
        else:
            time = _number(time_text.strip(), "the time", token)
        if k == 0 and time != 0.0:
            raise BipedError(f"speed schedule token {token!r}: the first segment starts at 0 s, got {time:g} s; "
                             f"write it {speed_text.strip()} or {speed_text.strip()}@0")  # fmt: skip
        if k and time <= segments[-1][0]:
            raise BipedError(f"speed schedule token {token!r}: the times must increase, {time:g} s is not after "
                             f"{segments[-1][0]:g} s")  # fmt: skip
        segments.append((time, speed))
    return tuple(segments)


def format_speed(segments: Sequence[tuple[float, float]]) -> str:
    """The text :func:`parse_speed` reads back to ``segments``: ``"0.5"`` or ``"0.5,0.8@15"``."""
    return ",".join(f"{v!r}" if k == 0 else f"{v!r}@{t:g}" if float(f"{t:g}") == t else f"{v!r}@{t!r}"
                    for k, (t, v) in enumerate(segments))  # fmt: skip


@dataclasses.dataclass(frozen=True)
class SpeedCommand:
    """A commanded speed over an episode's clock, rate-limited.

    Attributes:
      segments: ``((T s, V m/s), ...)``, increasing times, the first at 0 s
        (as :func:`parse_speed` returns).
      rate: m/s per s, how fast the command the laws see may change.
      start: m/s or None: the command the laws see starts at the lower of
        this and the first segment's speed, and ramps from there (a walk
        from standing launches at a moderate speed); None: at the first
        segment's speed.
    """

    segments: tuple[tuple[float, float], ...]
    rate: float = DEFAULT_RATE
    start: float | None = None

    def __post_init__(self):
        if not self.segments or self.segments[0][0] != 0.0:
            raise BipedError(f"a speed command needs segments starting at 0 s, got {self.segments!r}")
        if not math.isfinite(self.rate) or self.rate <= 0:
            raise BipedError(f"controller.speed_rate must be a positive number of m/s per s, got {self.rate!r}")
        if self.start is not None and not (math.isfinite(self.start) and self.start > 0):
            raise BipedError(f"controller.speed_start must be a positive number of m/s, got {self.start!r}")

    @classmethod
    def parse(cls, text: Any, rate: float = DEFAULT_RATE, start: float | None = None) -> "SpeedCommand":
        """The command of a speed or schedule (see :func:`parse_speed`)."""
        return cls(parse_speed(text), float(rate), None if start is None else float(start))

    def target(self, time: float) -> float:
        """The schedule's speed at ``time`` s (m/s), before the rate limit: a step function."""
        speed = self.segments[0][1]
        for t, v in self.segments:
            if t > time:
                break
            speed = v
        return speed

    def at(self, time: float) -> float:
        """The command the laws see at ``time`` s (m/s): from :attr:`initial` at 0 s it moves toward each
        segment's speed at ``rate`` m/s per s, never past it."""
        command = self.initial
        for k, (t, v) in enumerate(self.segments):
            if t >= time and k:
                break
            end = min(time, self.segments[k + 1][0]) if k + 1 < len(self.segments) else time
            room = self.rate * (end - t)
            command = v if abs(v - command) <= room else command + math.copysign(room, v - command)
        return command

    @property
    def initial(self) -> float:
        """The command the laws see at 0 s (m/s)."""
        first = self.segments[0][1]
        return first if self.start is None else min(first, self.start)

    def settled_at(self, k: int) -> float:
        """When segment ``k``'s command reaches its speed (s), had it started from the previous
        segment's speed (the rate limit's ramp ends)."""
        t, v = self.segments[k]
        return t if k == 0 else t + abs(v - self.at(t)) / self.rate

    def changed(self, time: float, speed: float) -> "SpeedCommand":
        """This command with its target changed to ``speed`` m/s from ``time`` s on (after every segment)."""
        speed = check_speed(speed, "the commanded speed")
        kept = tuple(s for s in self.segments if s[0] < time) or self.segments[:1]
        if time <= kept[-1][0]:
            return dataclasses.replace(self, segments=kept[:-1] + ((kept[-1][0], speed),))
        return dataclasses.replace(self, segments=kept + ((float(time), speed),))

    @property
    def is_constant(self) -> bool:
        return len({v for _, v in self.segments}) == 1

    def __str__(self) -> str:
        return format_speed(self.segments)
