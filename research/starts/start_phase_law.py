"""One start-phase law for every start speed?  Offsets proportional to the start speed's distance from a reference.

A probe for issue 17's target 4, not a controller mechanism: for each combination of the coefficient grids it walks
the gain set from every start speed of ``--speeds`` with offsets ``c_i (v0 - v_ref)`` on the named PARAMS entries
(c_i in the parameter's unit per m/s, v0 the start speed, v_ref ``--ref``) plus ``f_j max(0, v0 - v_ref)`` on
those of ``--fast`` (only faster starts move them), held from t = 0 until UNTIL s
(research/starts/start_phase_probe.py's StartPhase), and prints, as JSON, the combinations that start from the
most speeds (the speeds they start from, of ``--duration`` s walks).

Usage: python research/starts/start_phase_law.py --gains robust-v1 --coef theta_sp2=0,1.33 --coef theta_sp3=0.67 \
         --fast kw2=6.7 --fast kp2=67 --until 0.6,0.8 [--ref 0.75] [--speeds 0.3,0.4,...,1.2]
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
sys.path.insert(0, str(Path(__file__).resolve().parent))
from fall_story import load_gait  # noqa: E402
from start_phase_probe import StartPhase  # noqa: E402

from biped.sim.simulate import simulate  # noqa: E402


def _grid(items):
    names, grids = [], []
    for item in items or ():
        name, values = item.split("=")
        names.append(name)
        grids.append([float(v) for v in values.split(",")])
    return names, grids


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--gains", required=True)
    parser.add_argument("--coef", action="append", required=True, help="NAME=C1,C2,... (unit per m/s)")
    parser.add_argument("--fast", action="append", help="NAME=F1,F2,... (unit per m/s above v_ref)")
    parser.add_argument("--until", required=True, help="T1,T2,...: s")
    parser.add_argument("--ref", type=float, default=0.75, help="v_ref, m/s")
    parser.add_argument("--speeds", default="0.3,0.4,0.5,0.6,0.7,0.8,0.9,1.0,1.1,1.2")
    parser.add_argument("--duration", type=float, default=6.0)
    args = parser.parse_args()
    cnames, cgrids = _grid(args.coef)
    fnames, fgrids = _grid(args.fast)
    untils = [float(v) for v in args.until.split(",")]
    speeds = [float(v) for v in args.speeds.split(",")]
    gains, robot, controller, initial = load_gait(args.gains)
    results = []
    for combo in itertools.product(*cgrids, *fgrids, untils):
        coefs, fixed, until = combo[: len(cnames)], combo[len(cnames) : -1], combo[-1]
        started = []
        for v in speeds:
            offsets = [c * (v - args.ref) for c in coefs] + [f * max(0.0, v - args.ref) for f in fixed]
            phase = StartPhase(cnames + fnames, offsets, until)
            traj = simulate(gains, duration=args.duration, spec=robot, controller=controller,
                            initial=dataclasses.replace(initial, speed=v), record="fitness", modulators=[phase])  # fmt: skip
            if not traj.summary["fell"]:
                started.append(v)
        results.append({"starts": len(started), "speeds": started, "coef_per_mps": dict(zip(cnames, coefs)),
                        "fast_per_mps": dict(zip(fnames, fixed)), "until_s": until})  # fmt: skip
    results.sort(key=lambda r: r["starts"])
    print(json.dumps({"gains": args.gains, "ref_mps": args.ref, "duration_s": args.duration,
                      "speeds": speeds, "combinations": len(results), "best": results[-5:][::-1]}, indent=1))  # fmt: skip


if __name__ == "__main__":
    main()
