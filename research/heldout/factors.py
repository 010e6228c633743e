"""Which of the sampled referee's factors kill a gain set, and how much each costs alone and in the mix.

    python research/heldout/factors.py GAINS_OR_FILE [--seed S] [--samples N] [--variants all,only:push,...]
                                       [--workers W] [--out FILE.jsonl]

Walks ``biped robustness --sample N`` (:func:`biped.experiments.sampling.sampled`, 20 s walks) once per
*variant* of the ``[sampling]`` ranges, on the same draws: sample i comes from
``default_rng([seed, i])`` and switching a range off leaves every other draw as it was, so the variants are
paired sample by sample.  The factors are grouped as the brief's diagnosis asks:

* ``push``: the 2.5-4 N s push (its size, direction, phase and step are drawn together);
* ``rough``: rough ground of +-H, H 0-1 cm, from the start;
* ``floor``: the -3 .. +1.5 cm floor step;
* ``start``: the start speed 0.3-1.2 m/s;
* ``slope``: +-3 degrees;
* ``body``: every link's mass +-20 %, the torso's +-20 %, friction 0.5-1.2, motors 0 to -20 %.

A variant is ``all`` (the default ranges), ``only:G[+G2...]`` (those groups on, every other range off: their
cost alone) or ``without:G`` (everything but G: what G costs in the mix).  One JSON line per variant: its
ranges, survived / N with the exact 95 % interval, the pushes not placed, the falls' timing (before the push
could be placed, before it, within 2 s after it, later) and each sample's verdict (``alive``, a 0/1 string in
sample order), so that two variants compare sample by sample (see ``paired`` in ``summary.py``).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time

from biped.experiments.sampling import SamplingConfig, sampled

GROUPS = {
    "push": ("push_impulses",),
    "rough": ("rough_heights",),
    "floor": ("floor_steps",),
    "start": ("start_speeds",),
    "slope": ("slopes",),
    "body": ("mass_changes", "torso_mass_changes", "frictions", "motor_strength_changes"),
}
DEFAULT_VARIANTS = ["all"] + [f"only:{g}" for g in GROUPS] + [f"without:{g}" for g in GROUPS]


def variant_config(name: str, base: SamplingConfig) -> SamplingConfig:
    """``base`` with the ranges of variant ``name`` switched off (see the module doc)."""
    if name == "all":
        return base
    kind, _, groups = name.partition(":")
    chosen = groups.split("+")
    unknown = [g for g in chosen if g not in GROUPS]
    if kind not in ("only", "without") or unknown or not groups:
        raise SystemExit(f"variant {name!r}: use all, only:G[+G...] or without:G with G in {', '.join(GROUPS)}")
    keys = {k for g in chosen for k in GROUPS[g]}
    off = keys if kind == "without" else {k for g in GROUPS for k in GROUPS[g]} - keys
    return dataclasses.replace(base, **{k: "none" for k in off})


def timing(samples) -> dict[str, int]:
    """The falls by when they came, relative to the push (``push_time_s``)."""
    out = {"survived": 0, "fell, push not placed": 0, "fell before the push": 0, "fell within 2 s of the push": 0,
           "fell later than 2 s after the push": 0, "fell, no push drawn": 0}  # fmt: skip
    for s in samples:
        if s["survived"]:
            out["survived"] += 1
        elif "push" not in s:
            out["fell, no push drawn"] += 1
        elif not s.get("push_placed"):
            out["fell, push not placed"] += 1
        elif s["balance_time_s"] < s["push_time_s"]:
            out["fell before the push"] += 1
        elif s["balance_time_s"] < s["push_time_s"] + 2.0:
            out["fell within 2 s of the push"] += 1
        else:
            out["fell later than 2 s after the push"] += 1
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("gains")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--samples", type=int, default=200)
    p.add_argument("--duration", type=float, default=20.0)
    p.add_argument("--variants", default=",".join(DEFAULT_VARIANTS))
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--out", help="append the JSON lines to this file too")
    args = p.parse_args(argv)

    base = SamplingConfig(samples=args.samples, seed=args.seed)
    for name in args.variants.split(","):
        config = variant_config(name, base)
        t0 = time.time()
        result = sampled(args.gains, config, duration=args.duration, executor="process", workers=args.workers)
        d = result.to_dict()
        line = {
            "gains": args.gains, "variant": name, "seed": args.seed,
            "ranges": config.ranges(), "survived": result.survived, "of": len(result.samples),
            "fraction": result.fraction, "interval": list(result.interval),
            "push_not_placed": sum(1 for s in d["samples"] if "push" in s and not s.get("push_placed")),
            "timing": timing(d["samples"]),
            "alive": "".join("1" if s["survived"] else "0" for s in d["samples"]),
            "wall_s": round(time.time() - t0, 1), "command": "python " + " ".join(sys.argv),
        }  # fmt: skip
        text = json.dumps(line)
        print(text, flush=True)
        if args.out:
            with open(args.out, "a") as f:
                f.write(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
