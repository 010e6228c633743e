"""Start-speed probe for issue 17's upright-g (helper "uprightg"): per start speed, survival and balance time.

Walks a gain set (name or file) with ``[controller]`` keys overridden (``KEY=VALUE`` arguments, e.g.
``start_phase_ref=0.7 retraction=release retraction_rate=2``) from every start speed of ``--speeds``
for ``--duration`` s; prints one JSON line: the speeds survived (the referee's verdict,
biped.task.GaitTask.survived) and each walk's balance time.  With ``--random N`` and
``--set NAME=LO,HI`` (NAME a start_phase_* suffix or a full [controller] key) it draws N settings instead and prints one line
each, every speed walked (not stopped at the first fall, unlike research/floor_start/fit.py).

Usage: python research/upright_g/probe.py --gains upright-f [KEY=VALUE ...] [--random N --set ref=0.2,0.9 ...]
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
from biped.task import GaitTask  # noqa: E402

FINE = ",".join(f"{0.3 + 0.05 * k:.2f}" for k in range(19))  # 0.30, 0.35, ..., 1.20 m/s


def value(text: str):
    try:
        return float(text)
    except ValueError:
        return text


def walk_all(gains, robot, controller, initial, speeds, duration):
    ok, times = [], {}
    for v in speeds:
        traj = simulate(gains, duration=duration, spec=robot, controller=controller,
                        initial=dataclasses.replace(initial, speed=v), record="fitness")  # fmt: skip
        times[f"{v:.3f}"] = round(float(traj.summary["balance_time_s"]), 2)
        if GaitTask.survived(traj.summary, [st.time for st in traj.exchange_states], duration)[0]:
            ok.append(v)
    return ok, times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--gains", required=True)
    parser.add_argument("settings", nargs="*", help="KEY=VALUE [controller] overrides")
    parser.add_argument("--speeds", default=FINE)
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--random", type=int, default=0)
    parser.add_argument("--set", action="append", default=[],
                        help="NAME=LO,HI: a [controller] key's range (NAME a start_phase_* suffix or a full key)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    gains, robot, controller, initial = load_gait(args.gains)
    fixed = {k: value(v) for k, v in (s.split("=", 1) for s in args.settings)}
    speeds = [float(v) for v in args.speeds.split(",")]
    if not args.random:
        draws = [{}]
    else:
        rng = np.random.default_rng(args.seed)
        ranges = [(n, *map(float, r.split(","))) for n, r in (s.split("=") for s in args.set)]
        key = {n: n if hasattr(controller, n) else f"start_phase_{n}" for n, *_ in ranges}
        draws = [{key[n]: float(round(rng.uniform(lo, hi), 3)) for n, lo, hi in ranges}
                 for _ in range(args.random)]  # fmt: skip
    for draw in draws:
        setting = {**fixed, **draw}
        c = dataclasses.replace(controller, **setting)
        ok, times = walk_all(gains, robot, c, initial, speeds, args.duration)
        print(json.dumps({"gains": args.gains, "starts": len(ok), "of": len(speeds),
                          "falls_from": [v for v in speeds if v not in ok], "setting": setting,
                          "balance_time_s": times}), flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
