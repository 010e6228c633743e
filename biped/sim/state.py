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


#: The coordinates of a Poincaré-section point, in support/swing terms (left
#: and right mirrored, so one step is one return of the map); rootx is left
#: out because walking is translation invariant.
SECTION_NAMES = (
    "hip_z", "pitch",
    "support_hip", "support_knee", "support_ankle", "swing_hip", "swing_knee", "swing_ankle",
    "hip_vx", "hip_vz", "pitch_rate",
    "support_hip_rate", "support_knee_rate", "support_ankle_rate",
    "swing_hip_rate", "swing_knee_rate", "swing_ankle_rate",
)  # fmt: skip
#: A typical size of each coordinate's step-to-step change, for a scaled
#: distance: 0.01 m for heights, 0.05 rad for angles, 0.1 m/s for speeds,
#: 0.5 rad/s for angular rates.
SECTION_SCALE = np.array([0.01, 0.05] + [0.05] * 6 + [0.1, 0.1, 0.5] + [0.5] * 6)


def section_vector(state: SimState) -> np.ndarray:
    """``state`` as a Poincaré-section point (SECTION_NAMES), shape (17,).

    qpos/qvel columns: rootx, rootz, rooty, then hip, knee, ankle of the
    right leg and of the left leg (biped.sim.trajectory.QPOS_NAMES).
    """
    q, v = state.qpos, state.qvel
    right, left = slice(3, 6), slice(6, 9)
    sup, swg = (right, left) if state.controller.state.support == "right" else (left, right)
    return np.concatenate([q[1:3], q[sup], q[swg], v[0:3], v[sup], v[swg]])
