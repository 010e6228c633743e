"""The messages biped's Studio plugins exchange, besides Studio's own.

Studio carries any :class:`mujoco.studio.messages.Snapshot` (latest wins) or
:class:`~mujoco.studio.messages.Event` (delivered once, in order) between its
simulation thread and its viewer thread; these two are biped's.
"""

from __future__ import annotations

import dataclasses

from mujoco.studio import messages


@dataclasses.dataclass(frozen=True)
class EpisodeStatus(messages.Snapshot):
    """Simulation -> viewer: what the biped panel shows.

    Attributes:
      mode: ``"live"`` (the controller drives the simulation) or ``"replay"``.
      source: the gains (live) or the trajectory file (replay) shown.
      time: s, simulated time (rounded to 10 ms).
      steps: support exchanges so far.
      distance: m, forward distance of the support ankle so far (rounded to 1 mm).
      fall_time: s, when Robot Falling fired, or None.
      fall_reason: why it fell, or None.
      end_time: s, the end of a replayed trajectory (0 when live).
      speed: % of real time achieved over the last half second (negative until measured).
      commanded_speed: m/s, the commanded walking speed the laws see now, or None without one.
      measured_speed: m/s, the last stride's speed, or None before one (or without a command).
    """

    mode: str
    source: str
    time: float
    steps: int
    distance: float
    fall_time: float | None = None
    fall_reason: str | None = None
    end_time: float = 0.0
    speed: float = -1.0
    commanded_speed: float | None = None
    measured_speed: float | None = None


@dataclasses.dataclass(frozen=True)
class SeekEvent(messages.Event):
    """Viewer -> simulation: show the replayed trajectory at ``time`` s (the panel's time slider)."""

    time: float


@dataclasses.dataclass(frozen=True)
class SpeedEvent(messages.Event):
    """Viewer -> simulation: change the commanded walking speed by ``delta`` m/s (the panel's keys and buttons)."""

    delta: float
