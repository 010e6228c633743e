"""Issue 17's targets 1, 2, 5 and 6 for some gain sets: torso pitch, a 60 s walk, floor steps, rough ground.

For each gain set: a WALK s walk (default 60) with its mean |torso pitch|,
speed, cost of transport (eq. 9 work, and the motors' positive work only,
over m g d) and joints out of range; then the nominal walk's support exchange 5 starts a step of
length L (the support ankle's advance to exchange 6); a floor edge of height
DZ is put at x = x_5 + f L for f = 0, 1/8, ..., 7/8 (biped.sim.terrain), and
the gait walks DURATION s over it; then ``--rough H`` walks on ground of
heights uniform in +-H changing every 0.1 m, for SEEDS seeds.  Prints JSON:
per gain set and step height (keyed in mm, "-30mm"), the phases survived (no fall), and the rough
ground's falls and steps (a crude MFPT, steps walked per fall, when any fell).

    python research/upright_targets.py upright robust-v1 --dz -0.03,0.015 --rough 0.01 --seeds 10 [--out FILE.json]

With ``--out`` the result is written as a results document (docs/results/*.json).
"""

from __future__ import annotations

import argparse
import json

import numpy as np

import sys

import biped
from biped.outputs import command_line, results_document, write_text
from biped.sim.terrain import Terrain


def edges(name: str, exchange: int = 5) -> tuple[float, float]:
    traj = biped.simulate(name, duration=20.0)
    k = np.flatnonzero(np.diff(traj.support) != 0) + 1
    x = np.asarray(traj.support_ankle_x)
    return float(x[k[exchange]]), float(x[k[exchange + 1]] - x[k[exchange]])


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="+")
    parser.add_argument("--dz", default="-0.03,0.015", help="m, comma-separated")
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--rough", type=float, default=0.0, help="m, 0: none")
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--walk", type=float, default=60.0, help="s, the long walk")
    parser.add_argument("--out", help="write a results document here")
    args = parser.parse_args(argv)
    out = {}
    for name in args.names:
        x5, length = edges(name)
        traj = biped.simulate(name, duration=args.walk)
        s = traj.summary
        mass, g = float(traj.info["total_mass_kg"]), float(traj.info["gravity"])
        positive = s["energy_audit"]["motor_positive_J"] / (mass * g * s["distance_m"]) if s["distance_m"] > 0 else None
        entry = {"walk": {"duration_s": args.walk, "fell": s["fell"], "balance_time_s": s["balance_time_s"],
                          "mean_abs_torso_pitch_rad": float(np.abs(traj.torso_pitch).mean()),
                          "mean_speed_mps": s["mean_speed_mps"], "cost_of_transport": s["cost_of_transport"],
                          "positive_work_cost_of_transport": positive,
                          "joints_out_of_range": s["joints_out_of_range"]},
                 "edge_x_m": x5, "step_length_m": length, "floor_steps": {}}
        for dz in (float(v) for v in args.dz.split(",")):
            survived = []
            for f in np.arange(8) / 8:
                s = biped.simulate(name, duration=args.duration, terrain=Terrain.step(x5 + f * length, dz)).summary
                survived.append({"phase": float(f), "fell": bool(s["fell"]), "balance_time_s": s["balance_time_s"]})
            entry["floor_steps"][f"{round(dz * 1000):+d}mm"] = {"survived_phases": sum(not r["fell"] for r in survived), "of": 8,
                                              "walks": survived}
        if args.rough > 0:
            falls, steps = 0, 0
            for seed in range(args.seeds):
                s = biped.simulate(name, duration=args.duration, terrain=Terrain.rough(args.rough, seed)).summary
                falls += bool(s["fell"])
                steps += int(s["steps"])
            entry["rough"] = {"height_m": args.rough, "seeds": args.seeds, "falls": falls, "steps": steps,
                              "steps_per_fall": steps / falls if falls else None}
        out[name] = entry
    if args.out:
        document = results_document(out, command=command_line("research/upright_targets.py", sys.argv[1:] if argv is None else argv, drop="--out"))
        write_text(args.out, json.dumps(document, indent=1) + "\n")
    else:
        print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
