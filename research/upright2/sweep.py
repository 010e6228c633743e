"""What stops the upright family near 0.19 rad: a gain set's 60 s walk with one or more values changed.

    python research/upright2/sweep.py GAINS SETTING [SETTING ...] [--duration 60]

A SETTING is ``name=value[,name=value...]`` (a gain of Table II, or a ``[controller]`` key such as
``torso_damping``), or ``-`` for the gain set as shipped.  For each it walks ``--duration`` s
(``biped.simulate``, the default 1 ms step, the gain set's own robot and controller) and prints
one JSON object per line: the walk's summary fields (fell, balance time, speed, cost of transport,
mean |torso pitch|, joints out of range, saturated fraction), the mean torso pitch (signed) and
its range within a step, the support and swing hips' mean and peak |torque|, the share of ticks
with a hip at its torque limit, and the steady steps' mean duration and length (from the fourth).
"""

from __future__ import annotations

import argparse
import json

import numpy as np

import biped
from biped.control.gains import NAMES, load_gain_set
from biped.robot.spec import RobotSpec


def parse(setting: str) -> tuple[dict[str, float], dict[str, float | str]]:
    gains, controller = {}, {}
    if setting == "-":
        return gains, controller
    for part in setting.split(","):
        name, value = part.split("=", 1)
        try:
            number = float(value)
        except ValueError:  # a controller mode such as start_phase=speed
            controller[name] = value
            continue
        (gains if name in NAMES else controller)[name] = number
    return gains, controller


def walk(name: str, setting: str, duration: float) -> dict:
    gain_set = load_gain_set(name)
    changes, controller = parse(setting)
    gains = gain_set.gains.replace(**changes) if changes else gain_set.gains
    if controller:
        settings = {t: dict(v) for t, v in gains.settings.items()}
        settings.setdefault("controller", {}).update(controller)
        gains = type(gains)(**gains.to_dict(), settings=settings)
    traj = biped.simulate(gains, duration=duration, record="full")
    spec = RobotSpec.from_mapping(gains.settings.get("robot", {}))
    s = traj.summary
    pitch = np.asarray(traj.torso_pitch)
    support = np.asarray(traj.support)
    torque = np.asarray(traj.torque)
    hip_sup = np.where(support == 0, torque[:, 0], torque[:, 2])
    hip_swg = np.where(support == 0, torque[:, 2], torque[:, 0])
    limit = spec.hip_torque_limit
    exchanges = np.flatnonzero(np.diff(support) != 0) + 1
    steps = list(zip(exchanges[:-1], exchanges[1:]))[3:]
    ax = np.asarray(traj.support_ankle_x)
    dt = float(traj.info["control_period_s"])
    return {
        "gains": name, "setting": setting, "duration_s": duration,
        "fell": s["fell"], "balance_time_s": s["balance_time_s"], "fall_reason": s["fall_reason"],
        "mean_speed_mps": s["mean_speed_mps"], "cost_of_transport": s["cost_of_transport"],
        "mean_abs_torso_pitch_rad": s["mean_abs_torso_pitch_rad"], "joints_out_of_range": s["joints_out_of_range"],
        "saturated_fraction": s["saturated_fraction"],
        "pitch_mean_rad": float(pitch.mean()),
        "pitch_within_step_range_rad": float(np.mean([pitch[a:b].max() - pitch[a:b].min() for a, b in steps])) if steps else None,
        "support_hip_mean_Nm": float(hip_sup.mean()), "support_hip_peak_Nm": float(np.abs(hip_sup).max()),
        "swing_hip_mean_Nm": float(hip_swg.mean()), "swing_hip_peak_Nm": float(np.abs(hip_swg).max()),
        "hip_at_limit_fraction": float(np.mean((np.abs(torque[:, 0]) >= limit - 1e-9) | (np.abs(torque[:, 2]) >= limit - 1e-9))),
        "step_duration_s": float(np.mean([(b - a) * dt for a, b in steps])) if steps else None,
        "step_length_m": float(np.mean([ax[b] - ax[a] for a, b in steps])) if steps else None,
    }


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("gains")
    parser.add_argument("settings", nargs="+")
    parser.add_argument("--duration", type=float, default=60.0)
    args = parser.parse_args(argv)
    for setting in args.settings:
        print(json.dumps(walk(args.gains, setting, args.duration)), flush=True)


if __name__ == "__main__":
    main()
