"""Helpers for the controller's tests: a leg's measurement, a gain set's parts, and the Python controller
replayed against the compiled kernel tick by tick."""

from __future__ import annotations

import mujoco
import numpy as np

from biped.control.config import ControllerConfig
from biped.control.controller import Controller
from biped.control.gains import Gains, load_gain_set
from biped.robot.mjcf import build_model
from biped.robot.physics import LegState, Physics
from biped.robot.spec import RobotSpec


def leg(**kw) -> LegState:
    """One leg's measurement: the fields given, every other one 0."""
    values = dict.fromkeys(LegState._fields, 0.0)
    values.update(kw)
    return LegState(**values)


def gain_set_parts(name: str, **controller) -> tuple[Gains, ControllerConfig, RobotSpec]:
    """A shipped gain set's gains and robot, and its own controller table with ``controller`` on top."""
    gain_set = load_gain_set(name)
    config = ControllerConfig(**{**dict(gain_set.settings["controller"]), **controller})
    return gain_set.gains, config, RobotSpec(**gain_set.settings.get("robot", {}))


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
