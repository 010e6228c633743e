"""Hand probe of the bisecting hip: a gain set on its own robot with [robot] hip_mechanism = "bisecting",
some gains and the start speed changed, one walk each; prints one JSON line per walk (helper bisect).

    python research/bisect/hand_probe.py --gains paper --set kp3=0 --set ki3=0 --speeds 0.4,0.5,0.6 --duration 20
"""

from __future__ import annotations

import argparse
import dataclasses
import json

from biped import simulate
from biped.control.gains import load_gain_set
from biped.sim.config import SimConfig


def walk(name: str, changes: dict[str, float], speed: float | None, duration: float) -> dict:
    gain_set = load_gain_set(name)
    sim = SimConfig.for_gains(gain_set)
    gains = gain_set.gains.replace(**changes) if changes else gain_set.gains
    initial = sim.initial if speed is None else dataclasses.replace(sim.initial, speed=speed)
    spec = dataclasses.replace(sim.robot, hip_mechanism="bisecting")
    s = simulate(gains, duration=duration, spec=spec, controller=sim.controller, initial=initial).summary
    return {"gains": name, "set": changes, "start_speed_mps": initial.speed, "fell": s["fell"],
            "balance_time_s": round(s["balance_time_s"], 3), "steps": s["steps"],
            "speed_mps": round(s["mean_speed_mps"], 3), "lean_rad": round(s["mean_abs_torso_pitch_rad"], 3),
            "cot": None if s["cost_of_transport"] is None else round(s["cost_of_transport"], 3)}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--gains", action="append", required=True)
    p.add_argument("--set", action="append", default=[], help="NAME=VALUE, a gain")
    p.add_argument("--speeds", help="start speeds, m/s (default: the gain set's)")
    p.add_argument("--duration", type=float, default=20.0)
    a = p.parse_args()
    changes = {k: float(v) for k, v in (item.split("=") for item in a.set)}
    speeds = [None] if a.speeds is None else [float(v) for v in a.speeds.split(",")]
    for name in a.gains:
        for speed in speeds:
            print(json.dumps(walk(name, changes, speed, a.duration)), flush=True)


if __name__ == "__main__":
    main()
