"""The table of research/heldout/factors.py's variants, paired sample by sample with the full draw.

    python research/heldout/summary.py FACTORS.jsonl [--all SAMPLED.json] [--bins rough:0,0.0025,0.005,0.0075,0.0101]

For each variant: survived / N (its exact 95 % interval), how its falls came (the push not placed, within 2 s
of the push ...), and against the reference ``--all`` (a ``biped robustness --sample --json`` of the same
gain set and seed, e.g. research/robust_hold/sampled_robust-hold.json; only its first N samples, which are the
same draws): the samples alive in the variant but dead with everything on ("killed by the rest": what the
factors switched off cost in the mix), and the reverse.  ``--bins FACTOR:EDGES`` also splits each variant's
survival by the drawn value of FACTOR (an axis name of the sample's JSON: rough, start_speed, slope, push ...),
redrawn from the sample's generator where the variant's JSON does not hold it.  Prints JSON lines.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys

from biped.experiments.sampling import SamplingConfig, draw_one


def redraw(line: dict, index: int) -> dict:
    """The values sample ``index`` of a variant had (its ranges and seed)."""
    ranges = {k: ("none" if v is None else v) for k, v in line["ranges"].items()}
    config = dataclasses.replace(SamplingConfig(seed=line["seed"], samples=line["of"]), **ranges)
    s = draw_one(config, index)
    out = dict(s.values)
    if s.push_at is not None:
        out["push_step"], out["push_phase"] = s.push_at
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("factors")
    p.add_argument("--all", help="the full draw's biped robustness --sample --json of the same gains and seed")
    p.add_argument("--bins", action="append", default=[], help="FACTOR:E0,E1,...  survival per bin of a drawn value")
    args = p.parse_args(argv)
    ref = None
    if args.all:
        with open(args.all) as f:
            ref = "".join("1" if s["survived"] else "0" for s in json.load(f)["samples"])
    for text in open(args.factors):
        line = json.loads(text)
        n = line["of"]
        row = {"variant": line["variant"], "seed": line["seed"], "survived": line["survived"], "of": n,
               "fraction": round(line["fraction"], 3), "interval": [round(x, 3) for x in line["interval"]],
               "timing": line["timing"]}  # fmt: skip
        if ref is not None:
            r = ref[:n]
            row["all_on_same_samples"] = r.count("1")
            row["alive_here_dead_with_all"] = sum(a == "1" and b == "0" for a, b in zip(line["alive"], r))
            row["dead_here_alive_with_all"] = sum(a == "0" and b == "1" for a, b in zip(line["alive"], r))
        for spec in args.bins:
            factor, _, edges = spec.partition(":")
            edges = [float(e) for e in edges.split(",")]
            values = [redraw(line, i).get(factor) for i in range(n)]
            if all(v is None for v in values):
                continue
            bins = []
            for lo, hi in zip(edges, edges[1:]):
                idx = [i for i, v in enumerate(values) if v is not None and lo <= v < hi]
                bins.append({"from": lo, "to": hi, "n": len(idx), "survived": sum(line["alive"][i] == "1" for i in idx)})
            row[f"by_{factor}"] = bins
        print(json.dumps(row))
    return 0


if __name__ == "__main__":
    sys.exit(main())
