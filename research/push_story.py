"""Step by step, what a push early in the step does to a gait: where the swing foot lands and with what knee.

For a gain set, the unpushed walk's support exchange 5 starts a step; a push of IMPULSE N s on the
torso COM at PHASE of that step (the referee's push time, ``biped robustness``'s phases) is walked
for 8 s, and every step from two before the push on is printed, unpushed then pushed: its start
time and duration (s), length (the support ankle's advance, m), mean forward speed (m/s), the torso
pitch at its start and its range (rad), the mean support-hip and swing-hip torques (N m) and the
fraction of ticks either hip sat at its motor limit, and the swing thigh's angle and the swing knee's
angle at touchdown (rad; a stretched knee is 0).

    python research/push_story.py upright 0.125 1.0 [--json]
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from biped.robot.spec import RobotSpec
from biped.sim.axes import step_at
from biped.sim.simulate import simulate

DURATION = 8.0  # s


def push_time(name: str, phase: float, exchange: int = 5) -> float:
    """The referee's push time (biped.sim.axes.step_at): exchange ``exchange``'s time plus ``phase`` of its step."""
    t_k, period, _, _ = step_at(simulate(name, duration=DURATION), exchange)
    return t_k + phase * period


def steps(name: str, push: tuple[float, float] | None, since: float) -> dict:
    traj = simulate(name, duration=DURATION, push=push)
    limit = RobotSpec().hip_torque_limit
    k = np.flatnonzero(np.diff(traj.support) != 0) + 1
    rows = []
    for a, b in zip(k[:-1], k[1:]):
        if traj.time[b] < since:
            continue
        sup = int(traj.support[a])
        swing = 1 - sup
        hip_sup = traj.torque[a:b, 0 if sup == 0 else 2]
        hip_swg = traj.torque[a:b, 2 if sup == 0 else 0]
        rows.append({
            "start_s": round(float(traj.time[a]), 3),
            "duration_s": round(float(traj.time[b] - traj.time[a]), 3),
            "length_m": round(float(traj.support_ankle_x[b] - traj.support_ankle_x[a]), 3),
            "speed_mps": round(float(traj.qvel[a:b, 0].mean()), 3),
            "pitch_start_rad": round(float(traj.torso_pitch[a]), 3),
            "pitch_range_rad": [round(float(traj.torso_pitch[a:b].min()), 3), round(float(traj.torso_pitch[a:b].max()), 3)],
            "support_hip_Nm": round(float(hip_sup.mean()), 2),
            "swing_hip_Nm": round(float(hip_swg.mean()), 2),
            "hip_at_limit": round(float(np.mean(np.abs(np.r_[hip_sup, hip_swg]) >= limit)), 3),
            "touchdown_thigh_rad": round(float(traj.thigh[b - 1, swing]), 3),
            "touchdown_knee_rad": round(float(traj.qpos[b - 1, 4 if swing == 0 else 7]), 3),
        })  # fmt: skip
    s = traj.summary
    return {"fell": s["fell"], "fall_reason": s["fall_reason"], "balance_time_s": s["balance_time_s"], "steps": rows}


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("name", help="a shipped gain set or a gains JSON file")
    parser.add_argument("phase", type=float, help="of the step that starts at support exchange 5, 0..1")
    parser.add_argument("impulse", type=float, help="N s, + forward")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    t = push_time(args.name, args.phase)
    out = {"gains": args.name, "push_time_s": round(t, 4), "impulse_Ns": args.impulse,
           "unpushed": steps(args.name, None, t - 1.2), "pushed": steps(args.name, (t, args.impulse), t - 1.2)}  # fmt: skip
    if args.json:
        print(json.dumps(out))
        return
    print(f"{args.name}: push {args.impulse:+g} N s at {t:.3f} s (phase {args.phase:g} of the step from exchange 5)")
    for key in ("unpushed", "pushed"):
        walk = out[key]
        print(f"  {key}: fell={walk['fell']} ({walk['fall_reason']}) balanced {walk['balance_time_s']:.2f} s")
        print("    start   T(s)   L(m)   v(m/s) pitch0 support-hip swing-hip at-limit thigh@td knee@td")
        for r in walk["steps"]:
            print(f"    {r['start_s']:6.3f} {r['duration_s']:6.3f} {r['length_m']:6.3f} {r['speed_mps']:7.3f} "
                  f"{r['pitch_start_rad']:6.3f} {r['support_hip_Nm']:10.2f} {r['swing_hip_Nm']:9.2f} "
                  f"{r['hip_at_limit']:8.3f} {r['touchdown_thigh_rad']:8.3f} {r['touchdown_knee_rad']:7.3f}")


if __name__ == "__main__":
    main()
