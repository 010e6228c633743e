"""Would a start phase rescue a start speed?  Offsets on controller parameters for the first seconds, searched on a grid.

A probe for issue 17's target 4 (starts from 0.3-1.2 m/s), not a controller mechanism: it walks a gain set from
one start speed (the initial condition's forward speed, as ``biped robustness --start-speeds`` does) with an
OffsetModulator (biped.control.modulation) that moves the named PARAMS entries by fixed offsets from t = 0 until
UNTIL s, then puts them back; every combination of the grids is walked for ``--duration`` s.  It prints, as JSON,
how many combinations survived and the five that balanced longest (balance time s, steps, offsets, until).  If
none survives, no start phase of that form (offsets on those parameters, held that long) rescues the start.

Usage: python research/starts/start_phase_probe.py --gains robust-v1 --speed 0.3 \
         --offset theta_sp3=-0.2,0 --offset kpo=0,10,20 --until 0.3,0.6 [--duration 6]
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
from fall_story import load_gait  # noqa: E402

from biped.control.modulation import OffsetModulator  # noqa: E402
from biped.sim.simulate import simulate  # noqa: E402


class StartPhase(OffsetModulator):
    """Moves ``names`` by ``offsets`` while the episode's time is below ``until`` s, then by nothing."""

    def __init__(self, names, offsets, until: float):
        super().__init__(names)
        self.offsets, self.until, self.on = np.array(offsets, dtype=float), until, None

    def reset(self, params0: np.ndarray) -> None:
        super().reset(params0)
        self.on = None

    def at_tick(self, tick: int, time: float, params: np.ndarray) -> None:
        on = time < self.until
        if on != self.on:
            self.apply(params, self.offsets if on else np.zeros(len(self.names)))
            self.on = on


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--gains", required=True)
    parser.add_argument("--speed", type=float, required=True, help="start speed, m/s")
    parser.add_argument("--offset", action="append", required=True, help="NAME=V1,V2,... (the parameter's unit)")
    parser.add_argument("--until", required=True, help="T1,T2,...: how long the offsets are held, s")
    parser.add_argument("--duration", type=float, default=6.0)
    args = parser.parse_args()
    names, grids = [], []
    for item in args.offset:
        name, values = item.split("=")
        names.append(name)
        grids.append([float(v) for v in values.split(",")])
    untils = [float(v) for v in args.until.split(",")]
    gains, robot, controller, initial = load_gait(args.gains)
    start = dataclasses.replace(initial, speed=args.speed)
    results = []
    for combo in itertools.product(*grids, untils):
        phase = StartPhase(names, combo[:-1], combo[-1])
        traj = simulate(gains, duration=args.duration, spec=robot, controller=controller, initial=start,
                        record="fitness", modulators=[phase])  # fmt: skip
        s = traj.summary
        results.append({"balance_time_s": round(float(s["balance_time_s"]), 3), "steps": s["steps"],
                        "survived": not s["fell"], "offsets": dict(zip(names, combo[:-1])), "until_s": combo[-1]})  # fmt: skip
    results.sort(key=lambda r: (r["balance_time_s"], r["steps"]))
    print(json.dumps({"gains": args.gains, "start_speed_mps": args.speed, "duration_s": args.duration,
                      "combinations": len(results), "survived": sum(r["survived"] for r in results),
                      "longest": results[-5:][::-1]}, indent=1))  # fmt: skip


if __name__ == "__main__":
    main()
