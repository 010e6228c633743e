"""A push-off gain set at each support exchange by the previous step's duration (issue 17, target 6; off by default).

On +-1 cm rough ground the gaits fall after a slowed step: the step after it starts with the
new support leg near vertical, the robot tips forward before the swing leg is ready, and the swing
foot lands early on a bent knee (docs/explanation/research/rough.md, sections 4 and 7).
``[controller] push_off_step = "duration"`` moves the push-off gain kpo of law (3) for each step
by the duration T of the step that just ended:

    kpo_eff = kpo + clip(push_off_step_gain (T - push_off_step_ref), -push_off_step_limit, push_off_step_limit)

held at 0 or more (law (3) never pulls), set at the first control tick after the exchange and held
until the next (:class:`PushOffStepModulator`, an :class:`~biped.control.modulation.OffsetModulator`,
so nothing of it enters the compiled tick).  With a negative gain a slowed (long) step is followed
by a softer push-off and a quick one by a harder push: the step after a slowed step then tips
forward less.  The first step of a walk, and the first step of a walk restarted from a saved state,
have no previous step and no offset.
"""

from __future__ import annotations

import numpy as np

from biped.control.modulation import OffsetModulator

NAMES = ("kpo",)


def push_off_offset(duration: float, kpo: float, *, gain: float, ref: float, limit: float) -> float:
    """N m/rad, the offset on ``kpo`` (N m/rad) after a step of ``duration`` s.

    ``clip(gain (duration - ref), -limit, limit)`` (``gain`` in N m/rad per s, ``ref`` in s, ``limit``
    in N m/rad), and never below ``-kpo`` (the gain stays at 0 or more).
    """
    offset = min(max(gain * (float(duration) - ref), -limit), limit)
    return max(offset, -max(float(kpo), 0.0))


class PushOffStepModulator(OffsetModulator):
    """Applies :func:`push_off_offset` of each step's duration at the exchange that ends it.

    Args:
      gain, ref, limit: the ``[controller] push_off_step_*`` settings (N m/rad per s, s, N m/rad).
    """

    def __init__(self, *, gain: float, ref: float, limit: float):
        super().__init__(NAMES)
        self.gain, self.ref, self.limit = gain, ref, limit
        self.last = None  # s, when the step now running began (None: no exchange yet)
        self.pending = False
        #: s, each ended step's duration, in order (what the offsets were computed from).
        self.durations: list[float] = []

    def reset(self, params0: np.ndarray) -> None:
        super().reset(params0)
        self.last, self.pending, self.durations = None, False, []

    def at_exchange(self, section: np.ndarray, params: np.ndarray) -> None:
        self.pending = True  # the exchange's time is that of the tick at_tick is called for next

    def at_tick(self, tick: int, time: float, params: np.ndarray) -> None:
        if not self.pending:
            return
        self.pending = False
        if self.last is not None:
            duration = time - self.last
            self.durations.append(duration)
            kpo = float(params[self.index[0]]) - float(self.offset[0])  # kpo without this modulator's offset
            offset = push_off_offset(duration, kpo, gain=self.gain, ref=self.ref, limit=self.limit)
            self.apply(params, np.array([offset]))
        self.last = time


def push_off_step_modulator(config) -> PushOffStepModulator | None:
    """The push-off step law of ``config`` (a :class:`~biped.control.config.ControllerConfig`), None when it is off."""
    if config.push_off_step == "off":
        return None
    return PushOffStepModulator(gain=config.push_off_step_gain, ref=config.push_off_step_ref,
                                limit=config.push_off_step_limit)  # fmt: skip
