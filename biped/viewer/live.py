"""The Studio simulation plugin that walks the biped live, with its own controller.

:class:`LiveStepper` takes the place of Studio's default stepper
(``mujoco.studio.step_control.StepControl``, whose pause, speed and single-step
handling it inherits): on every Studio ``StepEvent`` it runs the control
ticks of a :class:`~biped.viewer.episode.LiveEpisode` that are due on the
wall clock, so the viewer shows ``biped walk``'s walk at the real control
period.  What Studio's controls do to it:

* **Pause / Run** (button, Space) and **Speed** (slider, ``-``/``=``): pause
  between ticks, or slow the wall-clock pacing down (Studio offers 100 % of
  real time at most).
* **Step Fwd** (button, Right arrow while paused): one control tick.
* **Reset** (button, Backspace) and **Reload**: the episode starts over from
  its initial condition, the controller reset too.
* **Mouse push** (double-click a body to select it, then Ctrl + right-drag
  pulls it, Ctrl + left-drag twists it): Studio turns the drag into a force on
  the body (``xfrc_applied``), which acts during the next ticks.
* **History** (the timeline slider, Step Back, Left arrow while paused):
  Studio's ``SimHistory`` puts an earlier physics state back; the stepper puts
  the controller's memory of that tick back with it, so running on from there
  walks on.
* **Noise** (Studio's Inspector): not applied; the controller sets every torque.
"""

from __future__ import annotations

import logging
import sys
import time
from typing import Callable

import numpy as np
from mujoco.studio import messages, sim, step_control

from biped.viewer.episode import LiveEpisode
from biped.viewer.messages import EpisodeStatus, SpeedEvent
from biped.viewer.pacing import Pacer

logger = logging.getLogger(__name__)

MEMORY_TICKS = 16384  # ticks (49 s at 3 ms) of controller memory kept for rewinds, more than Studio's history spans
_MEASURED_DEADBAND = 1.0  # % of real time, as Studio's own stepper


class LiveStepper(step_control.StepControl):
    """Studio's stepper, stepping whole control ticks of a live episode.

    Args:
      episode: the episode to run; its ``model`` and ``data`` are the ones
        handed to Studio (``ViewerHandle.set_model``).
      source: what the status panel calls the gains (their name or file).
      clock: the wall clock in seconds (tests pass a fake one).
    """

    def __init__(self, episode: LiveEpisode, *, source: str = "", clock: Callable[[], float] = time.monotonic):
        super().__init__()
        self.episode = episode
        self.source = source
        self.pacer = Pacer(episode.period, clock=clock)
        self._memory = np.zeros((MEMORY_TICKS, episode.memory.size))
        self._memory_tick = np.full(MEMORY_TICKS, -1, dtype=np.int64)
        self._last_time: float | None = None
        self._sent: EpisodeStatus | None = None  # the last status sent to the viewer
        self._remember()

    # --- Studio's stepping --------------------------------------------------------
    @messages.handler(priority=messages.Priority.INTERNAL)
    def _on_step(self, event: messages.StepEvent) -> None:
        """Runs the ticks that are due (replaces StepControl's mj_step pacing)."""
        if event.data is not self.episode.data:
            return  # not the biped (nothing else is ever loaded; see _on_load_model)
        with self._send_if_changes():
            self._advance()
        self._publish()
        time.sleep(0.001)  # yield to the viewer thread, as StepControl does

    def _publish(self) -> None:
        """Sends the status to the viewer when it differs from what it was sent last."""
        status = self.status()
        if status != self._sent:
            self._sent = status
            self.handle.send_to_viewer(status)

    def _advance(self) -> None:
        episode, control = self.episode, self.step_control
        if self._last_time is not None and episode.time != self._last_time:
            self._rewound()  # Studio changed the state: a history scrub or a state edit
        if control.get_pause_state() != sim.PauseState.UNPAUSED:
            self.pacer.restart()
            if control.consume_single_step_request():
                self._tick(1)
        else:
            self._tick(self.pacer.due(episode.time, control.get_speed()))
            self.pacer.advanced(episode.time)
        self._last_time = episode.time

    def advance_to(self, time_s: float) -> None:
        """Runs the episode's ticks, as fast as they compute, until its time reaches ``time_s`` (s).

        For a viewer that starts at a later moment of the walk (``biped view --at``);
        a walk that falls on the way goes on lying, as it would on screen.
        """
        remaining = round((time_s - self.episode.time) / self.episode.period)
        self._tick(max(0, remaining))
        self._last_time = self.episode.time

    def _tick(self, n: int) -> None:
        for _ in range(n):
            self.episode.tick()
            self._remember()

    def _remember(self) -> None:
        slot = self.episode.ticks % MEMORY_TICKS
        self._memory[slot] = self.episode.memory
        self._memory_tick[slot] = self.episode.ticks

    def _rewound(self) -> None:
        """After Studio put an earlier state back: the controller's memory of that tick too."""
        self.pacer.restart()
        tick = round(self.episode.time / self.episode.period)
        slot = tick % MEMORY_TICKS
        if self._memory_tick[slot] == tick:
            self.episode.rewind(tick, self._memory[slot])

    def _snapshot(self) -> messages.StepControlSnapshot:
        """Studio's step-control snapshot, with the speed this stepper achieves."""
        measured = self.pacer.measured
        if self._measured_reported < 0 or abs(measured - self._measured_reported) >= _MEASURED_DEADBAND:
            self._measured_reported = measured
        return messages.StepControlSnapshot.from_step_control(self.step_control, speed_measured=self._measured_reported)

    def status(self) -> EpisodeStatus:
        """What the biped panel shows."""
        episode = self.episode
        return EpisodeStatus(
            mode="live",
            source=self.source,
            time=round(episode.time, 2),
            steps=episode.steps,
            distance=round(episode.distance, 3),
            fall_time=episode.fall_time,
            fall_reason=episode.fall_reason,
            speed=round(self.pacer.measured),
            commanded_speed=None if episode.commanded_speed is None else round(episode.commanded_speed, 3),
            measured_speed=None if episode.measured_speed is None else round(episode.measured_speed, 3),
        )

    @messages.handler
    def _on_speed(self, event: SpeedEvent) -> bool:
        """The panel's + / - : the commanded speed's target moves by the event's delta from now on (said on stderr)."""
        target = self.episode.change_speed(event.delta)
        if target is not None:
            print(f"biped view: commanded speed {target:.2f} m/s from {self.episode.time:.2f} s", file=sys.stderr, flush=True)
        self._publish()
        return True

    # --- starting over ------------------------------------------------------------
    @messages.handler(priority=messages.Priority.INTERNAL - 1)  # after ViewerHandle's and SimHistory's
    def _on_reset(self, _: messages.ResetEvent) -> None:
        """Reset: the initial condition and a new controller (ViewerHandle only zeroes the data)."""
        self.episode.reset()
        self._memory_tick[:] = -1
        self._remember()
        self.pacer.restart()
        self._last_time = self.episode.time
        self._publish()

    @messages.handler
    def _announce(self, _: messages.PostModelEvent) -> None:
        self._sent = None  # a new model on the viewer: tell it again
        self._publish()

    @messages.handler
    def _on_load_model(self, event: messages.LoadModelEvent) -> bool:
        """Reload starts the episode over; a model dropped on the page is not loaded."""
        if event.path:
            logger.warning("biped view shows the biped only; not loading %s", event.path)
        else:
            self.handle.dispatch(messages.ResetEvent())
        return True
