"""What makes the support hip's ki3 negative: the torso law (5) over the steps of a walk.

Eq. (5) is ``tau = kp3 e + ki3 I``, ``e = theta_sp3 - pitch`` (pitch > 0 forward;
a hip flexion torque tips the torso forward), with ``I`` the integral of ``e``
since the last support exchange (tick.py resets it when the hips swap roles),
or over the whole walk with ``[controller] torso_integral = "walk"``.
For every step of a walk this prints, as JSON: the mean pitch, the mean of the
P part ``kp3 e`` and of the I part ``ki3 I`` of the support hip's torque, the
torso's gravity torque about the hip ``m_t g (h_t / 2) sin(pitch)`` and the
swing hip's torque (whose reaction acts on the torso too).

    python research/torso_law.py --gains robust-v1 --duration 20 [--set ki3=0 --set theta_sp3=0.2]
"""

from __future__ import annotations

import argparse
import json

import numpy as np

import biped
from biped.control.gains import load_gain_set
from biped.robot.spec import RobotSpec


def steps_table(name: str, duration: float, changes: dict[str, float]) -> dict:
    gain_set = load_gain_set(name)
    gains = gain_set.gains.replace(**changes) if changes else gain_set.gains
    traj = biped.simulate(gains, duration=duration, record="full")
    spec = RobotSpec.from_mapping(gain_set.settings.get("robot", {}))
    dt = float(traj.info["control_period_s"])
    pitch = np.asarray(traj.torso_pitch)
    support = np.asarray(traj.support)
    torque = np.asarray(traj.torque)
    hip_sup = np.where(support == 0, torque[:, 0], torque[:, 2])
    hip_swg = np.where(support == 0, torque[:, 2], torque[:, 0])
    error = gains.theta_sp3 - pitch
    exchanges = np.flatnonzero(np.diff(support) != 0) + 1
    rows = []
    carried = gain_set.settings.get("controller", {}).get("torso_integral", "step") == "walk"
    whole = np.cumsum(error) * dt  # torso_integral "walk": one integral over the walk
    for a, b in zip(exchanges[:-1], exchanges[1:]):
        e = error[a:b]
        # the law's discrete integral: reset at the exchange ("step", the paper's) or the walk's
        integral = whole[a:b] if carried else np.cumsum(e) * dt
        p_part = gains.kp3 * e
        i_part = gains.ki3 * integral
        rows.append({
            "t_s": float(traj.time[a]),
            "duration_s": float((b - a) * dt),
            "pitch_mean": float(pitch[a:b].mean()),
            "pitch_start": float(pitch[a]),
            "pitch_end": float(pitch[b - 1]),
            "P_mean_Nm": float(p_part.mean()),
            "I_mean_Nm": float(i_part.mean()),
            "I_end_Nm": float(i_part[-1]),
            "support_hip_mean_Nm": float(hip_sup[a:b].mean()),
            "gravity_Nm": float((spec.torso_mass * spec.gravity * spec.torso_height / 2 * np.sin(pitch[a:b])).mean()),
            "swing_hip_mean_Nm": float(hip_swg[a:b].mean()),
        })
    steady = rows[3:] if len(rows) > 5 else rows
    mean = {k: float(np.mean([r[k] for r in steady])) for k in steady[0]} if steady else {}
    return {
        "gains": name, "changes": changes, "duration_s": duration, "fell": traj.summary["fell"],
        "balance_time_s": traj.summary["balance_time_s"], "mean_speed_mps": traj.summary["mean_speed_mps"],
        "cost_of_transport": traj.summary["cost_of_transport"], "mean_abs_pitch": float(np.abs(pitch).mean()),
        "torso_integral": "walk" if carried else "step", "kp3": gains.kp3, "ki3": gains.ki3, "theta_sp3": gains.theta_sp3,
        "steady_step_mean": mean, "steps": len(rows),
    }


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--gains", default="robust")
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--set", action="append", default=[], metavar="GAIN=VALUE")
    args = parser.parse_args(argv)
    changes = {k: float(v) for k, v in (s.split("=", 1) for s in args.set)}
    print(json.dumps(steps_table(args.gains, args.duration, changes), indent=1))


if __name__ == "__main__":
    main()
