"""Fit the start phase's constants ([controller] start_phase_*) for a gain set on a fine grid of start speeds.

A probe for issue 17's target 4 (research/starts/start_phase_law.py's idea, but through the shipped
controller setting rather than a probe modulator): for each combination of the grids given as
``--set NAME=V1,V2,...`` (NAME one of ref, duration, torso, gait, kw2, kp2: the ``start_phase_NAME``
settings) it walks the gain set with ``[controller] start_phase = "speed"`` from every start speed of
``--speeds`` for ``--duration`` s and counts the walks that survive (the referee's verdict,
biped.task.GaitTask.survived: no fall and a support exchange in the last quarter); settings not named keep
the gain set's values (the defaults when it has none).  Ties are broken by ``--tiebreak`` speeds (a
second grid, e.g. the midpoints).  Prints JSON: every combination, best first.

With ``--random N`` the grids are ranges LO,HI instead and N combinations are drawn from them (seed
``--seed``); each stops at its first fall, the speeds walked from the fastest down ("starts" then counts
the speeds before the first fall).

Usage: python research/floor_start/fit.py --gains robust-floor --set gait=1.4,1.8 --set kp2=67 \
         [--speeds 0.3,0.35,...,1.2] [--tiebreak 0.325,...] [--duration 20]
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

from biped.sim.simulate import simulate  # noqa: E402
from biped.task import GaitTask  # noqa: E402

FINE = ",".join(f"{0.3 + 0.05 * k:.2f}" for k in range(19))  # 0.30, 0.35, ..., 1.20 m/s


def starts(gains, robot, controller, initial, speeds, duration, first_fall=False):
    """The speeds of ``speeds`` from which the walk survives ``duration`` s (up to the first fall if ``first_fall``)."""
    ok = []
    for v in speeds:
        traj = simulate(gains, duration=duration, spec=robot, controller=controller,
                        initial=dataclasses.replace(initial, speed=v), record="fitness")  # fmt: skip
        if GaitTask.survived(traj.summary, [st.time for st in traj.exchange_states], duration)[0]:
            ok.append(v)
        elif first_fall:
            break
    return ok


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--gains", required=True)
    parser.add_argument("--set", action="append", default=[], help="NAME=V1,V2,... (start_phase_NAME values)")
    parser.add_argument("--speeds", default=FINE)
    parser.add_argument("--tiebreak", default="")
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--top", type=int, default=8)
    parser.add_argument("--random", type=int, default=0,
                        help="N: instead of the grid, N combinations drawn uniformly between each --set NAME=LO,HI; "
                        "the speeds are walked from the fastest down and a combination stops at its first fall")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    names, grids = [], []
    for item in args.set:
        name, values = item.split("=")
        names.append(name)
        grids.append([float(v) for v in values.split(",")])
    speeds = [float(v) for v in args.speeds.split(",")]
    tiebreak = [float(v) for v in args.tiebreak.split(",")] if args.tiebreak else []
    gains, robot, controller, initial = load_gait(args.gains)
    results = []
    if args.random:
        rng = np.random.default_rng(args.seed)
        combos = [tuple(float(round(rng.uniform(lo, hi), 3)) for lo, hi in grids) for _ in range(args.random)]
        speeds = sorted(speeds, reverse=True)
    else:
        combos = list(itertools.product(*grids))
    for combo in combos:
        setting = {f"start_phase_{n}": v for n, v in zip(names, combo)}
        c = dataclasses.replace(controller, start_phase="speed", **setting)
        ok = starts(gains, robot, c, initial, speeds, args.duration, first_fall=bool(args.random))
        falls = [v for v in speeds if v not in ok]
        row = {"starts": len(ok), "falls_from": falls[:1] if args.random else falls, "setting": setting}
        if tiebreak and len(ok) == len(speeds):
            ok2 = starts(gains, robot, c, initial, tiebreak, args.duration)
            row["tiebreak_starts"] = len(ok2)
            row["tiebreak_falls_from"] = [v for v in tiebreak if v not in ok2]
        results.append(row)
        print(json.dumps(row), file=sys.stderr, flush=True)
    results.sort(key=lambda r: (r["starts"], r.get("tiebreak_starts", -1)), reverse=True)
    base = {f: getattr(controller, f) for f in ("start_phase_ref", "start_phase_duration", "start_phase_torso",
                                                 "start_phase_gait", "start_phase_kw2", "start_phase_kp2")}  # fmt: skip
    print(json.dumps({"gains": args.gains, "duration_s": args.duration, "speeds": speeds, "tiebreak": tiebreak,
                      "unnamed_settings": base, "combinations": len(results), "best": results[: args.top]},
                     indent=1))  # fmt: skip


if __name__ == "__main__":
    main()
