"""Tick by tick (every 45 ms), both legs' lean, lean rate and foot load and the four torques after a push.

robust-floor-start with its own controller table and CONTROLLER (a Python dict literal of
``[controller]`` keys) on top; the push of IMPULSE N s at PHASE of the step from exchange 5 (the
referee's push time), printed from 0.05 s before it to 1.2 s after.  It shows whether the push-off
foot is still on the ground while law (3) pushes (docs/explanation/research/swing_timing.md section 6).

    python research/swing_timing/stall_contacts.py "{}" [--phase 0.125] [--impulse -3.5]
    python research/swing_timing/stall_contacts.py "{'push_off_timing': 'stance-rate', 'push_off_timing_gain': 4.0}"
"""

from __future__ import annotations

import argparse
import ast

import mujoco
import numpy as np

from biped.control.config import ControllerConfig
from biped.control.gains import load_gain_set
from biped.robot.physics import Physics
from biped.robot.mjcf import build_model
from biped.robot.spec import RobotSpec
from biped.sim.axes import step_at
from biped.sim.simulate import simulate
from biped.sim.trajectory import TORQUE_NAMES


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("controller", help="a dict literal of [controller] keys on top of the gain set's")
    parser.add_argument("--phase", type=float, default=0.125)
    parser.add_argument("--impulse", type=float, default=-3.5, help="N s, + forward")
    args = parser.parse_args(argv)
    gain_set = load_gain_set("robust-floor-start")
    config = ControllerConfig(**{**dict(gain_set.settings["controller"]), **ast.literal_eval(args.controller)})
    spec = RobotSpec(**gain_set.settings.get("robot", {}))
    t_k, period, _, _ = step_at(simulate(gain_set.gains, duration=8.0, controller=config, spec=spec), 5)
    push = t_k + args.phase * period
    traj = simulate(gain_set.gains, duration=8.0, controller=config, spec=spec, push=(push, args.impulse))
    print(f"push {args.impulse:+g} N s at {push:.3f} s; fell={traj.summary['fell']}")
    print(f"time: left lean, rate, foot load N | right lean, rate, foot load N | torques N m {', '.join(TORQUE_NAMES)}")
    model = build_model(spec)
    data = mujoco.MjData(model)
    physics = Physics(model, data, spec)
    for i in range(0, len(traj.time), 15):
        if not push - 0.05 <= traj.time[i] <= push + 1.2:
            continue
        data.qpos[:], data.qvel[:] = traj.qpos[i], traj.qvel[i]
        data.sensordata[:] = traj.contact_force[i]
        m = physics.measure()
        left, right = m.left, m.right
        print(f"{traj.time[i]:.3f}: {left.leg:+.3f} {left.leg_rate:+.2f} {left.heel_force + left.toe_force:4.0f} | "
              f"{right.leg:+.3f} {right.leg_rate:+.2f} {right.heel_force + right.toe_force:4.0f} | "
              f"{np.round(traj.torque[i], 2)}")  # fmt: skip


if __name__ == "__main__":
    main()
