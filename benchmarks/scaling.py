"""Evaluation throughput with 1 and 2 workers, process pool and Ray, in one run.

Each evaluator kind (process pool, Ray) runs the same batch of gain sets
(random gains around ``walker``, so some walk the whole 5.5 s and some fall,
as in learning) with 1 and with 2 workers, the two taking turns round after
round after warm-up maps that start the workers and load the compiled
kernel.  Prints JSON: rollouts per second (median round) for each kind and
worker count, and each 2-worker speed-up (median of the rounds' ratios)
under a key ending in ``speedup``.

Usage: python benchmarks/scaling.py [--items 96] [--no-ray]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np

from biped.control.gains import load_gains
from biped.evaluate import make_evaluator
from biped.evaluate.objective import GaitObjective

from _results import add_json_out, emit  # benchmarks/_results.py: --json-out for the docs


def _rates(kind: str, items: list[np.ndarray], rounds: int) -> tuple[float, float, float]:
    """Rollouts per second with 1 and with 2 workers, and the 2-worker speed-up.

    Both evaluators stay open and take turns, round after round (the idle
    one's workers sleep), so a drift in the machine's speed falls on both
    alike; the speed-up is the median of the rounds' ratios.
    """
    if kind == "ray":  # one local instance with 2 CPUs; each evaluator caps how many tasks it runs at once
        import logging

        import ray

        ray.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False, logging_level=logging.ERROR)
    try:
        return _alternate(kind, items, rounds)
    finally:
        if kind == "ray":
            ray.shutdown()


def _alternate(kind: str, items: list[np.ndarray], rounds: int) -> tuple[float, float, float]:
    with make_evaluator(kind, GaitObjective(), workers=1) as one, make_evaluator(kind, GaitObjective(), workers=2) as two:
        for evaluator in (one, two):
            evaluator.map(items[:8])  # warm-up: workers started, kernel loaded, chunk size measured
            evaluator.map(items[:8])
        times: dict[int, list[float]] = {1: [], 2: []}
        for _ in range(rounds):
            for workers, evaluator in ((1, one), (2, two)):
                t = time.perf_counter()
                evaluator.map(items)
                times[workers].append(time.perf_counter() - t)
    rate_1 = len(items) / statistics.median(times[1])
    rate_2 = len(items) / statistics.median(times[2])
    return rate_1, rate_2, statistics.median(a / b for a, b in zip(times[1], times[2]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--items", type=int, default=96)
    parser.add_argument("--repeats", type=int, default=5, help="rounds per evaluator kind")
    parser.add_argument("--no-ray", action="store_true")
    add_json_out(parser)
    args = parser.parse_args()
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    rng = np.random.default_rng(0)
    base = load_gains("walker").to_vector()
    items = [base * np.exp(rng.uniform(-0.3, 0.3, size=base.size)) for _ in range(args.items)]
    out: dict[str, object] = {"items": args.items, "cores": os.cpu_count(), "rounds": args.repeats}
    kinds = ["process"] + ([] if args.no_ray else ["ray"])
    for kind in kinds:
        one, two, speedup = _rates(kind, items, args.repeats)
        out[f"{kind}_1_worker_rollouts_per_s"] = one
        out[f"{kind}_2_workers_rollouts_per_s"] = two
        out[f"{kind}_speedup"] = speedup
    emit({k: round(v, 3) if isinstance(v, float) else v for k, v in out.items()}, args.json_out)


if __name__ == "__main__":
    main()
