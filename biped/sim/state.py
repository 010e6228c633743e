"""SimState: a point of an episode to restart from (Poincaré sections, pushes, analysis).

A SimState holds what the next control tick depends on: MuJoCo's state
(time, qpos, qvel, the solver's warm start and the sensor readings the next
measurement will see) and the controller's memory.  :func:`biped.simulate`
with ``start=state`` continues from it bit for bit: restarting from a state
taken during an episode reproduces the rest of that episode exactly.

Trajectories carry one SimState per support exchange (``exchange_states``,
taken at the first control tick after the exchange: the Poincaré section of
the walking cycle) and the state the episode ended in (``final_state``).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import mujoco
import numpy as np

from biped.control.controller import ControllerSnapshot
from biped.errors import BipedError, check_finite_number
from biped.robot.mujoco_messages import collect_warnings


@dataclasses.dataclass(frozen=True)
class SimState:
    """One restartable instant of an episode.

    Attributes:
      time: s.
      qpos, qvel: shape (9,), the generalised state (QPOS_NAMES order).
      qacc_warmstart: shape (9,), the constraint solver's warm start.
      sensordata: shape (4,), the touch sensors as the next tick reads them.
      controller: the controller's memory at that tick, before it acts.
      nbody: the bodies of the model it was taken from (None for a state made
        by hand), so that a state of another robot is refused
        (:func:`check_start`) rather than restarted on this one.
      at_exchange: taken at the first tick after a support exchange (the
        Poincaré section, as ``exchange_states`` are): an episode started
        from it calls its modulators' ``at_exchange`` at its first tick
        (:mod:`biped.control.modulation`), as the uninterrupted walk did.
    """

    time: float
    qpos: np.ndarray
    qvel: np.ndarray
    qacc_warmstart: np.ndarray
    sensordata: np.ndarray
    controller: ControllerSnapshot
    nbody: int | None = None
    at_exchange: bool = False

    @classmethod
    def capture(cls, data: mujoco.MjData, controller: ControllerSnapshot, *, at_exchange: bool = False) -> "SimState":
        """The state of ``data`` now, with the controller's memory ``controller`` (copies, not views).

        Args:
          data: MuJoCo's data of the episode, at the start of a control tick.
          controller: the controller's memory at that tick, before it acts.
          at_exchange: the tick is the first after a support exchange.
        """
        return cls(
            time=float(data.time),
            qpos=data.qpos.copy(),
            qvel=data.qvel.copy(),
            qacc_warmstart=data.qacc_warmstart.copy(),
            sensordata=data.sensordata.copy(),
            controller=controller,
            nbody=int(data.model.nbody),
            at_exchange=at_exchange,
        )

    def apply(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Writes this state into ``data`` (and runs the kinematics for it).

        Raises:
          BipedError: if the state does not fit ``model`` or is not finite (:func:`check_start`).
        """
        for name, value, kind in (("model", model, mujoco.MjModel), ("data", data, mujoco.MjData)):
            if not isinstance(value, kind):  # was an AttributeError, or MuJoCo's many-line TypeError
                raise BipedError(f"SimState.apply's {name} must be a mujoco.{kind.__name__}, got {type(value).__name__} "
                                 f"{value!r:.40}")
        check_start(self, model)
        data.time = self.time
        data.qpos[:] = self.qpos
        data.qvel[:] = self.qvel
        with collect_warnings():  # a caller's own collection (simulate's) receives them too
            mujoco.mj_forward(model, data)
        data.qacc_warmstart[:] = self.qacc_warmstart
        data.sensordata[:] = self.sensordata

    def replace(self, **changes) -> "SimState":
        """A copy with the named fields changed, e.g. ``state.replace(qvel=faster)``."""
        return dataclasses.replace(self, **changes)


def _array(state: SimState, name: str, size: int | None) -> np.ndarray:
    """The field ``name`` as a finite float vector (of ``size`` entries, if given), or a BipedError."""
    try:
        value = np.asarray(getattr(state, name), dtype=float)
    except (TypeError, ValueError, OverflowError):  # OverflowError: an integer beyond the float range
        raise BipedError(f"the start state's {name} must be a vector of numbers, got {getattr(state, name)!r:.60}; "
                         "restart from a trajectory's final_state or exchange_states") from None  # fmt: skip
    if value.ndim != 1 or (size is not None and value.size != size):
        want = f"{size} numbers" if size is not None else "a vector"
        raise BipedError(f"the start state's {name} has shape {value.shape}, this robot needs {want}; a state "
                         "restarts only the robot it was taken from (same model), so simulate that one")  # fmt: skip
    if not np.isfinite(value).all():
        raise BipedError(f"the start state's {name} is not finite (NaN or inf at index "
                         f"{int(np.flatnonzero(~np.isfinite(value))[0])}); restart from a state of a walk that did not diverge")  # fmt: skip
    return value


def check_start(state: Any, model: mujoco.MjModel | None = None) -> SimState:
    """Returns ``state`` if it can start an episode (of ``model``), or raises one line.

    Checked: that it is a :class:`SimState` with a :class:`ControllerSnapshot`;
    that its time and vectors are finite; and, given the model, that each
    vector has the model's size (qpos ``nq``, qvel and qacc_warmstart ``nv``,
    sensordata ``nsensordata``) and that it was taken from a model with as
    many bodies (when it records ``nbody``).  A state from another robot would
    otherwise be written into this one's arrays, or run silently.

    Args:
      state: what the caller gave as the start.
      model: the model the episode runs; None checks types and finiteness only.

    Raises:
      BipedError: naming the field and what to do instead.
    """
    if not isinstance(state, SimState):
        raise BipedError(f"start must be a SimState (a trajectory's final_state or one of its exchange_states), "
                         f"got {type(state).__name__}")  # fmt: skip
    if not isinstance(state.controller, ControllerSnapshot):
        raise BipedError(f"the start state's controller must be a ControllerSnapshot, got {type(state.controller).__name__}; "
                         "restart from a trajectory's final_state or exchange_states")  # fmt: skip
    check_finite_number(state.time, "the start state's time")
    sizes = {"qpos": None, "qvel": None, "qacc_warmstart": None, "sensordata": None}
    if model is not None:
        sizes = {"qpos": model.nq, "qvel": model.nv, "qacc_warmstart": model.nv, "sensordata": model.nsensordata}
        if state.nbody is not None and state.nbody != model.nbody:
            raise BipedError(f"the start state was taken from a model of {state.nbody} bodies, this robot has "
                             f"{model.nbody}; a state restarts only the robot it was taken from, so simulate that one")  # fmt: skip
    for name, size in sizes.items():
        _array(state, name, size)
    return state
