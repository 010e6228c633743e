"""How the gaits fall on rough ground: the swing foot's contacts in the last steps of each falling walk.

Reproduces the walks of `biped robustness --gains G --mfpt H --mfpt-only` (the same seeds, ground,
warm-up and duration, so the same walks bit for bit: the script checks each walk's step count against
biped.experiments.metastability's), records them in full, and runs biped.sim.contacts.swing_steps on
each.  Writes every step's record (JSON) and prints, per falling walk, its last steps.

    python research/rough/diagnose.py --gains robust-floor-start --height 0.01 --out research/rough/diagnosis_rfs_0.01.json
    python research/rough/diagnose.py --set push_off_end=toe-off --set swing_foot_pitch=-0.05 --out F.json
"""

from __future__ import annotations

import argparse
import json
import sys

from biped.control.gains import load_gains
from biped.experiments.metastability import MFPTConfig, RoughWalk, rough_start
from biped.sim.config import SimConfig
from biped.sim.contacts import foot_contacts, swing_steps
from biped.sim.simulate import simulate


def walks(gains_name: str, height: float, seeds: int, controller: dict | None = None):
    """Yields (seed, summary, steps) for each rough-ground walk of the MFPT estimate."""
    gains = load_gains(gains_name)
    sim = SimConfig.for_gains(gains, {"controller": controller} if controller else None)
    config = MFPTConfig(height=height, seeds=seeds)
    start, _ = rough_start(gains, sim, config.warmup)
    runner = RoughWalk(gains, sim, height, config.duration, config.extent, start)
    for seed in range(seeds):
        kwargs = sim.nominal().replace(duration=config.duration, push=None).kwargs
        kwargs["terrain"] = runner.terrain(seed)
        traj = simulate(gains, record="full", **kwargs)
        check = runner(seed)
        if check["steps"] != traj.summary["steps"]:
            raise SystemExit(f"seed {seed}: {traj.summary['steps']} steps recorded in full, {check['steps']} by the MFPT's walk")
        yield seed, traj.summary, swing_steps(traj, foot_contacts(traj, sim.robot)), start


def _r(value, scale=1.0, digits=3):
    return None if value is None else round(scale * value, digits)


def describe(s: dict) -> str:
    """One line on one step record of swing_steps."""
    td = s["touchdown"]
    faces = [(_r(c["time_s"] - s["start_s"]), c["point"], c["swing_mode"][:2]) for c in s["contacts"] if c["on"] == "face"]
    land = td and (td["point"], td["on"], _r(td["time_s"] - s["start_s"]), td["swing_mode"][:2] + "/" + td["support_mode"][:2],
                   f"dz {_r(td['ground_dz_m'], 1000, 1)} mm", f"knee {_r(td['knee_rad'], 1, 2)}")  # fmt: skip
    return (f"step {s['step']:3d} {s['duration_s']:.3f} s, ready {_r(s['ready_s'])} release {_r(s['release_s'])}, "
            f"foot dz {_r(s['support_dz_m'], 1000, 1)} mm, length {_r(s['step_length_m'])}, speed {s['speed_mps']:.3f}, "
            f"clearance {_r(s['swing_clearance_m'], 1000, 1)} mm, faces {faces}, touchdown {land}")  # fmt: skip


#: s, a step this much longer than the nominal walk's (0.672 s for robust-floor-start on the flat) is slowed.
SLOW_STEP = 0.72  # s
#: s, a push-off contact on a face this long after the exchange is the lifted toe hitting a riser
#: (earlier ones are the toe standing at an edge when the step begins).
LIFTED = 0.05  # s
BENT_KNEE = 0.3  # rad, a touchdown with the knee bent more than this
SLIP = 0.01  # m, a support sphere sliding this far


def stubs(step: dict) -> list[dict]:
    """The swing foot's contacts on a face before its touchdown, after the toe lifted."""
    td = step["touchdown"]
    return [c for c in step["contacts"] if c["on"] == "face" and c is not td and c != td
            and (c["swing_mode"] == "SWING" or c["time_s"] - step["start_s"] > LIFTED)]  # fmt: skip


