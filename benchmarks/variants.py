"""How a design constant changes how often random gains walk, and how flat-footed.

Samples gains around a named set (each gain times exp(U(-spread, spread)),
the same samples for every variant), simulates a long walk with each under
every value of one RobotSpec or ControllerConfig field, and prints JSON per
value: how many walked the whole walk (with at least one step per second and
no joint out of range), and the foot-flat fraction of those walkers (median
and max).  Comments in biped/robot/spec.py and biped/control/config.py
quote this script's output, for example:

    python benchmarks/variants.py --field controller.support_ankle_bound --values constant,load
    python benchmarks/variants.py --field robot.ankle_damping --values 0.2,2.0

Usage: python benchmarks/variants.py --field TABLE.NAME --values V1,V2 [--samples 300] [--duration 20] [--around walker]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from biped.control.config import ControllerConfig
from biped.control.gains import Gains, load_gains
from biped.robot.spec import RobotSpec
from biped.sim.simulate import simulate


def _variant(table: str, name: str, value: str) -> dict:
    cls = {"robot": RobotSpec, "controller": ControllerConfig}[table]
    default = getattr(cls(), name)
    typed = value if isinstance(default, str) else float(value)
    key = "spec" if table == "robot" else "controller"
    return {key: dataclasses.replace(cls(), **{name: typed})}


def _walk(args):
    vector, kwargs, duration = args
    s = simulate(Gains.from_vector(vector), duration=duration, record="fitness", **kwargs).summary
    walked = not s["fell"] and s["steps"] >= duration and not s["joints_out_of_range"]
    return walked, s["foot_flat_fraction"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--field", required=True, help="robot.NAME or controller.NAME")
    parser.add_argument("--values", required=True, help="comma-separated values to compare")
    parser.add_argument("--samples", type=int, default=300)
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--around", default="walker")
    parser.add_argument("--spread", type=float, default=0.7)
    parser.add_argument("--seed", type=int, default=5)
    args = parser.parse_args()
    table, name = args.field.split(".", 1)
    rng = np.random.default_rng(args.seed)
    base = load_gains(args.around).to_vector()
    samples = [base * np.exp(rng.uniform(-args.spread, args.spread, size=base.size)) for _ in range(args.samples)]
    out = {"field": args.field, "samples": args.samples, "duration_s": args.duration, "around": args.around, "spread": args.spread}
    with ProcessPoolExecutor() as pool:
        for value in args.values.split(","):
            kwargs = _variant(table, name, value)
            results = list(pool.map(_walk, [(v, kwargs, args.duration) for v in samples], chunksize=8))
            flat = [f for walked, f in results if walked]
            out[value] = {
                "walkers": len(flat),
                "flat_median": round(float(np.median(flat)), 3) if flat else None,
                "flat_max": round(float(np.max(flat)), 3) if flat else None,
            }
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
