"""Measures the fitness normalisers that the paper leaves open (FitnessConfig).

Samples gains around a named set (each gain times exp(U(-spread, spread))),
simulates the paper's 5.5 s episode with each, and prints JSON with:

* ``e_max_step_J``: the paper's E_max^step, "the energy consumed in an
  unstable energy consuming step in which the robot is falling": for every
  episode that falls, the work (eq. 9) done from its last support exchange to
  the fall; the value given is the median over those episodes (and its
  quartiles);
* ``max_speed_mps``: the fastest mean speed among the episodes that walk the
  whole 5.5 s (x_max = max_speed * T_e);
* ``max_steps``: the most steps among them (n in eq. 10).

Usage: python benchmarks/fitness_constants.py [--samples 300] [--around p0]
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from biped.control.gains import Gains, load_gains
from biped.sim.simulate import simulate

from _results import add_json_out, emit  # benchmarks/_results.py: --json-out for the docs

DURATION = 5.5  # s


def _episode(vector):
    traj = simulate(Gains.from_vector(vector), duration=DURATION)
    s = traj.summary
    falling_step = None
    if s["fell"]:
        q = traj.qpos[:, [3, 5, 6, 8]]  # hip_r, ankle_r, hip_l, ankle_l
        work = np.abs(traj.torque[:-1] * np.diff(q, axis=0)).sum(axis=1)
        exchanges = np.flatnonzero(np.diff(traj.support) != 0)
        start = exchanges[-1] + 1 if exchanges.size else 0
        falling_step = float(work[start:].sum())
    return s["fell"], s["steps"], s["mean_speed_mps"], falling_step


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=300)
    parser.add_argument("--around", default="p0")
    parser.add_argument("--spread", type=float, default=0.7)
    parser.add_argument("--seed", type=int, default=0)
    add_json_out(parser)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    base = load_gains(args.around).to_vector()
    samples = [base] + [base * np.exp(rng.uniform(-args.spread, args.spread, size=base.size)) for _ in range(args.samples - 1)]
    with ProcessPoolExecutor() as pool:
        results = list(pool.map(_episode, samples, chunksize=8))
    falls = [r[3] for r in results if r[0]]
    walks = [r for r in results if not r[0]]
    emit({
        "samples": args.samples,
        "around": args.around,
        "falling_episodes": len(falls),
        "e_max_step_J": round(float(np.median(falls)), 2),
        "e_max_step_quartiles_J": [round(float(v), 2) for v in np.percentile(falls, [25, 75])],
        "walking_episodes": len(walks),
        "max_speed_mps": round(max(r[2] for r in walks), 3) if walks else None,
        "max_steps": max(r[1] for r in walks) if walks else None,
    }, args.json_out)


if __name__ == "__main__":
    main()
