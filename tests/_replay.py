"""The Python controller against the compiled kernel, tick by tick, on a recorded walk."""

from __future__ import annotations

import mujoco
import numpy as np

from biped.control.controller import Controller
from biped.robot.mjcf import build_model
from biped.robot.physics import Physics
from biped.robot.spec import RobotSpec


def assert_the_controller_replays(traj, gains, config, spec: RobotSpec | None = None) -> None:
    """Fed each tick's recorded state and contact forces, :class:`Controller` asks for the torques the kernel applied.

    ``traj`` is a :func:`biped.simulate` trajectory of ``gains`` under ``config`` on ``spec`` (the default
    robot when None); the walk's modulators (the start phase, a commanded speed) are not a bare
    Controller's, so ``config`` must have them off.
    """
    spec = RobotSpec() if spec is None else spec
    model = build_model(spec)
    data = mujoco.MjData(model)
    physics = Physics(model, data, spec)
    controller = Controller(gains, config=config, spec=spec)
    for i in range(len(traj.time)):
        data.qpos[:], data.qvel[:] = traj.qpos[i], traj.qvel[i]
        data.sensordata[:] = traj.contact_force[i]
        assert np.array_equal(controller.step(physics.measure()), traj.torque[i]), i
