"""The MFPT estimator's validation and the shipped gain sets' MFPT on rough ground, as JSON.

Two parts (``--part``):

* ``validate``: the estimator (biped.analysis.metastability) on cases whose answer is
  known. (a) Geometric steps-to-fall with known p, censored at a horizon: over
  ``--repeats`` experiments of N walks each, how often the 95 % interval holds 1/p
  (coverage), and the mean and median estimate over 1/p (bias). (b) A noisy return map
  x' = 0.6 x + N(0, 0.35^2) on [-1, 1] as a 41-state absorbing Markov chain: the exact
  MFPT (I - Q)^-1 1 from the centre against the Monte Carlo estimate, and the
  quasi-stationary MFPT 1 / (1 - lambda) against the estimate from censored walks with
  a 10-step warm-up. (c) How often the constant-hazard test rejects geometric walkers at 5 %.
* ``gains``: biped.experiments.metastability.mfpt for each ``--gains`` at each
  ``--heights`` (``--seeds`` walks of up to ``--duration`` s, the default warm-up), with
  the wall time of each.
* ``hazard``: the constant-hazard check (biped.analysis.metastability.constant_hazard_test)
  of every row of the ``gains`` results in the ``--from`` files (their walks' steps), no
  simulation.

Usage: python benchmarks/metastability.py --part validate [--repeats 2000]
       python benchmarks/metastability.py --part hazard --from docs/results/metastability_gains.json[,...]
       python benchmarks/metastability.py --part gains [--gains walker,robust-v1] [--heights 0.005,0.01]
           [--seeds 20] [--duration 120] [--workers 2]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.stats import norm

from biped.analysis import metastability as ms

from _results import add_json_out, emit  # benchmarks/_results.py: --json-out for the docs

GEOMETRIC_CASES = ((0.01, 20, 300), (0.002, 30, 1000), (0.05, 10, 50), (0.2, 5, 10), (0.0005, 10, 300))  # (p, walks, horizon)


def noisy_return_map(n: int = 41, a: float = 0.6, sigma: float = 0.35) -> np.ndarray:
    """The substochastic Q of x' = a x + N(0, sigma^2) on [-1, 1] cut into n cells (tests/test_metastability.py's)."""
    edges = np.linspace(-1, 1, n + 1)
    centers = (edges[:-1] + edges[1:]) / 2
    return np.diff(norm.cdf((edges[None, :] - a * centers[:, None]) / sigma), axis=1)


def validate(repeats: int) -> dict:
    rng = np.random.default_rng(17)
    geometric = []
    for p, walks, horizon in GEOMETRIC_CASES:
        hits, estimates, bounds = 0, [], 0
        for _ in range(repeats):
            t = rng.geometric(p, size=walks)
            fell = t <= horizon
            e = ms.estimate_mfpt(np.where(fell, t - 1, horizon), fell)
            hits += e.low <= 1 / p <= e.high
            bounds += e.lower_bound_only
            if e.falls:
                estimates.append(e.estimate)
        geometric.append({
            "p": p, "true_mfpt": 1 / p, "walks": walks, "horizon": horizon, "repeats": repeats,
            "coverage": hits / repeats, "mean_estimate_over_true": float(np.mean(estimates) * p),
            "median_estimate_over_true": float(np.median(estimates) * p), "no_fall_experiments": bounds,
        })  # fmt: skip
    q = noisy_return_map()
    exact = float(ms.mfpt_of_chain(q)[20])
    steps, fell = ms.first_passage_times(q, 20, episodes=3000, horizon=100_000, rng=np.random.default_rng(5))
    full = ms.estimate_mfpt(steps, fell)
    lam, _ = ms.quasi_stationary(q)
    start = np.zeros(q.shape[0])
    start[5] = 1.0
    steps, fell = ms.first_passage_times(q, start, episodes=4000, horizon=200, rng=np.random.default_rng(8))
    censored = ms.estimate_mfpt(steps, fell, warmup=10)
    chain = {
        "states": q.shape[0],
        "exact_mfpt_from_centre": exact,
        "monte_carlo_3000_walks": full.to_dict(),
        "quasi_stationary_mfpt": 1 / (1 - lam),
        "censored_4000_walks_of_200_steps_warmup_10": censored.to_dict(),
    }
    rejected = 0
    for _ in range(repeats):  # the constant-hazard test's level on geometric walkers (p = 0.02, 20 walks of 200 steps)
        t = rng.geometric(0.02, size=20)
        fell = t <= 200
        rejected += ms.constant_hazard_test(np.where(fell, t - 1, 200), fell).p_value < 0.05
    hazard = {"p": 0.02, "walks": 20, "horizon": 200, "repeats": repeats, "rejected_at_5_percent": rejected / repeats}
    return {"geometric": geometric, "markov_chain": chain, "constant_hazard_test": hazard}


def gain_sets(names, heights, seeds, duration, workers) -> list[dict]:
    from biped.experiments.metastability import MFPTConfig, mfpt

    out = []
    for name in names:
        for h in heights:
            t0 = time.perf_counter()
            r = mfpt(name, MFPTConfig(height=h, seeds=seeds, duration=duration), workers=workers)
            wall = time.perf_counter() - t0
            e = r.estimate
            out.append({
                "gains": name, "height_m": h, "seeds": seeds, "duration_s": duration, "summary": str(r),
                "estimate": e.to_dict()["estimate"], "low": e.low, "high": e.to_dict()["high"], "falls": e.falls,
                "steps_at_risk": e.steps, "start_falls": e.start_falls, "rough_start_m": r.start, "wall_s": round(wall, 1),
                "steps": [w["steps"] for w in r.walks], "fell": [w["fell"] for w in r.walks],
            })  # fmt: skip
            print(f"# {name} H={h}: {r} ({wall:.0f} s)", flush=True)
    return out


def hazards(paths) -> list[dict]:
    import json

    from biped.experiments.metastability import WARMUP_STEPS

    out = []
    for path in paths:
        record = json.loads(open(path).read())
        for row in record.get("result", record):
            t = ms.constant_hazard_test(row["steps"], row["fell"], warmup=WARMUP_STEPS)
            out.append({"gains": row["gains"], "height_m": row["height_m"], "source": path, "split_step": t.split,
                        "early_falls": t.early_falls, "early_steps": t.early_steps, "late_falls": t.late_falls,
                        "late_steps": t.late_steps, "p_value": t.p_value})  # fmt: skip
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--part", choices=("validate", "gains", "hazard"), required=True)
    parser.add_argument("--from", dest="sources", default="docs/results/metastability_gains.json")
    parser.add_argument("--repeats", type=int, default=2000)
    parser.add_argument("--gains", default="walker,robust-v1,sturdy,fast,efficient,paper")
    parser.add_argument("--heights", default="0.005,0.01")
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--duration", type=float, default=120.0)
    parser.add_argument("--workers", type=int, default=None)
    add_json_out(parser)
    args = parser.parse_args()
    if args.part == "validate":
        result = validate(args.repeats)
    elif args.part == "hazard":
        result = hazards(args.sources.split(","))
    else:
        heights = [float(h) for h in args.heights.split(",")]
        result = gain_sets(args.gains.split(","), heights, args.seeds, args.duration, args.workers)
    emit(result, args.json_out)


if __name__ == "__main__":
    main()
