"""The push-off foot's ground contact, tick by tick, in the last steps of falling MFPT walks (rough.md section 13).

    python research/rough4/chatter.py [--gains G] [--set KEY=VALUE ...] SEED...

Re-walks the MFPT walks of ``SEED`` (biped.experiments.metastability's RoughWalk: the referee's ground, warm-up and
120 s; each walk's step count is checked against the MFPT's own), recorded in full, over robust-hold with the
clearance and the re-fitted push-off step law by default (research/rough3/push_off_step_refit.toml).  For each of
the last three steps that end in an exchange it prints the old support foot's (the push-off foot's) contact per
recorded tick from the exchange on (``#`` heel + toe force above contact_threshold, ``.`` not), the tick of its
lift-off (the first run of three ticks or more in the air) and how many times it touches the ground again after it
before the next exchange; and one JSON line per walk.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from biped.control.gains import load_gains
from biped.experiments.metastability import MFPTConfig, RoughWalk, rough_start
from biped.sim.config import SimConfig
from biped.sim.simulate import simulate

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "rough" / "timing"))
from sweep import key_value  # noqa: E402  research/rough/timing/sweep.py's KEY=VALUE

REFIT = {"push_off_end": "toe-off", "swing_foot_pitch": -0.05, "push_off_step": "duration",
         "push_off_step_gain": -90.0, "push_off_step_ref": 0.69, "push_off_step_limit": 8.0}  # fmt: skip


def contact_runs(touching: np.ndarray) -> tuple[int | None, int]:
    """(tick of lift-off: the first of three or more ticks in the air, touches of the ground after it)."""
    air = ~touching
    for i in range(len(air) - 2):
        if air[i] and air[i + 1] and air[i + 2]:
            after = touching[i:]
            return i, int(np.sum(after[1:] & ~after[:-1]))
    return None, 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("seeds", nargs="+", type=int)
    parser.add_argument("--gains", default="robust-hold")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    args = parser.parse_args(argv)
    controller = dict(REFIT)
    for item in args.set:
        controller.update(key_value(item))
    gains = load_gains(args.gains)
    sim = SimConfig.for_gains(gains, {"controller": controller})
    config = MFPTConfig(height=0.01, seeds=max(args.seeds) + 1)
    start, _ = rough_start(gains, sim, config.warmup)
    runner = RoughWalk(gains, sim, 0.01, config.duration, config.extent, start)
    threshold = sim.controller.contact_threshold
    for seed in args.seeds:
        kwargs = sim.nominal().replace(duration=config.duration, push=None).kwargs
        kwargs["terrain"] = runner.terrain(seed)
        traj = simulate(gains, record="full", **kwargs)
        if runner(seed)["steps"] != traj.summary["steps"]:
            raise SystemExit(f"seed {seed}: not the MFPT's walk")
        support, force, time = np.asarray(traj.support), np.asarray(traj.contact_force), np.asarray(traj.time)
        exchanges = list(np.nonzero(np.diff(support) != 0)[0] + 1)
        tick = float(time[1] - time[0])
        print(f"seed {seed}: {traj.summary['steps']} steps, fell {traj.summary['fell']}, ticks of {1000 * tick:g} ms")
        steps = []
        for i0, i1 in zip(exchanges[-4:-1], exchanges[-3:]):
            old = int(support[i0 - 1])
            touching = force[i0:i1, 2 * old] + force[i0:i1, 2 * old + 1] > threshold
            lift, touches = contact_runs(touching)
            steps.append({"t_s": round(float(time[i0]), 3), "duration_s": round(float(time[i1] - time[i0]), 3),
                          "lift_off_s": None if lift is None else round(lift * tick, 3), "touches_after": touches})  # fmt: skip
            print(f"  step at {time[i0]:.2f} s ({time[i1] - time[i0]:.3f} s): lift-off "
                  f"{'-' if lift is None else f'{lift * tick:.3f} s'}, {touches} touches after it\n    "
                  + "".join("#" if x else "." for x in touching[:90]))  # fmt: skip
        print(json.dumps({"seed": seed, "steps": traj.summary["steps"], "controller": controller, "last_steps": steps}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
