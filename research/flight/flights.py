"""How long the gaits are off both feet: on the plane and on rough ground (research/flight, rough.md section 14).

For each gain set (a shipped name or a gains JSON; ``--config`` TOMLs laid over its controller table as
``biped walk --config`` does), a walk on the plane and walks on +-H rough ground (``Terrain.rough(H, seed)``,
from the default rough_start), and for each walk its longest flight: the longest run of control ticks
with the heel and toe forces of both feet summed at or below ``contact_threshold``, the airborne test's own
count (biped.control.tick), times the control period.  One JSON line per gait::

    nice -n 10 .venv/bin/python research/flight/flights.py robust robust-brake --height 0.01 --seeds 20
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from biped.control.config import ControllerConfig
from biped.control.gains import load_gain_set
from biped.experiments.config import read_toml
from biped.sim.simulate import simulate
from biped.sim.terrain import Terrain, flight_allowance


def longest_flight(walk, config: ControllerConfig) -> float:
    """s, the longest run of ticks off both feet."""
    off = walk.contact_force.sum(axis=1) <= config.contact_threshold
    longest = run = 0
    for o in off:
        run = run + 1 if o else 0
        longest = max(longest, run)
    return longest * config.control_period


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("gains", nargs="+")
    p.add_argument("--config", action="append", default=[], help="TOML laid over each set's [controller] table")
    p.add_argument("--height", type=float, default=0.01, help="m, the roughness +-H")
    p.add_argument("--seeds", type=int, default=20)
    p.add_argument("--flat", type=float, default=60.0, help="s, the walk on the plane")
    p.add_argument("--rough", type=float, default=20.0, help="s, each walk on rough ground")
    args = p.parse_args()
    for name in args.gains:
        table = dict(load_gain_set(name).settings.get("controller", {}))
        for path in args.config:
            table.update(read_toml(path).get("controller", {}))
        config = ControllerConfig.from_mapping(table)
        flat = simulate(name, duration=args.flat, controller=config)
        row = {"gains": name, "config": args.config, "flat_s": args.flat, "flat_fell": bool(flat.summary["fell"]),
               "flat_longest_flight_ms": round(1000 * longest_flight(flat, config), 1), "rough_height_m": args.height,
               "allowance_ms": round(1000 * flight_allowance(Terrain.rough(args.height), 9.81), 1), "rough": []}
        for seed in range(args.seeds):
            walk = simulate(name, duration=args.rough, controller=config, terrain=Terrain.rough(args.height, seed))
            row["rough"].append({"seed": seed, "fell": bool(walk.summary["fell"]), "fall_reason": walk.summary["fall_reason"],
                                 "longest_flight_ms": round(1000 * longest_flight(walk, config), 1)})
        flights = [w["longest_flight_ms"] for w in row["rough"]]
        row["rough_longest_flight_ms"] = {"median": float(np.median(flights)), "max": max(flights),
                                          "over_30ms": sum(f > 30 for f in flights)}
        print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
