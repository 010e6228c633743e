"""Uneven ground: what it costs to simulate, and what a gain set survives on it.

Prints JSON with, all measured in this one run on this machine:

* ``cost``: the median wall and CPU time of one 5.5 s walk recorded for the
  fitness (``simulate(record="fitness")``, the evaluation's simulation) of
  ``--gains`` on the plane and on rough ground (+-``--rough`` m, pieces 0.1 m,
  the default 80 m of it: 800 box geoms, of which simulate builds the 200 a
  5.5 s walk can reach), timed in interleaved rounds so that
  other processes' load falls on both alike, and their ``ratio``; the walk
  must not fall on either (the same simulated time); and ``compile_ms``, the
  one-off cost of building the rough world's model (the runtime caches it);
* ``referee``: ``biped robustness``'s verdicts on the terrain axes alone (its
  default floor steps at the 8 phases of step 5, its default rough heights on
  seeds 101-103, 20 s walks): per floor step and per rough height whether it
  survived everywhere, with the phases or seeds that fell, and the summary
  ranges.

Usage: python benchmarks/terrain.py [--gains robust] [--repeats 15] [--rough 0.01] [--seed 101] [--json-out PATH]
"""

from __future__ import annotations

import argparse
import statistics
import time

from biped.experiments.robustness import Grid, robustness
from biped.sim.axes import AXES
from biped.sim.runtime import world_model
from biped.sim.simulate import simulate
from biped.sim.terrain import REACH_SPEED, Terrain
from biped.robot.spec import RobotSpec

from _results import add_json_out, emit, interleaved_ms  # benchmarks/_results.py: --json-out, timing

DURATION = 5.5  # s, the paper's evaluation


def cost(gains: str, rough: float, seed: int, repeats: int) -> dict:
    terrain = Terrain.rough(rough, seed=seed)
    for t in (None, terrain):
        walk = simulate(gains, duration=DURATION, record="fitness", terrain=t)
        assert not walk.summary["fell"], f"{gains} falls on {t}: pick another --seed or a smaller --rough"
    fns = {
        "flat_ms": lambda: simulate(gains, duration=DURATION, record="fitness"),
        "rough_ms": lambda: simulate(gains, duration=DURATION, record="fitness", terrain=terrain),
    }
    built = terrain.within(REACH_SPEED * DURATION + 1.0)  # what simulate builds for the episode
    out: dict[str, object] = {"gains": gains, "rough_height_m": rough, "rough_seed": seed, "simulated_s": DURATION,
                              "ground_boxes": len(terrain.segments()), "ground_boxes_built": len(built.segments()),
                              "repeats": repeats}  # fmt: skip
    for label, clock in (("", time.perf_counter), ("cpu_", time.process_time)):
        times = {k: statistics.median(v) for k, v in interleaved_ms(fns, repeats, clock).items()}
        out.update({label + k: round(v, 2) for k, v in times.items()})
        out[label + "ratio"] = round(times["rough_ms"] / times["flat_ms"], 3)
    spec = RobotSpec()
    t = time.perf_counter()
    world_model(spec, 0.0, Terrain.rough(rough, seed=seed + 1))  # a seed not compiled yet
    out["compile_ms"] = round(1e3 * (time.perf_counter() - t), 1)
    return out


def referee(gains: str) -> dict:
    off = {a.key: () for a in AXES.values() if a.refereed and a.name not in ("floor_step", "rough")}
    grid = Grid(**off)
    result = robustness(gains, grid=grid, executor="serial")
    verdicts: dict[str, dict] = {}
    for kind in ("floor_step", "rough"):
        rows = {}
        for case, res in result.cases:
            if case.kind != kind or case.value == 0:
                continue
            row = rows.setdefault(f"{case.value:g}", {"survived_everywhere": True, "fell_at": []})
            if not res["survived"]:
                row["survived_everywhere"] = False
                row["fell_at"].append(case.phase if kind == "floor_step" else case.seed)
        verdicts[kind] = rows
    return {"nominal_survived": result.nominal["survived"], "duration_s": result.duration,
            "push_step": grid.push_step, "phases": list(grid.push_phases), "rough_seeds": list(grid.rough_seeds),
            "ranges": {k: result.ranges.get(k) for k in ("floor_step", "rough")}, **verdicts,
            "note": result.note}  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--gains", default="robust")
    parser.add_argument("--repeats", type=int, default=15)
    parser.add_argument("--rough", type=float, default=0.01, help="m, the rough ground's height for the cost")
    parser.add_argument("--seed", type=int, default=101, help="the rough ground's seed for the cost")
    parser.add_argument("--no-referee", action="store_true", help="only the cost")
    add_json_out(parser)
    args = parser.parse_args()
    out = {"cost": cost(args.gains, args.rough, args.seed, args.repeats)}
    if not args.no_referee:
        out["referee"] = referee(args.gains)
    emit(out, args.json_out)


if __name__ == "__main__":
    main()
