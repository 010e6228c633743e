"""The `cruise` gain set's pieces, and issue 20's targets measured on it.

``anchors [NAME ...]``: each anchor gait's steady speed (the torso's mean
speed from 5 s to 30 s of a 30 s walk, the way ``biped walk --speed`` reports a
segment) and its 16 numbers as ``[controller] speed_anchors`` takes them:
default the shipped ``efficient``, ``sturdy`` and ``fast`` (what
biped/experiments/cruise-v1.toml holds); ``anchors upright`` gives the speed
biped/experiments/cruise.toml places ``upright`` at.  ``start``: writes ``biped/gains/cruise-start.json``, ``fast`` with
kpo + 2 N m/rad and omega_sp2 + 2 rad/s by hand (the two parameters that raise
fast's speed most, measured one at a time), the start of ``biped learn
--experiment cruise``, whose best.json is the shipped ``cruise``.

``measure [--gains NAME]``: the targets, with ``biped.simulate`` on a shipped
set (default cruise): at every
commanded speed of ``--speeds`` a 30 s walk (the speed over its last 20 s, the
mean |torso pitch| after 5 s, the joints out of range, the cost of transport,
eq. 9 and positive work only), and a 60 s schedule (default a change every 15 s);
prints one JSON document (``biped.outputs.results_document``'s shape).

``joints [--gains NAME] [--speeds ...] [--set KEY=VALUE ...]``: which joint
leaves its range in a 30 s walk at each commanded speed, when it first does,
for how many ticks, its extremes, whether its leg was then in stance or
swing, and where in the step (fractions of the step from its exchange); ``--set speed_ki=0`` takes the speed tracking out (is it the schedule
or the tracking?).

Usage:
  nice -n 10 python research/cruise.py anchors
  nice -n 10 python research/cruise.py start
  nice -n 10 python research/cruise.py measure [--gains cruise] [--speeds 0.4,0.45,...] [--schedule "0.5,0.8@15,0.4@30,0.9@45"]
  nice -n 10 python research/cruise.py joints [--gains cruise-v1] [--speeds 0.8,0.85,0.9] [--set speed_ki=0]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

import biped
from biped.control.config import ControllerConfig
from biped.control.speed import anchor_table, segment_speeds
from biped.control.command import SpeedCommand

GAINS = Path(__file__).parents[1] / "biped" / "gains"
ANCHORS = ("efficient", "sturdy", "fast")
TOP = {"kpo": 2.0, "omega_sp2": 2.0}  # N m/rad, rad/s: the hand-made fourth anchor's offsets from fast
WALK = 30.0  # s


def steady_speed(gains, controller: dict) -> float:
    """m/s, the torso's mean speed from 5 s to the end of a WALK s walk (no speed command, no tracking)."""
    config = ControllerConfig(**controller)
    traj = biped.simulate(gains, duration=WALK, controller=config)
    if traj.summary["fell"]:
        raise SystemExit(f"an anchor fell at {traj.summary['balance_time_s']:.2f} s")
    row = segment_speeds(SpeedCommand.parse(1.0), traj.time, traj.torso_com[:, 0], WALK)[0]
    return row["measured_mps"]


def anchors(names=ANCHORS) -> list[dict]:
    out = []
    for name in names:
        g = biped.load_gains(name)
        c = g.settings["controller"]
        out.append({"name": name, **anchor_table(steady_speed(g, c), g, c["balance_cd"], c["balance_cv"])})
    return out


def start() -> dict:
    fast = biped.load_gains("fast")
    top = fast.replace(**{k: getattr(fast, k) + d for k, d in TOP.items()})
    speed = steady_speed(top, fast.settings["controller"])
    doc = {
        "gains": top.to_dict(), "robot": dict(fast.settings["robot"]), "controller": dict(fast.settings["controller"]),
        "provenance": [
            f"no command makes it: fast (biped/gains/fast.json) with {', '.join(f'{k} {d:+g}' for k, d in TOP.items())}, "
            "by hand (the two gains that raise fast's speed most, measured one at a time: research/cruise.py); it "
            f"walks 30 s at {speed:.3f} m/s; the start of biped learn --experiment cruise"
        ],
    }
    (GAINS / "cruise-start.json").write_text(json.dumps(doc, indent=2) + "\n")
    return {"speed": speed}


