"""MFPT on rough ground of gain sets with the opt-in step-timing laws, one JSON line per variant.

    python research/rough/timing/sweep.py rfs rfs+clear rfs+st:-3:0 rfs+clear+sf rough-a-clear+st:3:0 ...

A variant is a base, ``rfs`` (robust-floor-start), ``rough-a`` (research/rough/rough-a_best.json,
which has the clearance on) or ``rough-b`` (timing/rough-b_best.json: clearance and push_off_step on),
then modifiers over its [controller] table, key by key:

* ``+clear``: the swing-foot clearance, push_off_end = "toe-off", swing_foot_pitch = -0.05
  (research/rough/clearance.toml); ``-clear``: the paper's, "ready" and 0 (timing/noclearance.toml).
* ``+st:A:B``: swing_timing = "stance-rate", swing_timing_gain = A, swing_timing_gain_below = B
  (docs/explanation/research/swing_timing.md; -3:0 is its slower swing).
* ``+sf``: the step-to-step feedback designed for that base and clearance by ``biped analyze
  --design-step-feedback`` (timing/sf_*.json, the commands in timing/design.sh).
* ``+KEY=VALUE``: any other controller key (a number if it parses as one).

Each variant's walks are biped robustness --mfpt's (biped.experiments.metastability.mfpt: seeds
0..N-1, up to 120 s, 5 warm-up steps on the flat), run serially.  The line has the estimate over all
N walks and over the first 20, which is what ``biped robustness --gains G --config C.toml --mfpt H
--mfpt-only`` reports (its default 20 seeds).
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
BASES = {"rfs": "robust-floor-start", "rough-a": str(HERE.parent / "rough-a_best.json"),
         "rough-b": str(HERE / "rough-b_best.json")}  # fmt: skip
HAS_CLEARANCE = {"rfs": False, "rough-a": True, "rough-b": True}
CLEAR = {"push_off_end": "toe-off", "swing_foot_pitch": -0.05}
NO_CLEAR = {"push_off_end": "ready", "swing_foot_pitch": 0.0}
SF = {("rfs", False): "sf_rfs.json", ("rfs", True): "sf_rfs_clearance.json",
      ("rough-a", True): "sf_rough-a.json", ("rough-a", False): "sf_rough-a_noclearance.json"}  # fmt: skip


def parse(spec: str) -> tuple[str, dict, bool]:
    """(gain set, controller keys, clearance on) of a variant spec."""
    base, *mods = spec.replace("-clear", "+-clear").split("+")
    if base not in BASES:
        raise SystemExit(f"unknown base {base!r} in {spec!r}; known: {', '.join(BASES)}")
    controller: dict = {}
    clear = HAS_CLEARANCE[base]
    sf = False
    for mod in mods:
        if mod == "clear":
            controller.update(CLEAR)
            clear = True
        elif mod == "-clear":
            controller.update(NO_CLEAR)
            clear = False
        elif mod.startswith("st:"):
            _, a, b = mod.split(":")
            controller.update(swing_timing="stance-rate", swing_timing_gain=float(a), swing_timing_gain_below=float(b))
        elif mod == "sf":
            sf = True
        elif "=" in mod:
            controller.update(key_value(mod))
        else:
            raise SystemExit(f"unknown modifier {mod!r} in {spec!r}")
    gains = str(HERE / SF[(base, clear)]) if sf else BASES[base]
    return gains, controller, clear


def key_value(mod: str) -> dict:
    """``KEY=VALUE`` as {KEY: VALUE}, VALUE a number if it parses as one."""
    key, value = mod.split("=", 1)
    try:
        return {key: float(value)}
    except ValueError:
        return {key: value}


def measure(gains, controller: dict, height: float, seeds: int) -> dict:
    """The MFPT entries of a variant's line: ``gains`` with ``controller`` over its table, ``seeds`` walks."""
    sim = SimConfig.for_gains(gains, {"controller": controller} if controller else None)
    config = MFPTConfig(height=height, seeds=seeds)
    start = time.time()
    result = mfpt(gains, config, sim=sim, executor="serial")
    walks = result.walks
    first = estimate_mfpt([w["steps"] for w in walks[:20]], [w["fell"] for w in walks[:20]], warmup=config.warmup)
    return {"summary": str(result), "estimate": result.estimate.estimate,
            "low": result.estimate.low, "high": result.estimate.high, "falls": result.estimate.falls,
            "first20": {"estimate": first.estimate, "low": first.low, "high": first.high, "falls": first.falls},
            "steps": [w["steps"] for w in walks], "wall_s": round(time.time() - start)}  # fmt: skip


def emit(line: dict, out: str) -> None:
    """Prints a JSON line and appends it to ``out``."""
    print(json.dumps(line), flush=True)
    with open(out, "a") as f:
        f.write(json.dumps(line) + "\n")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("variants", nargs="+")
    parser.add_argument("--height", type=float, default=0.01)
    parser.add_argument("--seeds", type=int, default=60)
    parser.add_argument("--out", default=str(HERE / "sweep.jsonl"), help="JSON lines appended here")
    args = parser.parse_args(argv)
    for spec in args.variants:
        name, controller, clear = parse(spec)
        line = {"variant": spec, "gains": name, "controller": controller, "clearance": clear, "height": args.height,
                "seeds": args.seeds, **measure(load_gains(name), controller, args.height, args.seeds)}  # fmt: skip
        emit(line, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
