"""How often the knee hold acts in robust-floor-start's unpushed walk, and how hard.

For each SETTING (``key=value[,key=value...]`` of ``[controller]`` keys on top of the gain set's table, as
research/ankle/sweep.py takes them; it should turn ``knee_hold`` on), a 20 s unpushed walk with the setting on;
every control tick (from FROM s on) with a leg in LANDING (the FSM's LOADING) is replayed through the measurement,
and one JSON line gives the support ticks, those where the support knee is bent past ``knee_hold_threshold`` (the
hold acts), the largest support-knee flexion there (rad) and hold torque (N m), and whether the walk's torques
equal those of the walk with ``knee_hold = "off"`` (bit for bit).

    python research/knee/unpushed_use.py knee_hold=loading,knee_hold_gain=20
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

from biped.control.config import ControllerConfig
from biped.control.controller import measurement_vector
from biped.control.fsm import LegMode
from biped.control.gains import load_gain_set
from biped.control.layout import LEG, MEASUREMENT
from biped.robot.mjcf import build_model
from biped.robot.physics import Physics
from biped.robot.spec import RobotSpec
from biped.sim.simulate import simulate


def measure(setting: str, duration: float, start: float) -> dict:
    gain_set = load_gain_set("robust-floor-start")
    base = dict(gain_set.settings["controller"])
    config = ControllerConfig(**{**base, **parse(setting)})
    off = ControllerConfig(**{**base, **parse(setting), "knee_hold": "off"})
    spec = RobotSpec(**gain_set.settings.get("robot", {}))
    traj = simulate(gain_set.gains, duration=duration, controller=config, spec=spec)
    plain = simulate(gain_set.gains, duration=duration, controller=off, spec=spec)
    model = build_model(spec)
    data = mujoco.MjData(model)
    physics = Physics(model, data, spec)
    loading, acts, worst_knee = 0, 0, 0.0
    for i in range(len(traj.time)):
        if traj.time[i] < start:
            continue
        modes = [LegMode(int(m)) for m in traj.leg_mode[i]]
        support = next((k for k, m in enumerate(modes) if m == LegMode.LANDING), None)
        if support is None:
            continue
        data.qpos[:], data.qvel[:] = traj.qpos[i], traj.qvel[i]
        data.sensordata[:] = traj.contact_force[i]
        meas = np.array(measurement_vector(physics.measure()))
        sup = MEASUREMENT.at.right if support == 0 else MEASUREMENT.at.left
        knee = float(meas[sup + LEG.at.knee])
        loading += 1
        if knee > config.knee_hold_threshold:
            acts += 1
            worst_knee = max(worst_knee, knee)
    return {"setting": setting, "from_s": start, "duration_s": duration, "loading_ticks": loading,
            "hold_acts_ticks": acts, "largest_knee_rad": round(worst_knee, 4),
            "largest_hold_Nm": round(max(config.knee_hold_gain, 0.0) * worst_knee, 3), "fell": traj.summary["fell"],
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
