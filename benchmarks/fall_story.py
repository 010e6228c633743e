"""How a gait falls: the leg modes, joint states and torso around one perturbed walk, as JSON.

Walks a gait file (benchmarks/gaits/*.json: gains, robot, controller) at the
default 1 ms step under one perturbation and prints, for the first tick and
every tick where a leg changes mode (biped.control.fsm.LegMode) up to the end,
the hip's forward speed, both thighs' angles from the vertical, both knees'
flexion, the torso COM height and the torso's forward lean; then how the walk
ended.  The perturbation is one of:

* ``--push PHASE:IMPULSE``: a torso push (N s) at that phase of the step that
  starts at support exchange ``--push-step`` (10, as the held-out grid) of a
  20 s nominal walk, which restarts from that exchange's state;
* ``--speed V``: the start speed (m/s);
* ``--slope DEG``: a slope.

Usage: python benchmarks/fall_story.py --gains benchmarks/gaits/robust.json (--push 0:3 | --speed 1.0 | --slope -3.5)
       [--push-step 10] [--duration 4]
"""

from __future__ import annotations

import argparse
import dataclasses
import json

import numpy as np

from biped.control.fsm import LegMode
from biped.control.gains import load_gain_set
from biped.experiments.config import ExperimentConfig
from biped.sim.simulate import simulate
from biped.sim.trajectory import QPOS_NAMES


def load_gait(name_or_path: str):
    """A gain set's gains and the robot, controller and initial condition it carries, as biped walk applies them."""
    gain_set = load_gain_set(name_or_path)
    sim = ExperimentConfig.load(None, base=gain_set.settings).sim
    return gain_set.gains, sim.robot, sim.controller, sim.initial


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--gains", required=True)
    what = parser.add_mutually_exclusive_group(required=True)
    what.add_argument("--push", help="PHASE:IMPULSE")
    what.add_argument("--speed", type=float)
    what.add_argument("--slope", type=float)
    parser.add_argument("--push-step", type=int, default=10)
    parser.add_argument("--duration", type=float, default=4.0)
    args = parser.parse_args()
    gains, robot, controller, initial = load_gait(args.gains)
    out: dict = {"gains": args.gains}
    if args.push:
        phase, impulse = (float(v) for v in args.push.split(":"))
        nominal = simulate(gains, duration=20.0, spec=robot, controller=controller, initial=initial, record="fitness")
        start = nominal.exchange_states[args.push_step]
        period = nominal.exchange_states[args.push_step + 1].time - start.time
        t = start.time + phase * period
        out["push"] = {"phase": phase, "impulse_Ns": impulse, "time_s": t, "step_period_s": period}
        traj = simulate(gains, duration=args.duration, spec=robot, controller=controller, start=start, push=(t, impulse))
    else:
        start_initial = dataclasses.replace(initial, speed=args.speed) if args.speed is not None else initial
        out["speed_mps" if args.speed is not None else "slope_deg"] = args.speed if args.speed is not None else args.slope
        traj = simulate(gains, duration=args.duration, spec=robot, controller=controller, initial=start_initial,
                        slope_deg=args.slope or 0.0)  # fmt: skip
    knees = [QPOS_NAMES.index("knee_right"), QPOS_NAMES.index("knee_left")]
    modes = traj.leg_mode
    ticks = [0] + [int(i) + 1 for i in np.flatnonzero(np.any(np.diff(modes, axis=0) != 0, axis=1))] + [len(traj.time) - 1]
    out["events"] = [
        {
            "time_s": round(float(traj.time[i]), 3),
            "modes": [LegMode(int(m)).name for m in modes[i]],
            "hip_vx_mps": round(float(traj.qvel[i, 0]), 3),
            "thighs_rad": [round(float(v), 3) for v in traj.thigh[i]],
            "knees_rad": [round(float(traj.qpos[i, k]), 3) for k in knees],
            "torso_com_z_m": round(float(traj.torso_com[i, 1]), 3),
            "torso_pitch_rad": round(float(traj.torso_pitch[i]), 3),
        }
        for i in ticks
    ]
    s = traj.summary
    out["end"] = {"fell": s["fell"], "fall_reason": s["fall_reason"], "time_s": round(float(traj.time[-1]), 3)}
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