def walk(speed: str, duration: float, gains: str = "cruise") -> dict:
    from biped.control.gains import load_gain_set

    gs = load_gain_set(gains)
    config = ControllerConfig.from_mapping({**gs.settings["controller"], "speed": speed})
    traj = biped.simulate(gs.gains, duration=duration, controller=config)
    s = traj.summary
    settled = traj.time >= 5.0
    last = segment_speeds(SpeedCommand.parse(speed), traj.time, traj.torso_com[:, 0], s["balance_time_s"],
                          settle=duration - 20.0)  # fmt: skip
    return {
        "fell": s["fell"], "balance_time_s": s["balance_time_s"], "segments": s["speed_segments"],
        "last_20_s": last[-1] if len(last) == 1 else None,
        "mean_abs_pitch_rad": float(np.abs(traj.torso_pitch[settled]).mean()) if settled.any() else None,
        "joints_out_of_range": s["joints_out_of_range"], "cost_of_transport": s["cost_of_transport"],
        "energy_J": s["energy_J"], "distance_m": s["distance_m"],
        "positive_work_J": s["energy_audit"]["motor_positive_J"] if s["energy_audit"] else None,
    }


def measure(speeds, schedule: str, gains: str = "cruise") -> dict:
    out = {"constant": {}, "schedule": None}
    for v in speeds:
        out["constant"][f"{v:g}"] = walk(f"{v}", WALK, gains)
        print(v, out["constant"][f"{v:g}"]["segments"][0], file=sys.stderr, flush=True)
    out["schedule"] = {"speed": schedule, **walk(schedule, 60.0, gains)}
    return out


def joints(gains: str, speeds, changes: dict) -> dict:
    """Per commanded speed: each joint that left its range (by more than the summary's tolerance) in a WALK s walk."""
    from biped.control.gains import load_gain_set
    from biped.robot.spec import RobotSpec
    from biped.sim.gait import RANGE_TOLERANCE
    from biped.sim.trajectory import QPOS_NAMES

    gs = load_gain_set(gains)
    out = {}
    for v in speeds:
        config = ControllerConfig.from_mapping({**gs.settings["controller"], **changes, "speed": v})
        traj = biped.simulate(gs.gains, duration=WALK, controller=config)
        spec = RobotSpec()
        exchanges = np.flatnonzero(np.diff(traj.support) != 0) + 1  # the ticks that start a step
        row = {"fell": traj.summary["fell"], "balance_time_s": traj.summary["balance_time_s"], "joints": {}}
        for leg, side in enumerate(("right", "left")):  # support 0: the right leg supports
            for joint, (low, high) in (("hip", spec.hip_range), ("ankle", spec.ankle_range)):
                q = traj.qpos[:, QPOS_NAMES.index(f"{joint}_{side}")]
                out_of_range = (q < low - RANGE_TOLERANCE) | (q > high + RANGE_TOLERANCE)
                if out_of_range.any():
                    stance = traj.support[out_of_range] == leg
                    ticks = np.flatnonzero(out_of_range)  # where in the step: a fraction of it from its exchange
                    k = np.searchsorted(exchanges, ticks, side="right") - 1
                    whole = (k >= 0) & (k + 1 < len(exchanges))
                    phase = (ticks[whole] - exchanges[k[whole]]) / (exchanges[k[whole] + 1] - exchanges[k[whole]])
                    row["joints"][f"{joint}_{side}"] = {
                        "first_s": float(traj.time[out_of_range][0]), "ticks": int(out_of_range.sum()),
                        "min_rad": float(q.min()), "max_rad": float(q.max()), "range_rad": [low, high],
                        "in_stance_fraction": float(stance.mean()),
                        "step_phase": [float(phase.min()), float(phase.max())] if phase.size else None,
                    }  # fmt: skip
        out[f"{v:g}"] = row
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="what", required=True)
    a = sub.add_parser("anchors")
    a.add_argument("names", nargs="*", default=list(ANCHORS))
    sub.add_parser("start")
    m = sub.add_parser("measure")
    m.add_argument("--gains", default="cruise")
    m.add_argument("--speeds", default="0.4,0.45,0.5,0.55,0.6,0.65,0.7,0.75,0.8,0.85,0.9")
    m.add_argument("--schedule", default="0.5,0.8@15,0.4@30,0.9@45")
    j = sub.add_parser("joints")
    j.add_argument("--gains", default="cruise")
    j.add_argument("--speeds", default="0.75,0.8,0.85,0.9")
    j.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="a [controller] setting, a number")
    args = p.parse_args(argv)
    if args.what == "anchors":
        print(json.dumps(anchors(args.names), indent=2))
    elif args.what == "start":
        print(json.dumps(start(), indent=2))
    elif args.what == "joints":
        changes = {k: float(v) for k, _, v in (item.partition("=") for item in args.set)}
        print(json.dumps(joints(args.gains, [float(v) for v in args.speeds.split(",")], changes), indent=2))
    else:
        from biped.outputs import results_document

        speeds = [float(v) for v in args.speeds.split(",")]
        command = "python research/cruise.py " + " ".join(sys.argv[1:] if argv is None else argv)
        print(json.dumps(results_document(measure(speeds, args.schedule, args.gains), command=command), indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
