"""The swing leg through a stall: per 30 ms, the support leg's lean, rate and knee, the swing thigh, knee, leg angle and
load, the gait angle with the mirror step off and on, and the swing hip's torque.

robust-floor-start (its own controller table, CONTROLLER on top: a Python dict literal of ``[controller]`` keys),
pushed IMPULSE N s at PHASE of the step from exchange 5 (the referee's push time, as research/ankle/stall_feet.py).
"gait off" is biped.control.tick.gait_angle with ``mirror_step`` off (the balance feedback's), "on" with the
table as given.

    python research/mirror/trace.py "{'loading_ankle': 'stance-rate', 'loading_ankle_gain': 20.0, \
'loading_ankle_ref': 0.6, 'mirror_step': 'stance-lean'}" 0.125 -3.5
"""

from __future__ import annotations

import argparse
import ast

import mujoco
import numpy as np

from biped.control import tick as T
from biped.control.config import ControllerConfig
from biped.control.controller import controller_params, measurement_vector
from biped.control.fsm import LegMode
from biped.control.gains import load_gain_set
from biped.control.layout import MEASUREMENT
from biped.robot.mjcf import build_model
from biped.robot.physics import Physics
from biped.robot.spec import RobotSpec
from biped.sim.axes import step_at
from biped.sim.simulate import simulate


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("controller", help="a dict literal of [controller] keys on top of the gain set's")
    parser.add_argument("phase", type=float, help="of the step from exchange 5")
    parser.add_argument("impulse", type=float, help="N s, + forward")
    args = parser.parse_args(argv)
    extra = ast.literal_eval(args.controller)
    gain_set = load_gain_set("robust-floor-start")
    base = dict(gain_set.settings["controller"])
    config = ControllerConfig(**{**base, **extra})
    spec = RobotSpec(**gain_set.settings.get("robot", {}))
    t_k, period, _, _ = step_at(simulate(gain_set.gains, duration=8.0, controller=config, spec=spec), 5)
    push = t_k + args.phase * period
    traj = simulate(gain_set.gains, duration=8.0, controller=config, spec=spec, push=(push, args.impulse))
    print(f"push {args.impulse:+g} N s at {push:.3f} s; fell={traj.summary['fell']}")
    p_on = controller_params(gain_set.gains, config, spec)
    p_off = controller_params(gain_set.gains, ControllerConfig(**{**base, **extra, "mirror_step": "off"}), spec)
    model = build_model(spec)
    data = mujoco.MjData(model)
    physics = Physics(model, data, spec)
    for i in range(0, len(traj.time), 10):
        t = traj.time[i]
        if not push - 0.03 <= t <= push + 0.9:
            continue
        data.qpos[:], data.qvel[:] = traj.qpos[i], traj.qvel[i]
        data.sensordata[:] = traj.contact_force[i]
        m = physics.measure()
        meas = np.array(measurement_vector(m))
        modes = [LegMode(int(x)) for x in traj.leg_mode[i]]
        s = next((k for k, x in enumerate(modes) if x in (LegMode.LANDING, LegMode.BALANCE, LegMode.RELEASED)), 0)
        support, swing = (m.right, m.left) if s == 0 else (m.left, m.right)
        sup = MEASUREMENT.at.right if s == 0 else MEASUREMENT.at.left
        print(f"{t:.3f} {modes[s].name[:4]} support lean {support.leg:+.3f} rate {support.leg_rate:+.2f} knee {support.knee:+.3f} | swing "
              f"thigh {swing.thigh:+.3f} knee {swing.knee:+.3f} leg {swing.leg:+.3f} "
              f"load {swing.heel_force + swing.toe_force:4.0f} | gait off {T.gait_angle(meas, sup, p_off):+.3f} "
              f"on {T.gait_angle(meas, sup, p_on):+.3f} | swing hip {traj.torque[i, 0 if s == 1 else 2]:+.2f} N m")


if __name__ == "__main__":
    main()
