"""Hand-set torso law probe for helper "uprighth" (issue 17): a gain set walked with gains and [controller] keys changed.

For every combination of the ``--grid NAME=V1,V2,...`` values (a gain name such as ki3 or theta_sp3, or a
[controller] key such as torso_integral or torso_damping) and the fixed ``KEY=VALUE`` changes, walks the gain
set (with the robot, controller and initial condition it carries) for ``--duration`` s from its own start
and prints one JSON line: the balance time, whether the referee's survival rule holds
(biped.task.GaitTask.survived), the mean |torso pitch| and the mean speed.

    python research/uprighth/law_probe.py --gains robust-hold torso_integral=walk --grid ki3=2,5,10 --grid theta_sp3=0.2,0.4
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
from fall_story import load_gait  # noqa: E402

from biped.control.gains import NAMES  # noqa: E402
from biped.sim.simulate import simulate  # noqa: E402
from biped.task import GaitTask  # noqa: E402


def value(text: str):
    try:
        return float(text)
    except ValueError:
        return text


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--gains", required=True)
    parser.add_argument("settings", nargs="*", help="KEY=VALUE changes (gains or [controller] keys)")
    parser.add_argument("--grid", action="append", default=[], help="NAME=V1,V2,...")
    parser.add_argument("--duration", type=float, default=20.0)
    args = parser.parse_args()
    gains, robot, controller, initial = load_gait(args.gains)
    fixed = {k: value(v) for k, v in (s.split("=", 1) for s in args.settings)}
    axes = [(n, [value(x) for x in vs.split(",")]) for n, vs in (g.split("=", 1) for g in args.grid)]
    for combo in itertools.product(*[vs for _, vs in axes]):
        change = {**fixed, **{n: v for (n, _), v in zip(axes, combo)}}
        g = gains.replace(**{k: v for k, v in change.items() if k in NAMES})
        c = dataclasses.replace(controller, **{k: v for k, v in change.items() if k not in NAMES})
        traj = simulate(g, duration=args.duration, spec=robot, controller=c, initial=initial, record="fitness")
        s = traj.summary
        ok = GaitTask.survived(s, [st.time for st in traj.exchange_states], args.duration)[0]
        print(json.dumps({"change": change, "survived": bool(ok), "balance_time_s": round(float(s["balance_time_s"]), 2),
                          "mean_abs_torso_pitch_rad": round(float(s["mean_abs_torso_pitch_rad"]), 3),
                          "speed_m_s": round(float(s.get("distance_m", 0.0)) / max(float(s["balance_time_s"]), 1e-9), 3)}),
              flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
