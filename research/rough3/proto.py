"""Prototype per-step laws on rough ground over robust-hold with the product's laws on, one JSON line per run.

    python research/rough3/proto.py clear+pos kpo:40 --signal length --ref 0.45 --limit 2 --seeds 20

The variant is research/rough3/sweep.py's (controller keys over robust-hold's table: ``clear``, ``pos``,
``KEY=VALUE``); the terms are research/rough/timing/proto.py's ``PreviousStep`` law (each PARAM moved at every
exchange by clip(c (s - ref), -limit x |c| x 0.1, ...), s the step that just ended's duration or length),
chained after the controller's own modulators (the push-off step law among them), so it acts on top of them.
The walks are the MFPT's (seeds 0..N-1, up to 120 s, 5 warm-up steps; with no terms it reproduces
sweep.py's walks).  Appends to research/rough3/proto.jsonl.  Research code, not a [controller] setting.
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def _load(name: str, path: Path):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


mfpt_walk = _load("rough_timing_proto", HERE.parent / "rough" / "timing" / "proto.py").mfpt_walk
_sweep = _load("rough3_sweep", HERE / "sweep.py")
parse, emit = _sweep.parse, _sweep._timing.emit

from biped.analysis.metastability import estimate_mfpt  # noqa: E402
from biped.control.gains import load_gains  # noqa: E402


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("variant")
    parser.add_argument("terms", nargs="*", help="PARAM:COEFFICIENT (the parameter's unit per s, or per m)")
    parser.add_argument("--gains", default="robust-hold")
    parser.add_argument("--signal", choices=("duration", "length"), default="duration")
    parser.add_argument("--ref", type=float, default=0.66, help="s (or m), the step duration (length) at which nothing moves")
    parser.add_argument("--limit", type=float, default=3.0, help="each offset's bound, in units of |c| x 0.1 s (or m)")
    parser.add_argument("--height", type=float, default=0.01)
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--out", default=str(HERE / "proto.jsonl"))
    args = parser.parse_args(argv)
    controller = parse(args.variant)
    names = [t.split(":")[0] for t in args.terms]
    c = [float(t.split(":")[1]) for t in args.terms]
    limits = [args.limit * abs(v) * 0.1 for v in c]
    law = (names, c, args.ref, limits, args.signal)
    walk, config = mfpt_walk(load_gains(args.gains), controller, law, args.height, args.seeds)
    t0 = time.time()
    walks = [walk(seed) for seed in range(args.seeds)]
    est = estimate_mfpt([w["steps"] for w in walks], [w["fell"] for w in walks], warmup=config.warmup)
    line = {"variant": args.variant, "gains": args.gains, "signal": args.signal, "terms": args.terms, "ref": args.ref,
            "limit": args.limit, "seeds": args.seeds, "estimate": est.estimate, "low": est.low, "high": est.high,
            "falls": est.falls, "steps": [w["steps"] for w in walks], "wall_s": round(time.time() - t0)}  # fmt: skip
    emit(line, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
