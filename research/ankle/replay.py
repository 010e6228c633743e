"""Replaying an unpushed walk of robust-floor-start tick by tick, with an opt-in law on and off.

The scaffold research/knee/unpushed_use.py and research/mirror/unpushed_use.py share: walk the gain set with a
SETTING (research/ankle/sweep.py's ``key=value[,key=value...]`` syntax) and again with the law's mode ``"off"``,
then rebuild the controller's measurement vector at every support tick from the recorded state.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from collections.abc import Callable, Iterator

import mujoco
import numpy as np

from sweep import parse  # research/ankle/sweep.py (this folder is on sys.path when a script imports replay)

from biped.control.config import ControllerConfig
from biped.control.controller import measurement_vector
from biped.control.fsm import LegMode
from biped.control.gains import load_gain_set
from biped.control.layout import MEASUREMENT
from biped.robot.mjcf import build_model
from biped.robot.physics import Physics
from biped.robot.spec import RobotSpec
from biped.sim.simulate import simulate


@dataclasses.dataclass
class Pair:
    """A walk with the setting on (``traj``) and with ``law = "off"`` (``plain``), and what made them."""

    gains: object
    config: ControllerConfig
    off: ControllerConfig
    spec: RobotSpec
    traj: object
    plain: object

    def same_torques(self) -> bool:
        """Whether the two walks' torques are equal bit for bit."""
        return bool(len(self.traj.time) == len(self.plain.time) and np.array_equal(self.traj.torque, self.plain.torque))


def walk_pair(setting: str, law: str, duration: float, gain_set_name: str = "robust-floor-start") -> Pair:
    """The gain set walked ``duration`` s with ``setting`` on its own controller table, and with ``law`` off."""
    gain_set = load_gain_set(gain_set_name)
    base = dict(gain_set.settings["controller"])
    config = ControllerConfig(**{**base, **parse(setting)})
    off = ControllerConfig(**{**base, **parse(setting), law: "off"})
    spec = RobotSpec(**gain_set.settings.get("robot", {}))
    traj = simulate(gain_set.gains, duration=duration, controller=config, spec=spec)
    plain = simulate(gain_set.gains, duration=duration, controller=off, spec=spec)
    return Pair(gain_set.gains, config, off, spec, traj, plain)


def support_ticks(traj, spec: RobotSpec, start: float, modes: tuple) -> Iterator[tuple[LegMode, np.ndarray, int]]:
    """(the support leg's mode, the measurement vector, the support leg's offset in it) at every tick from
    ``start`` s on where a leg is in one of ``modes`` (the first such leg is the support leg)."""
    model = build_model(spec)
    data = mujoco.MjData(model)
    physics = Physics(model, data, spec)
    for i in range(len(traj.time)):
        if traj.time[i] < start:
            continue
        leg_modes = [LegMode(int(m)) for m in traj.leg_mode[i]]
        support = next((k for k, m in enumerate(leg_modes) if m in modes), None)
        if support is None:
            continue
        data.qpos[:], data.qvel[:] = traj.qpos[i], traj.qvel[i]
        data.sensordata[:] = traj.contact_force[i]
        meas = np.array(measurement_vector(physics.measure()))
        yield leg_modes[support], meas, MEASUREMENT.at.right if support == 0 else MEASUREMENT.at.left


def main(measure: Callable[[str, float, float], dict], doc: str, argv=None) -> None:
    """The scripts' command line: SETTING... [--duration S] [--from S], one JSON line of ``measure`` per setting."""
    parser = argparse.ArgumentParser(description=doc.splitlines()[0])
    parser.add_argument("settings", nargs="+")
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--from", dest="start", type=float, default=3.0, help="s; ticks before are the start")
    args = parser.parse_args(argv)
    for setting in args.settings:
        print(json.dumps(measure(setting, args.duration, args.start)), flush=True)
