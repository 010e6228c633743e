"""One-at-a-time sensitivity of a gain set's nominal walk: each gain (and learned controller constant) times
1 -/+ STEP, the walk's cost of transport (eq. 9 work over m g d) and mean speed.

Usage: python research/eco/sensitivity.py GAINS [--step 0.05] [--duration 20]

Prints JSON: the base walk, then per parameter the two walks (cot, speed, fell, joints out of range) and
d cot / d speed along it (negative: cheaper and faster in one direction, what target 2 needs).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
from fall_story import load_gait  # noqa: E402

from biped.sim.simulate import simulate  # noqa: E402


def walk(gains, robot, controller, initial, duration):
    s = simulate(gains, duration=duration, spec=robot, controller=controller, initial=initial, record="fitness").summary
    return {"cot": s["cost_of_transport"], "speed": s["mean_speed_mps"], "fell": s["fell"],
            "out_of_range": s["joints_out_of_range"]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("gains")
    parser.add_argument("--step", type=float, default=0.05)
    parser.add_argument("--duration", type=float, default=20.0)
    args = parser.parse_args()
    gains, robot, controller, initial = load_gait(args.gains)
    out = {"base": walk(gains, robot, controller, initial, args.duration), "step": args.step, "params": {}}
    names = list(gains.to_dict()) + ["balance_cd", "balance_cv"]
    for name in names:
        row = {}
        for sign in (-1, 1):
            if name in gains.to_dict():
                g = gains.replace(**{name: gains.to_dict()[name] * (1 + sign * args.step)}) if hasattr(gains, "replace") \
                    else dataclasses.replace(gains, **{name: gains.to_dict()[name] * (1 + sign * args.step)})
                row[sign] = walk(g, robot, controller, initial, args.duration)
            else:
                c = dataclasses.replace(controller, **{name: getattr(controller, name) * (1 + sign * args.step)})
                row[sign] = walk(gains, robot, c, initial, args.duration)
        lo, hi = row[-1], row[1]
        slope = None
        if not (lo["fell"] or hi["fell"]) and abs(hi["speed"] - lo["speed"]) > 1e-6:
            slope = (hi["cot"] - lo["cot"]) / (hi["speed"] - lo["speed"])
        out["params"][name] = {"minus": lo, "plus": hi, "dcot_dspeed": slope}
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
