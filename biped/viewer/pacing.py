"""Real-time pacing: how many control ticks are due on the wall clock.

MuJoCo Studio's own stepper (``mujoco.studio.step_control.StepControl``)
advances the physics by single ``mj_step`` calls, but the biped's controller
acts once per control period, between whole groups of physics steps.  So the
viewer paces in control ticks instead: :class:`Pacer` anchors the simulated
time to the wall clock when the run starts (or the speed changes, or the state
jumps), and hands out the ticks that are due since, at the speed the user
picked in Studio (a percentage of real time).
"""

from __future__ import annotations

import math
import time
from typing import Callable

MAX_LAG = 0.25  # s of wall time; when the simulation falls further behind, it drops the debt instead of racing
MEASURE_WINDOW = 0.5  # s of wall time over which the achieved speed is measured


class Pacer:
    """Hands out control ticks in step with the wall clock.

    Args:
      period: s, simulated time per tick.
      clock: the wall clock, seconds (``time.monotonic``; tests pass a fake).
    """

    def __init__(self, period: float, *, clock: Callable[[], float] = time.monotonic):
        self.period = float(period)
        self.clock = clock
        self._anchor: tuple[float, float, float] | None = None  # wall s, sim s, speed %
        self._window: tuple[float, float] | None = None  # wall s, sim s at the window's start
        self.measured = -1.0  # % of real time achieved over the last window; negative until known

    def restart(self) -> None:
        """Forgets the anchor and the measured speed (after a pause, a reset or a jump of the simulated time)."""
        self._anchor = None
        self._window = None
        self.measured = -1.0

    def due(self, sim_time: float, speed: float) -> int:
        """How many ticks to run now.

        Args:
          sim_time: s, the simulated time now.
          speed: % of real time (100: real time).

        Returns:
          The number of ticks that bring the simulation up to the wall clock,
          at most ``MAX_LAG`` of wall time's worth (the rest is dropped, so a
          slow machine runs slower than real time instead of freezing).
        """
        now = self.clock()
        if self._anchor is None or self._anchor[2] != speed:
            self._anchor = (now, sim_time, speed)
            self._window = (now, sim_time)
            return 0
        wall0, sim0, _ = self._anchor
        rate = speed / 100.0
        behind = sim0 + (now - wall0) * rate - sim_time  # s of simulated time
        most = max(1, math.ceil(MAX_LAG * rate / self.period))
        n = max(0, math.floor(behind / self.period + 1e-9))
        if n > most:  # too far behind: run what fits, then start counting again from here
            self._anchor = (now, sim_time + most * self.period, speed)
            n = most
        return n

    def advanced(self, sim_time: float) -> None:
        """Reports the simulated time after the ticks ran, for the measured speed."""
        now = self.clock()
        if self._window is None:
            self._window = (now, sim_time)
            return
        wall0, sim0 = self._window
        if now - wall0 >= MEASURE_WINDOW:
            self.measured = 100.0 * (sim_time - sim0) / (now - wall0)
            self._window = (now, sim_time)
