"""An experiment's own objective on a gain set with values changed: what CMA-ES sees at that point.

    python research/upright2/score.py CONFIG.toml GAINS SETTING [SETTING ...]

CONFIG.toml is a ``biped learn`` config (a shipped experiment's, e.g. biped/experiments/upright-d.toml,
or a variant); GAINS a gain set or best.json; a SETTING ``name=value[,name=value...]`` changes gains of
Table II or the config's learned ``[learn] variables`` (``-``: none).  For each it prints one JSON line:
the setting, every criterion of ``biped.evaluate.objective.GaitObjective`` (F_b, F_v, F_cot, F_p,
F_u, F_t, ...) and the nominal walk's fall, mean |torso pitch| and speed.
"""

from __future__ import annotations

import argparse
import json

from biped.control.gains import NAMES, load_gain_set
from biped.evaluate.objective import GaitObjective
from biped.experiments.config import ExperimentConfig


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("config")
    parser.add_argument("gains")
    parser.add_argument("settings", nargs="+")
    args = parser.parse_args(argv)
    config = ExperimentConfig.load(args.config)
    learn = config.learn_config(source=args.config)
    objective = GaitObjective(sim=config.sim, fitness=config.fitness, weights=learn.weights, variables=learn.variables)
    gain_set = load_gain_set(args.gains)
    controller = gain_set.settings.get("controller", {})
    for setting in args.settings:
        values = {**gain_set.gains.to_dict(), **{v: controller.get(v, getattr(config.sim.controller, v)) for v in learn.variables}}
        if setting != "-":
            for part in setting.split(","):
                name, value = part.split("=", 1)
                if name not in values:
                    raise SystemExit(f"{name} is neither a gain ({' '.join(NAMES)}) nor a learned variable of {args.config}")
                values[name] = float(value)
        record = objective([values[n] for n in objective.names])
        nominal = record["summary"]
        print(json.dumps({"setting": setting, "fitness": record["fitness"], "nominal_fell": nominal["fell"],
                          "nominal_mean_abs_torso_pitch_rad": nominal["mean_abs_torso_pitch_rad"],
                          "nominal_mean_speed_mps": nominal["mean_speed_mps"]}), flush=True)


if __name__ == "__main__":
    main()
