"""Evaluation throughput with 1 and 2 workers, process pool and Ray, in one run.

Each configuration evaluates the same batch of gain sets (random gains around
``walker``, so some walk the whole 5.5 s and some fall, as in learning)
through the evaluator's ``map``, after a warm-up map that starts the workers
and loads the compiled kernel.  Prints JSON: rollouts per second for each
evaluator and worker count, and each 2-worker speed-up under a key ending in
``speedup``.

Usage: python benchmarks/scaling.py [--items 96] [--no-ray]
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

from biped.control.gains import load_gains
from biped.evaluate.base import make_evaluator
from biped.evaluate.objective import GaitObjective


def _rate(kind: str, workers: int, items: list[np.ndarray], repeats: int) -> float:
    with make_evaluator(kind, GaitObjective(), workers=workers) as evaluator:
        evaluator.map(items[: 2 * workers])  # warm-up: workers started, kernel loaded
        best = 0.0
        for _ in range(repeats):
            t = time.perf_counter()
            evaluator.map(items)
            best = max(best, len(items) / (time.perf_counter() - t))
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--items", type=int, default=96)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--no-ray", action="store_true")
    args = parser.parse_args()
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    rng = np.random.default_rng(0)
    base = load_gains("walker").to_vector()
    items = [base * np.exp(rng.uniform(-0.3, 0.3, size=base.size)) for _ in range(args.items)]
    out: dict[str, object] = {"items": args.items, "cores": os.cpu_count()}
    out["serial_rollouts_per_s"] = _rate("serial", 1, items, args.repeats)
    kinds = ["process"] + ([] if args.no_ray else ["ray"])
    for kind in kinds:
        one = _rate(kind, 1, items, args.repeats)
        two = _rate(kind, 2, items, args.repeats)
        out[f"{kind}_1_worker_rollouts_per_s"] = one
        out[f"{kind}_2_workers_rollouts_per_s"] = two
        out[f"{kind}_speedup"] = two / one
    print(json.dumps({k: round(v, 3) if isinstance(v, float) else v for k, v in out.items()}, indent=2))


if __name__ == "__main__":
    main()
