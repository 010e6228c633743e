"""Writes a learning run's best.json as a shipped gain set, biped/gains/NAME.json.

    python research/ship_gains.py RUN_FOLDER NAME --experiment EXPERIMENT [--provenance LINE]...

The set carries the run's gains, robot and controller tables and a ``learned``
record (experiment, command, config, start, evaluations, optimizer, fitness of
the result and of the start), as biped/gains/robust-v1.json does; the first
provenance line is the ``biped learn --experiment`` command that makes it.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from biped.experiments.registry import experiment

GAINS = Path(__file__).resolve().parents[1] / "biped" / "gains"


def shipped(run: Path, name: str, experiment_name: str, provenance: list[str]) -> dict:
    best = json.loads((run / "best.json").read_text())
    exp = experiment(experiment_name)
    learn = exp.config().learn_config(source=exp.filename)
    command = f"biped learn --experiment {experiment_name} --out runs/{experiment_name}"
    return {
        "gains": best["gains"],
        "robot": best["robot"],
        "controller": best["controller"],
        "learned": {
            "experiment": experiment_name,
            "command": command,
            "config": f"biped/experiments/{exp.filename}",
            "start": learn.start,
            "evaluations": best["evaluations"],
            "optimizer": best["optimizer"],
            "fitness": best["fitness"],
            "start_fitness": best["start"]["fitness"],
        },
        "provenance": [f"{command}  ({best['evaluations']} evaluations from {learn.start}; biped/experiments/{exp.filename})",
                       *provenance],
    }


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path)
    parser.add_argument("name")
    parser.add_argument("--experiment", required=True)
    parser.add_argument("--provenance", action="append", default=[])
    args = parser.parse_args(argv)
    data = shipped(args.run, args.name, args.experiment, args.provenance)
    (GAINS / f"{args.name}.json").write_text(json.dumps(data, indent=2) + "\n")
    print(f"wrote {GAINS / (args.name + '.json')}")


if __name__ == "__main__":
    main()
