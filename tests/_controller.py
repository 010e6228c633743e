"""Helpers for the controller's tests: a leg's measurement, a gain set's parts, the Python controller
replayed against the compiled kernel tick by tick, and an opt-in law's config table and errors."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from biped.control.config import ControllerConfig
from biped.control.controller import Controller
from biped.control.gains import Gains, load_gain_set
from biped.errors import BipedError
from biped.robot.mjcf import build_model
from biped.control.fsm import Phase
from biped.robot.physics import LegState, Measurement, Physics
from biped.robot.spec import RobotSpec


def leg(**kw) -> LegState:
    """One leg's measurement: the fields given, every other one 0."""
    values = dict.fromkeys(LegState._fields, 0.0)
    values.update(kw)
    return LegState(**values)


def loading_tick(controller, *, rate, left_heel=60.0, left_toe=40.0, ankle=0.0, ankle_rate=0.0) -> float:
    """One tick in LOADING on the left leg (the new support, 0.15 rad behind vertical, its leg at ``rate`` rad/s;
    the right foot trails on its toe); returns the left ankle's torque (N m)."""
    left = leg(heel_force=left_heel, toe_force=left_toe, leg=-0.15, leg_rate=rate, ankle=ankle,
               ankle_rate=ankle_rate, knee=0.0)  # fmt: skip
    right = leg(heel_force=0.0, toe_force=20.0, leg=0.4, knee=0.3)
    torques = controller.step(Measurement(0.0, 0.0, 0.0, 0.0, 0.65, right, left))
    assert controller.state.phase == Phase.LOADING
    return torques[3]


def assert_left_out_while_off(prefix: str, on: dict) -> None:
    """An opt-in law's fields (named ``prefix...``) are not in the default config's table, so a run journalled
    before the law existed keeps its identity, and with the law ``on`` the table holds them and reads back."""
    assert not any(k.startswith(prefix) for k in ControllerConfig().to_dict())
    table = ControllerConfig(**on).to_dict()
    assert {k: table[k] for k in on} == on
    assert ControllerConfig.from_mapping(table) == ControllerConfig(**on)


def assert_one_line_config_error(table: dict, message: str) -> None:
    """A ``[controller]`` table is refused with one line that starts with ``message``."""
    with pytest.raises(BipedError) as info:
        ControllerConfig.from_mapping(table)
    assert str(info.value).startswith(message) and "\n" not in str(info.value)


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