def classify(walk: dict, warmup: int = 5) -> dict:
    """What happened in a falling walk's last steps (the rules are the constants above)."""
    recs = walk["step_records"]
    last = recs[-1]
    window = recs[-4:-1]  # the three steps before the fall step
    slowed = [s for s in window if s["duration_s"] > SLOW_STEP]
    trigger = slowed[-1] if slowed else None
    after = recs[recs.index(trigger) + 1:] if trigger else window
    early = [s for s in after if s["touchdown"] and s["touchdown"]["support_mode"] in ("BALANCE", "LANDING")]
    bent = [s for s in after if s["touchdown"] and s["touchdown"]["knee_rad"] > BENT_KNEE]
    prev = recs[recs.index(trigger) - 1] if trigger and recs.index(trigger) > 0 else None
    return {
        "seed": walk["seed"],
        "steps": walk["steps"],
        "slowed_step": trigger and trigger["step"],
        "slowed_duration_s": trigger and trigger["duration_s"],
        "slowed_by_stub": bool(trigger and stubs(trigger)),
        "stub_points": trigger and sorted({(c["point"], c["swing_mode"]) for c in stubs(trigger)}),
        "landing_dz_before_slowed_m": prev and prev["touchdown"] and prev["touchdown"]["ground_dz_m"],
        "early_touchdowns_after": len(early),
        "bent_knee_touchdowns_after": len(bent),
        "last_step_length_m": recs[-2]["step_length_m"] if len(recs) > 1 else None,
        "stubs_in_last_4": sum(len(stubs(s)) for s in recs[-4:]),
        "slips_in_last_4": sum(1 for s in recs[-4:] if s["support_slide_m"] > SLIP),
        "fall_step_touchdown": last["touchdown"] and (last["touchdown"]["point"], last["touchdown"]["on"]),
    }


def summarise(result: dict, warmup: int = 5) -> dict:
    """The counts: per falling walk (classify) and over every step at risk."""
    falls = [classify(w, warmup) for w in result["walks"] if w["fell"]]
    steps = [s for w in result["walks"] for s in w["step_records"] if s["step"] > warmup + 1 and s["ended"] == "exchange"]
    with_stub = [s for s in steps if stubs(s)]
    without = [s for s in steps if not stubs(s)]

    def mean(xs):
        return round(sum(xs) / len(xs), 4) if xs else None

    return {
        "falls": len(falls),
        "falls_after_a_slowed_step": sum(1 for f in falls if f["slowed_step"]),
        "slowed_steps_with_a_stub": sum(1 for f in falls if f["slowed_by_stub"]),
        "slowed_steps_without_a_stub": sum(1 for f in falls if f["slowed_step"] and not f["slowed_by_stub"]),
        "falls_with_an_early_touchdown_after": sum(1 for f in falls if f["early_touchdowns_after"]),
        "falls_with_a_bent_knee_touchdown_after": sum(1 for f in falls if f["bent_knee_touchdowns_after"]),
        "falls_with_a_slip_in_last_4": sum(1 for f in falls if f["slips_in_last_4"]),
        "falls_with_no_stub_in_last_4": sum(1 for f in falls if not f["stubs_in_last_4"]),
        "steps_at_risk": len(steps),
        "steps_with_a_stub": len(with_stub),
        "mean_duration_with_stub_s": mean([s["duration_s"] for s in with_stub]),
        "mean_duration_without_stub_s": mean([s["duration_s"] for s in without]),
        "slowed_steps": sum(1 for s in steps if s["duration_s"] > SLOW_STEP),
        "slowed_steps_with_stub": sum(1 for s in steps if s["duration_s"] > SLOW_STEP and stubs(s)),
        "per_fall": falls,
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--gains", default="robust-floor-start")
    parser.add_argument("--height", type=float, default=0.01)
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--set", action="append", default=[], help="controller KEY=VALUE over the gain set's")
    parser.add_argument("--out", required=True, help="the summary (JSON): the counts and each fall's classification")
    parser.add_argument("--steps", help="also every step record of every walk (JSON, about 1.5 MB for 20 walks)")
    parser.add_argument("--last", type=int, default=4, help="steps printed before each fall")
    parser.add_argument("--summarise", action="store_true", help="only summarise --steps, already written")
    args = parser.parse_args(argv)
    if args.summarise:
        with open(args.steps) as f:
            summary = summarise(json.load(f))
        print(json.dumps({k: v for k, v in summary.items() if k != "per_fall"}, indent=1))
        for f in summary["per_fall"]:
            print(f)
        return 0
    controller = {}
    for item in args.set:
        key, value = item.split("=", 1)
        try:
            controller[key] = float(value)
        except ValueError:
            controller[key] = value
    result = {"gains": args.gains, "height_m": args.height, "controller": controller, "walks": []}
    for seed, summary, steps, start in walks(args.gains, args.height, args.seeds, controller):
        result["rough_start_m"] = start
        result["walks"].append({"seed": seed, "steps": summary["steps"], "fell": summary["fell"],
                                "fall_reason": summary["fall_reason"], "step_records": steps})  # fmt: skip
        print(f"seed {seed}: {summary['steps']} steps, {summary['fall_reason']}")
        if summary["fell"]:
            for s in steps[-args.last:]:
                print("  " + describe(s))
        sys.stdout.flush()
    summary = summarise(result)
    if args.steps:
        with open(args.steps, "w") as f:
            json.dump(result, f, indent=1)
    with open(args.out, "w") as f:
        json.dump({k: result[k] for k in ("gains", "height_m", "controller", "rough_start_m")} | {"summary": summary}, f, indent=1)
    print(json.dumps({k: v for k, v in summary.items() if k != "per_fall"}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
