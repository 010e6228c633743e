"""How a gait starts (or falls) from each start speed: the first steps' hip speed, joints and torque limits, as JSON.

For every start speed (the initial condition's forward speed, the referee's start-speed axis) walks the gain set
for ``--duration`` s from that start (as ``biped robustness --start-speeds`` does) and prints: how the walk ended,
the hip's forward speed at each of the first support exchanges, the swing thigh's largest forward angle and the
stance thigh's angle over the first step, the largest knee flexion, and for each motor (TORQUE_NAMES) its peak
|torque| over the first step and the fraction of first-step ticks at its limit (hip 40 N m, ankle 20 N m unless
the gain set's robot says otherwise).

Usage: python research/starts/start_story.py --gains robust-v1 [--speeds 0.3,0.75,1.0,1.2] [--duration 6]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
from fall_story import load_gait  # noqa: E402

from biped.sim.simulate import simulate  # noqa: E402
from biped.sim.trajectory import QPOS_NAMES, TORQUE_NAMES  # noqa: E402


def story(gains_name: str, speed: float, duration: float) -> dict:
    gains, robot, controller, initial = load_gait(gains_name)
    traj = simulate(gains, duration=duration, spec=robot, controller=controller,
                    initial=dataclasses.replace(initial, speed=speed))  # fmt: skip
    s = traj.summary
    support = traj.support
    change = np.flatnonzero(np.diff(support) != 0) + 1
    first_end = int(change[0]) if len(change) else len(traj.time)  # the first step: start to the first exchange
    stance, swing = int(support[0]), 1 - int(support[0])
    knees = [QPOS_NAMES.index("knee_right"), QPOS_NAMES.index("knee_left")]
    limits = {"hip": robot.hip_torque_limit, "ankle": robot.ankle_torque_limit}
    torques = {}
    for j, name in enumerate(TORQUE_NAMES):
        limit = limits[name.split("_")[0]]
        tau = np.abs(traj.torque[:first_end, j])
        torques[name] = {"peak_Nm": round(float(tau.max()), 2), "limit_Nm": limit,
                         "at_limit_fraction": round(float(np.mean(tau >= limit - 1e-6)), 3)}  # fmt: skip
    return {
        "start_speed_mps": speed,
        "fell": s["fell"], "fall_reason": s["fall_reason"], "end_time_s": round(float(traj.time[-1]), 3),
        "steps": s["steps"],
        "first_step_s": round(float(traj.time[first_end - 1]), 3),
        "hip_vx_at_exchanges_mps": [round(float(traj.qvel[i, 0]), 3) for i in change[:6]],
        "hip_vx_min_max_first_step_mps": [round(float(traj.qvel[:first_end, 0].min()), 3),
                                          round(float(traj.qvel[:first_end, 0].max()), 3)],
        "swing_thigh_max_first_step_rad": round(float(traj.thigh[:first_end, swing].max()), 3),
        "stance_thigh_min_max_first_step_rad": [round(float(traj.thigh[:first_end, stance].min()), 3),
                                                round(float(traj.thigh[:first_end, stance].max()), 3)],
        "knee_flexion_max_first_step_rad": [round(float(traj.qpos[:first_end, k].max()), 3) for k in knees],
        "torso_pitch_min_max_first_step_rad": [round(float(traj.torso_pitch[:first_end].min()), 3),
                                               round(float(traj.torso_pitch[:first_end].max()), 3)],
        "torso_com_z_end_m": round(float(traj.torso_com[-1, 1]), 3),
        "first_step_torques": torques,
    }  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--gains", required=True)
    parser.add_argument("--speeds", default="0.3,0.4,0.75,0.8,0.9,1.0,1.2")
    parser.add_argument("--duration", type=float, default=6.0)
    args = parser.parse_args()
    speeds = [float(v) for v in args.speeds.split(",")]
    print(json.dumps({"gains": args.gains, "duration_s": args.duration,
                      "starts": [story(args.gains, v, args.duration) for v in speeds]}, indent=1))  # fmt: skip


if __name__ == "__main__":
    main()
