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

import mujoco
import numpy as np

from biped.control.controller import ControllerSnapshot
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
    """

    time: float
    qpos: np.ndarray
    qvel: np.ndarray
    qacc_warmstart: np.ndarray
    sensordata: np.ndarray
    controller: ControllerSnapshot

    @classmethod
    def capture(cls, data: mujoco.MjData, controller: ControllerSnapshot) -> "SimState":
        return cls(
            time=float(data.time),
            qpos=data.qpos.copy(),
            qvel=data.qvel.copy(),
            qacc_warmstart=data.qacc_warmstart.copy(),
            sensordata=data.sensordata.copy(),
            controller=controller,
        )

    def apply(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Writes this state into ``data`` (and runs the kinematics for it)."""
        data.time = self.time
        data.qpos[:] = self.qpos
        data.qvel[:] = self.qvel
        with collect_warnings():  # a caller's own collection (simulate's) receives them too
            mujoco.mj_forward(model, data)
        data.qacc_warmstart[:] = self.qacc_warmstart
        data.sensordata[:] = self.sensordata

    def replace(self, **changes) -> "SimState":
        return dataclasses.replace(self, **changes)
