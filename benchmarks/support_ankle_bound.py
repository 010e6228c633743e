"""Which support-ankle bound walks, and how flat-footed: "constant" against "load".

Samples gains around a named set (each gain times exp(U(-spread, spread)),
the same samples for both bounds), simulates a long walk with each, and
prints JSON per bound: how many walked the whole walk (with at least one
step per second and no joint out of range), and the foot-flat fraction of
those walkers (median and max).  ControllerConfig's comment on
``support_ankle_bound`` quotes this script's output.

Usage: python benchmarks/support_ankle_bound.py [--samples 300] [--duration 20] [--around walker]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from biped.control.config import ControllerConfig
from biped.control.gains import Gains, load_gains
from biped.sim.simulate import simulate


def _walk(args):
    vector, bound, duration = args
    s = simulate(
        Gains.from_vector(vector),
        duration=duration,
        record="fitness",
        controller=dataclasses.replace(ControllerConfig(), support_ankle_bound=bound),
    ).summary
    walked = not s["fell"] and s["steps"] >= duration and not s["joints_out_of_range"]
    return walked, s["foot_flat_fraction"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=300)
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--around", default="walker")
    parser.add_argument("--spread", type=float, default=0.7)
    parser.add_argument("--seed", type=int, default=5)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    base = load_gains(args.around).to_vector()
    samples = [base * np.exp(rng.uniform(-args.spread, args.spread, size=base.size)) for _ in range(args.samples)]
    out = {"samples": args.samples, "duration_s": args.duration, "around": args.around, "spread": args.spread}
    with ProcessPoolExecutor() as pool:
        for bound in ("constant", "load"):
            results = list(pool.map(_walk, [(v, bound, args.duration) for v in samples], chunksize=8))
            flat = [f for walked, f in results if walked]
            out[bound] = {
                "walkers": len(flat),
                "flat_median": round(float(np.median(flat)), 3) if flat else None,
                "flat_max": round(float(np.max(flat)), 3) if flat else None,
            }
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
