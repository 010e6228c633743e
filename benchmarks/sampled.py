"""The random-scenario referee (``biped robustness --sample``) on the shipped gain sets, as JSON.

For each ``--gains``: ``--samples`` episodes of ``--duration`` s drawn with ``--seed`` from
the default ranges of :class:`biped.experiments.sampling.SamplingConfig` (every disturbance
at once), through the process pool: the survival fraction with its exact 95 %
Clopper-Pearson interval, the factor whose lower and upper halves differ most, the
whole per-factor breakdown, and the wall time.  Every gain set walks the same scenarios
(the draws depend on the seed alone).  Each row is also printed to stderr when its gain
set is done.

Usage: python benchmarks/sampled.py [--gains upright,robust-v1,robust-step,upright-d,sturdy,paper]
           [--samples 200] [--seed 0] [--duration 20] [--workers 2] [--json-out docs/results/sampled.json]
"""

from __future__ import annotations

import argparse
import json
import sys
import time

from biped.experiments.sampling import SamplingConfig, hurts_most, sampled

from _results import add_json_out, emit  # benchmarks/_results.py: --json-out for the docs


def row(name: str, samples: int, seed: int, duration: float, workers: int | None) -> dict:
    t = time.perf_counter()
    r = sampled(name, SamplingConfig(samples=samples, seed=seed), duration=duration, workers=workers)
    wall = time.perf_counter() - t
    worst = hurts_most(r.factors)
    f = r.factors[worst[0]] if worst else {}
    other = {"lower": "upper", "upper": "lower"}
    unplaced = sum(1 for _, res in r.samples if res.get("push_placed") is False)
    return {
        "gains": name,
        "samples": len(r.samples),
        "survived": r.survived,
        "fraction": r.fraction,
        "low": r.interval[0],
        "high": r.interval[1],
        "nominal_survives": r.nominal["survived"],
        "hurts_most": None if worst is None else f"{worst[0]}, {f[worst[1]]['half']}",
        "worse_half": None if worst is None else f"{f[worst[1]]['survived']}/{f[worst[1]]['n']}",
        "better_half": None if worst is None else f"{f[other[worst[1]]]['survived']}/{f[other[worst[1]]]['n']}",
        "fisher_p": None if worst is None else f["fisher_p"],
        "push_not_placed": unplaced,
        "factors": [{"factor": name, **v} for name, v in r.factors.items()],
        "wall_s": wall,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--gains", default="upright,robust-v1,robust-step,upright-d,sturdy,paper")
    parser.add_argument("--samples", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--workers", type=int, default=None)
    add_json_out(parser)
    args = parser.parse_args()
    rows = []
    for name in args.gains.split(","):
        rows.append(row(name, args.samples, args.seed, args.duration, args.workers))
        print(json.dumps({k: v for k, v in rows[-1].items() if k != "factors"}), file=sys.stderr, flush=True)
    result = {
        "samples": args.samples,
        "seed": args.seed,
        "duration_s": args.duration,
        "ranges": SamplingConfig().ranges(),
        "rows": rows,
    }
    emit(result, args.json_out)


if __name__ == "__main__":
    main()
