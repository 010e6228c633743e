"""The wall time of one evaluation of a shipped experiment's objective, at each physics time step, as JSON.

What sizes an experiment's ``[learn] max_evals``: one evaluation simulates
the nominal walk and every perturbed episode of the experiment's
``[perturbations]`` (``biped learn --experiment NAME`` scores each candidate
so), here serially in this process, for a gain set (default: the
experiment's start, with its settings under the experiment's config, as
``biped learn`` applies them).  At each time step of ``--timesteps`` (the
robot's ``timestep``, s) it reports the best of ``--repeat`` wall and CPU
times (the CPU time is what a free core would take; on a shared machine the
wall time is longer), how
many episodes and simulated seconds the evaluation plans (a candidate whose
nominal walk falls stops early under ``early_stop``: ``nominal_fell`` says so),
and the fitness the objective gave, so a coarser step's effect on the score
shows beside its saving.

Usage:
  nice -n 10 python research/evaluation_time.py robust [--gains NAME|FILE] [--timesteps 0.001,0.0015] [--repeat 1]

Bad input is one line on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from typing import Any, Sequence

import numpy as np

from biped import BipedError, GaitObjective
from biped.control.gains import load_gain_set
from biped.experiments.config import ExperimentConfig
from biped.experiments.registry import experiment


def parse_timesteps(text: str) -> list[float]:
    """``"0.001,0.0015"`` -> [0.001, 0.0015] (s); a BipedError naming a bad entry."""
    out = []
    for item in text.split(","):
        try:
            value = float(item)
        except ValueError:
            raise BipedError(f"--timesteps takes comma-separated seconds, e.g. 0.001,0.0015; got {item!r}") from None
        if not 0 < value < 1:
            raise BipedError(f"--timesteps entries are seconds in (0, 1), got {item!r}")
        out.append(value)
    return out


def evaluation_time(name: str, *, gains: str | None = None, timesteps: Sequence[float] = (0.001,), repeat: int = 1) -> dict[str, Any]:
    """One evaluation of experiment ``name``'s objective, timed at each time step.

    Args:
      name: a shipped experiment (``biped learn --experiment NAME``).
      gains: the gain set evaluated (default: the experiment's ``[learn] start``).
      timesteps: s, the physics steps to time.
      repeat: evaluations per time step; the fastest is reported.

    Returns:
      ``{"experiment", "gains", "timesteps": {f"{dt:g}": {"wall_s", "cpu_s", "episodes", "simulated_s",
      "nominal_fell", "fitness"}}}``.

    Raises:
      BipedError: for an unknown experiment or gain set, or a time step the experiment cannot simulate.
    """
    if isinstance(repeat, bool) or not isinstance(repeat, int) or repeat < 1:
        raise BipedError(f"--repeat must be an integer >= 1, got {repeat!r}")
    shipped = experiment(name)
    learn = shipped.config().learn_config(source=f"experiment {name}")
    gain_set = load_gain_set(gains or learn.start)
    config = ExperimentConfig.load(shipped.path(), base=gain_set.settings)  # the start's settings under the config
    out: dict[str, Any] = {"experiment": name, "gains": gains or learn.start, "timesteps": {}}
    for dt in timesteps:
        sim = dataclasses.replace(config.sim, robot=dataclasses.replace(config.sim.robot, timestep=dt))
        objective = GaitObjective(sim=sim, fitness=config.fitness, weights=learn.weights, variables=learn.variables)
        vector = np.concatenate([gain_set.gains.to_vector(), [getattr(sim.controller, v) for v in learn.variables]])
        plan = objective.plan()
        walls, cpus, record = [], [], None
        for _ in range(repeat):
            t0, c0 = time.perf_counter(), time.process_time()
            record = objective(vector)
            walls.append(time.perf_counter() - t0)
            cpus.append(time.process_time() - c0)
        out["timesteps"][f"{dt:g}"] = {
            "wall_s": min(walls),
            "cpu_s": min(cpus),  # this process's CPU time: what a core spends, whatever the machine's load
            "episodes": len(plan),
            "simulated_s": float(sum(episode.kwargs["duration"] for episode in plan)),
            "nominal_fell": bool(record["summary"]["fell"]),
            "fitness": dict(record["fitness"]),
        }
    return out


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="research/evaluation_time.py", description=__doc__.splitlines()[0])
    parser.add_argument("experiment", help="a shipped experiment (biped learn --experiment NAME)")
    parser.add_argument("--gains", help="the gain set evaluated (default: the experiment's start)")
    parser.add_argument("--timesteps", default="0.001", help="s, comma-separated physics steps (default 0.001)")
    parser.add_argument("--repeat", type=int, default=1, help="evaluations per step; the fastest counts (default 1)")
    args = parser.parse_args(argv)
    try:
        result = evaluation_time(args.experiment, gains=args.gains, timesteps=parse_timesteps(args.timesteps),
                                 repeat=args.repeat)  # fmt: skip
    except BipedError as error:
        print(f"research/evaluation_time.py: {error}", file=sys.stderr)
        return 2
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
