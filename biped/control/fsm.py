"""The finite-state machine of the walking cycle (the paper's Fig. 2).

The machine's state is which leg supports the robot and in which phase of the
step it is:

* ``LOADING``: from Support Exchange until Support Ready.  The new support
  foot has struck the ground with its heel and is rolling flat; its ankle is
  passive.  The previous support ankle pushes off (eq. 3) and its hip already
  swings (eq. 4).
* ``BALANCE``: from Support Ready until the swing leg is at the gait angle
  with its knee stretched.  The support ankle balances the inverted pendulum
  (eq. 1), the swing ankle keeps the foot parallel to the ground (eq. 2).
* ``RELEASE``: the swing leg is ready to accept the support ("its knee is
  stretched so that it could accept support for next step"), so the support
  ankle stops holding the leg vertical and lets the robot fall forward onto
  the swing foot.  The paper leaves this phase's ankle law open; releasing it
  (zero torque, the spring alone) is our reading of "this policy will
  continue until...".
* ``FALLEN``: Robot Falling fired; the episode ends.

The support hip runs eq. (5) in every phase.  Support Exchange is tested only
outside ``LOADING``: the foot pushing off is not yet a swing foot, and this
keeps the two filtered forces from trading places back and forth right after
a heel strike.

The state is a frozen value and :func:`transition` a pure function, so the
machine is tested without MuJoCo.
"""

from __future__ import annotations

from biped._jit import jitable

import dataclasses
import enum
from typing import NamedTuple


class Phase(enum.IntEnum):
    LOADING = 0
    BALANCE = 1
    RELEASE = 2
    FALLEN = 3


class LegMode(enum.IntEnum):
    """What one leg is doing; recorded per leg in every trajectory."""

    SWING = 0  # hip eq. (4), ankle eq. (2)
    PUSH_OFF = 1  # hip eq. (4), ankle eq. (3)
    LANDING = 2  # support, hip eq. (5), ankle passive
    BALANCE = 3  # support, hip eq. (5), ankle eq. (1)
    RELEASED = 4  # support, hip eq. (5), ankle passive
    FALLEN = 5


class Events(NamedTuple):
    """The events seen at one control tick."""

    support_exchange: bool = False
    support_ready: bool = False
    swing_leg_ready: bool = False  # gait angle reached and knee stretched
    falling: bool = False


@dataclasses.dataclass(frozen=True)
class FsmState:
    support: str = "right"  # "right" or "left"
    phase: Phase = Phase.BALANCE
    steps: int = 0  # support exchanges so far

    @property
    def swing(self) -> str:
        return "left" if self.support == "right" else "right"

    def leg_mode(self, side: str) -> LegMode:
        return LegMode(leg_mode_code(int(self.phase), 0 if self.support == "right" else 1, 0 if side == "right" else 1))


# The same states as plain integers, for next_phase and the compiled tick.
LOADING, BALANCE, RELEASE, FALLEN = int(Phase.LOADING), int(Phase.BALANCE), int(Phase.RELEASE), int(Phase.FALLEN)
RIGHT, LEFT = 0, 1  # support leg codes


@jitable
def next_phase(
    phase: int, support: int, steps: int, exchange: bool, ready: bool, swing_ready: bool, falling: bool
) -> tuple[int, int, int]:
    """The transition rules on integer codes: (phase, support, steps) after one tick.

    At most one transition per control tick; FALLEN is terminal.
    """
    if phase == FALLEN:
        return phase, support, steps
    if falling:
        return FALLEN, support, steps
    if phase != LOADING and exchange:
        return LOADING, 1 - support, steps + 1
    if phase == LOADING and ready:
        return BALANCE, support, steps
    if phase == BALANCE and swing_ready:
        return RELEASE, support, steps
    return phase, support, steps


@jitable
def leg_mode_code(phase: int, support: int, side: int) -> int:
    """The LegMode (as an int) of leg ``side`` (0 right, 1 left)."""
    if phase == FALLEN:
        return 5  # LegMode.FALLEN
    if side == support:
        return 2 + phase  # LANDING, BALANCE, RELEASED
    return 1 if phase == LOADING else 0  # PUSH_OFF, SWING


def transition(state: FsmState, events: Events) -> FsmState:
    """The next state; at most one transition per control tick."""
    phase, support, steps = next_phase(
        int(state.phase),
        RIGHT if state.support == "right" else LEFT,
        state.steps,
        events.support_exchange,
        events.support_ready,
        events.swing_leg_ready,
        events.falling,
    )
    new = FsmState(support="right" if support == RIGHT else "left", phase=Phase(phase), steps=steps)
    return state if new == state else new
