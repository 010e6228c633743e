"""MFPT on rough ground of robust-hold (or any gain set) with controller keys over a config, one JSON line per variant.

    python research/rough3/sweep.py "clear" "clear+pos" "clear+pos+push_off_step_gain=-30" --seeds 60

A variant is ``+``-joined modifiers over the gain set's [controller] table, key by key (the gain set's own
learned keys are inherited, as a config's [controller] table is):

* ``clear``: the swing-foot clearance, push_off_end = "toe-off", swing_foot_pitch = -0.05
  (research/rough3/clearance.toml);
* ``pos``: the push-off step law at -60 N m/rad per s, ref 0.66 s, limit 8 (research/rough3/push_off_step.toml
  without the clearance keys);
* ``KEY=VALUE``: any controller key (a number if it parses as one); ``none``: nothing.

The walks are biped robustness --mfpt's (biped.experiments.metastability.mfpt: seeds 0..N-1, up to 120 s,
5 warm-up steps on the flat), run serially; the line has the estimate over all N walks and over the first 20,
which is what ``biped robustness --gains G --config C.toml --mfpt H --mfpt-only`` reports.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from biped.analysis.metastability import estimate_mfpt
from biped.control.gains import load_gains
from biped.experiments.metastability import MFPTConfig, mfpt
from biped.sim.config import SimConfig

HERE = Path(__file__).resolve().parent
CLEAR = {"push_off_end": "toe-off", "swing_foot_pitch": -0.05}
POS = {"push_off_step": "duration", "push_off_step_gain": -60.0, "push_off_step_ref": 0.66, "push_off_step_limit": 8.0}


def parse(spec: str) -> dict:
    """The controller keys of a variant spec."""
    controller: dict = {}
    for mod in spec.split("+"):
        if mod == "clear":
            controller.update(CLEAR)
        elif mod == "pos":
            controller.update(POS)
        elif mod == "none":
            pass
        elif "=" in mod:
            key, value = mod.split("=", 1)
            try:
                controller[key] = float(value)
            except ValueError:
                controller[key] = value
        else:
            raise SystemExit(f"unknown modifier {mod!r} in {spec!r}")
    return controller


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("variants", nargs="+")
    parser.add_argument("--gains", default="robust-hold")
    parser.add_argument("--height", type=float, default=0.01)
    parser.add_argument("--seeds", type=int, default=60)
    parser.add_argument("--out", default=str(HERE / "sweep.jsonl"), help="JSON lines appended here")
    args = parser.parse_args(argv)
    gains = load_gains(args.gains)
    for spec in args.variants:
        controller = parse(spec)
        sim = SimConfig.for_gains(gains, {"controller": controller} if controller else None)
        config = MFPTConfig(height=args.height, seeds=args.seeds)
        start = time.time()
        result = mfpt(gains, config, sim=sim, executor="serial")
        walks = result.walks
        first = estimate_mfpt([w["steps"] for w in walks[:20]], [w["fell"] for w in walks[:20]], warmup=config.warmup)
        line = {"variant": spec, "gains": args.gains, "controller": controller, "height": args.height,
                "seeds": args.seeds, "summary": str(result), "estimate": result.estimate.estimate,
                "low": result.estimate.low, "high": result.estimate.high, "falls": result.estimate.falls,
                "first20": {"estimate": first.estimate, "low": first.low, "high": first.high, "falls": first.falls},
                "steps": [w["steps"] for w in walks], "wall_s": round(time.time() - start)}  # fmt: skip
        print(json.dumps(line), flush=True)
        with open(args.out, "a") as f:
            f.write(json.dumps(line) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
