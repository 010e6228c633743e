"""Evaluations to a target: Optuna's GP (and TPE) sampler against CMA-ES on the paper's learning.

The objective is ``biped learn``'s default (start ``p0``, W = [3 2 1 1], one
5.5 s walk, maximise F_t), the product's own: each run is
:func:`biped.experiments.learn.run_learning` with ``--optimizer NAME --seed K
--max-evals B`` on the serial executor (one process, so the optimiser's own
time is measured beside the simulations').  Two targets, chosen before the
runs:

* ``paper``: ``F_t >= F_t(paper)``, the fitness of the shipped ``paper``
  gains, where the paper's own Powell method ends from ``p0`` (318
  simulations): "as good as the paper's learning";
* ``high``: ``F_t >= 3.5``, below where CMA-ES ends in ``biped compare`` from
  ``p0`` with 300 evaluations (3.95 +- 0.15 over 5 seeds, as
  docs/explanation/optimizers.md reports): a method that gets there within 100
  saves budget;
* the first evaluation that walks the whole 5.5 s without falling.

Besides CMA-ES (biped learn's options: sigma0 = 0.5 units), ``random-box`` is
random search uniform in the Optuna methods' box (x0 +- 2 units): the baseline
that says what the box alone gives.

For every optimiser and seed: evaluations to each target (None: not within
the budget), the best F_t, wall and CPU time, and the optimiser's own time
per evaluation in CPU time (everything but the simulations: ask, tell, the GP
fit, the bookkeeping), over the run and per block of 25 evaluations, since a
GP's fit grows with the points told.  Each finished run is kept in
``--cache``, so an interrupted benchmark resumes.  Prints JSON.

    python benchmarks/optuna_vs_cma.py [--budget 100] [--seeds 0,1,2] [--optimizers cma,optuna-gp,optuna-tpe,random-box]
        [--plot docs/images/optuna_vs_cma.png] [--json-out docs/results/optuna_vs_cma.json]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from _results import add_json_out, emit  # benchmarks/_results.py: --json-out for the docs

BLOCK = 25  # evaluations per block of the optimiser-time table
#: Baselines that are a registered method with other options than biped learn's: "random-box" samples
#: uniformly in the Optuna methods' own box (x0 +- 2 units, their default spread), so that what the box
#: alone gives is told apart from what the sampler's model adds.
VARIANTS = {"random-box": ("random", {"distribution": "uniform", "spread": 2.0})}


class Timed:
    """The learning's objective, timing each call (CPU) and keeping its record's F_t and walk."""

    def __init__(self, objective):
        self.objective = objective
        self.rows: list[dict] = []

    def __call__(self, x):
        c0 = time.process_time()
        record = self.objective(x)
        c1 = time.process_time()
        summary = record["summary"]
        self.rows.append({"F_t": record["fitness"]["F_t"], "walks": not summary["fell"],
                          "start": c0, "end": c1})  # fmt: skip
        return record


def run_one(optimizer: str, seed: int, budget: int, targets: dict[str, float], cache: Path) -> dict:
    from biped.criteria import FitnessConfig
    from biped.evaluate.objective import GaitObjective
    from biped.experiments.config import LearnConfig
    from biped.experiments.learn import run_learning
    from biped.sim.config import SimConfig

    done = cache / f"{optimizer}_{seed}_{budget}.json"
    if done.is_file():  # a run measured before this process (the benchmark resumes)
        return json.loads(done.read_text())
    method, options = VARIANTS.get(optimizer, (optimizer, {}))
    config = LearnConfig(optimizer=method, options=options, seed=seed, max_evals=budget, executor="serial")
    timed = Timed(GaitObjective(sim=SimConfig(), fitness=FitnessConfig(), weights=config.weights))
    w0, c0 = time.perf_counter(), time.process_time()
    result = run_learning(config, objective=timed, evaluate_ahead=False)
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    rows = timed.rows
    sim_cpu = sum(r["end"] - r["start"] for r in rows)
    # the optimiser's CPU time before each evaluation: from the end of the one before (or the run's start)
    gaps = [rows[0]["start"] - c0] + [b["start"] - a["end"] for a, b in zip(rows, rows[1:])]
    best, curve = -float("inf"), []
    for r in rows:
        best = max(best, r["F_t"])
        curve.append(round(best, 6))
    out = {
        "optimizer": optimizer,
        "seed": seed,
        "evaluations": len(rows),
        "evals_to_target": {name: next((k + 1 for k, r in enumerate(rows) if r["F_t"] >= t), None)
                            for name, t in targets.items()},  # fmt: skip
        "evals_to_walk": next((k + 1 for k, r in enumerate(rows) if r["walks"]), None),
        "best_F_t": max(r["F_t"] for r in rows),
        "wall_s": round(wall, 2),
        "cpu_s": round(cpu, 2),
        "simulation_cpu_s": round(sim_cpu, 2),
        "optimizer_ms_per_eval": round(1e3 * (cpu - sim_cpu) / len(rows), 1),
        "optimizer_ms_per_eval_by_block": [round(1e3 * sum(gaps[i:i + BLOCK]) / len(gaps[i:i + BLOCK]), 1)
                                           for i in range(0, len(gaps), BLOCK)],  # fmt: skip
        "message": result.message,
        "best_so_far": curve,
    }
    done.write_text(json.dumps(out))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--budget", type=int, default=100, help="evaluations per run (default 100)")
    parser.add_argument("--seeds", default="0,1,2", help="comma-separated seeds (default 0,1,2)")
    parser.add_argument("--optimizers", default="cma,optuna-gp,optuna-tpe,random-box",
                        help="comma-separated registered optimizers, or random-box (uniform in the Optuna box)")
    parser.add_argument("--cache", type=Path, default=Path("runs/optuna_vs_cma"),
                        help="where each finished run is kept, so an interrupted benchmark resumes")  # fmt: skip
    parser.add_argument("--plot", type=Path, metavar="OUT.png", help="also draw every run's best F_t so far")
    add_json_out(parser)
    args = parser.parse_args()
    import os

    from biped.control.gains import load_gains
    from biped.criteria import FitnessConfig
    from biped.evaluate.objective import GaitObjective
    from biped.experiments.config import LearnConfig
    from biped.sim.config import SimConfig

    args.cache.mkdir(parents=True, exist_ok=True)
    import cma, optuna, torch  # noqa: F401  imported before the runs, so no run's optimiser time holds an import
    objective = GaitObjective(sim=SimConfig(), fitness=FitnessConfig(), weights=LearnConfig().weights)
    paper = objective(load_gains("paper").to_vector())["fitness"]["F_t"]
    targets = {"paper": paper, "high": 3.5}
    start = objective(load_gains("p0").to_vector())["fitness"]["F_t"]
    seeds = [int(s) for s in args.seeds.split(",")]
    names = args.optimizers.split(",")
    # seed by seed, so that an interrupted benchmark has every optimiser on its first seeds
    runs = [run_one(name, seed, args.budget, targets, args.cache) for seed in seeds for name in names]
    table = {}
    for name in names:
        mine = [r for r in runs if r["optimizer"] == name]
        table[name] = {
            "runs": len(mine),
            **{f"reached_{t}": sum(r["evals_to_target"][t] is not None for r in mine) for t in targets},
            **{f"evals_to_{t}": [r["evals_to_target"][t] for r in mine] for t in targets},
            "evals_to_walk": [r["evals_to_walk"] for r in mine],
            "best_F_t": [round(r["best_F_t"], 3) for r in mine],
            "cpu_s_mean": round(sum(r["cpu_s"] for r in mine) / len(mine), 1),
            "optimizer_ms_per_eval_mean": round(sum(r["optimizer_ms_per_eval"] for r in mine) / len(mine), 1),
        }
    emit({
        "objective": "biped learn default: start p0, W = [3 2 1 1], one 5.5 s walk, maximise F_t",
        "targets": {"paper": {"about": "F_t of the shipped paper gains (the paper's Powell from p0, 318 simulations)",
                              "F_t": round(paper, 6)},
                    "high": {"about": "below CMA-ES's end in biped compare from p0 (300 evaluations: 3.95 +- 0.15)",
                            "F_t": 3.5}},
        "start_F_t": round(start, 6),
        "budget": args.budget,
        "seeds": seeds,
        "executor": "serial",
        "cpus": os.cpu_count(),
        "table": table,
        "runs": runs,
    }, args.json_out)
    if args.plot is not None:
        plot(runs, names, targets, args.plot)


def plot(runs: list[dict], names: list[str], targets: dict[str, float], out: Path) -> None:
    """Every run's best F_t so far against evaluations, one colour per optimiser, the targets dashed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4), dpi=110)
    for k, name in enumerate(names):
        for i, run in enumerate(r for r in runs if r["optimizer"] == name):
            curve = run["best_so_far"]
            ax.plot(range(1, len(curve) + 1), curve, color=f"C{k}", lw=1.2, label=name if i == 0 else None)
    for label, value in targets.items():
        ax.axhline(value, color="0.4", ls="--", lw=0.8)
        ax.annotate(f"target {label}: F_t = {value:.2f}", (1, value), xytext=(2, 3), textcoords="offset points",
                    fontsize=8, color="0.3")  # fmt: skip
    ax.set_xlabel("evaluations")
    ax.set_ylabel("best F_t so far")
    ax.set_title("biped learn from p0 (W = [3 2 1 1]): one line per run and seed", fontsize=10)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)


if __name__ == "__main__":
    main()
