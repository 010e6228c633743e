"""How often the mirror step changes robust-floor-start's gait angle in an unpushed walk, and by how much.

For each SETTING (``key=value[,key=value...]`` of ``[controller]`` keys on top of the gain set's table, as
research/ankle/sweep.py takes them), a 20 s unpushed walk with the setting on; every control tick (from FROM s on)
is replayed through biped.control.tick.gait_angle with the mirror step on and off, and one JSON line gives the
ticks where the cap binds, by phase, and the largest reduction of the gait angle (rad), and whether the walk's
torques equal those of the walk without the setting (bit for bit).

    python research/mirror/unpushed_use.py mirror_step=stance-lean,mirror_step_offset=0.25
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "ankle"))
from sweep import parse  # noqa: E402  (research/ankle/sweep.py's SETTING syntax)

from biped.control import tick as T
from biped.control.config import ControllerConfig
from biped.control.controller import controller_params, measurement_vector
from biped.control.fsm import LegMode
from biped.control.gains import load_gain_set
from biped.control.layout import MEASUREMENT
from biped.robot.mjcf import build_model
from biped.robot.physics import Physics
from biped.robot.spec import RobotSpec
from biped.sim.simulate import simulate


def measure(setting: str, duration: float, start: float) -> dict:
    gain_set = load_gain_set("robust-floor-start")
    base = dict(gain_set.settings["controller"])
    config = ControllerConfig(**{**base, **parse(setting)})
    off = ControllerConfig(**{**base, **parse(setting), "mirror_step": "off"})
    spec = RobotSpec(**gain_set.settings.get("robot", {}))
    traj = simulate(gain_set.gains, duration=duration, controller=config, spec=spec)
    plain = simulate(gain_set.gains, duration=duration, controller=off, spec=spec)
    p_on, p_off = controller_params(gain_set.gains, config, spec), controller_params(gain_set.gains, off, spec)
    model = build_model(spec)
    data = mujoco.MjData(model)
    physics = Physics(model, data, spec)
    binds, ticks, worst = {}, 0, 0.0
    for i in range(len(traj.time)):
        if traj.time[i] < start:
            continue
        modes = [LegMode(int(m)) for m in traj.leg_mode[i]]
        support = next((k for k, m in enumerate(modes) if m in (LegMode.LANDING, LegMode.BALANCE, LegMode.RELEASED)), None)
        if support is None:
            continue
        data.qpos[:], data.qvel[:] = traj.qpos[i], traj.qvel[i]
        data.sensordata[:] = traj.contact_force[i]
        meas = np.array(measurement_vector(physics.measure()))
        sup = MEASUREMENT.at.right if support == 0 else MEASUREMENT.at.left
        ticks += 1
        cut = T.gait_angle(meas, sup, p_off) - T.gait_angle(meas, sup, p_on)
        if cut > 0.0:
            binds[modes[support].name] = binds.get(modes[support].name, 0) + 1
            worst = max(worst, cut)
    return {"setting": setting, "from_s": start, "duration_s": duration, "support_ticks": ticks, "binds": binds,
            "largest_cut_rad": round(worst, 4), "fell": traj.summary["fell"],
            "same_torques_as_off": bool(len(traj.time) == len(plain.time) and np.array_equal(traj.torque, plain.torque))}


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("settings", nargs="+")
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--from", dest="start", type=float, default=3.0, help="s; ticks before are the start")
    args = parser.parse_args(argv)
    for setting in args.settings:
        print(json.dumps(measure(setting, args.duration, args.start)), flush=True)


if __name__ == "__main__":
    main()
