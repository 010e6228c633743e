"""``biped compare``: every optimiser from the same start, on the same budget, over seeds.

The paper learns with Powell's method alone.  :func:`run_compare` asks
whether another optimiser of :data:`biped.optimize.methods.METHODS` would
have done better: each one learns from the same start with the same budget
of distinct simulations (default 300) and the same fitness, once per seed.

Seeds.  Seeds ``0 .. K-1`` (default K = 5).  The seed drives the random
methods (``cma``, ``random``) and, with ``start = "auto"``, the automatic
start (:mod:`biped.experiments.autostart`), which every optimiser of that
seed shares.  The deterministic methods (:data:`DETERMINISTIC`: the paper's
Powell, SciPy's Powell and Nelder-Mead) ignore the seed, so from a fixed
start (``p0``, a file) every seed would repeat the same run: they are run
once (seed 0) and the table says so ("1 run, deterministic") instead of
averaging five copies.  With ``start = "auto"`` every method runs every seed,
each from that seed's start.  A seed whose automatic start is not found has
no runs; the table counts the seeds that found one.

Layout.  Run ``(optimizer, seed)`` is a learn run folder
``DIR/<optimizer>/seed_<k>/`` written by
:func:`biped.experiments.learn.learn_in_folder` (journaled), plus
``compare_run.json`` (its wall time).  Automatic starts are searched once per
seed in ``DIR/starts/seed_<k>/`` (journaled as well).  Running the same
comparison again resumes it: finished runs (with a ``best.json``) are read
back without simulating, a half-done run resumes from its journal, and a
folder holding a run with other settings stops the comparison before any
learning.  Runs go seed by seed (all optimisers on seed 0 first), so an
interrupted comparison is a fair, if smaller, one.

Outputs in DIR: ``compare.csv`` (one row per optimiser: mean, std, min and
max of every metric), ``compare.md`` (the table), ``compare.json`` (the
table, one object per optimiser keyed by its name), ``runs.csv`` (one row per
run) and ``compare.png`` (best-so-far F_t against evaluations, the mean over
runs with a min-max band).

Metrics, per run: the best gains' F_t, steps, distance, cost of transport;
``evals_to_walk``, the number of distinct simulations until the first one
that walks the whole episode (``verdict == "walks"``, see
biped.experiments.learn.verdict; None if none did); ``wall_s``, the wall time of the session that
finished the run (it depends on the executor and the machine's load); and
``sim_s``, the summed simulation time of its evaluations (independent of
both).  Spreads are the sample standard deviation over runs (none for one
run) and the min-max range.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
from pathlib import Path
from typing import Any, Callable, ContextManager, Mapping, Sequence

import numpy as np

from biped.control.gains import Gains, load_gains
from biped.errors import BipedError, check_count
from biped.experiments.artifacts import write_json
from biped.experiments.comparison import Comparison, summarize, write_outputs
from biped.experiments.config import check_budget
from biped.experiments.learn import LearnConfig, ProgressFn, check_variables_act, learn_in_folder, run_identity
from biped.experiments.runfolder import RunFolder
from biped.criteria import PAPER_CRITERIA, FitnessConfig
from biped.optimize import methods
from biped.sim.config import SimConfig
from biped.sim.gait import verdict

#: What a comparison runs unless told: every method of the base install (the optional ones, such as
#: Optuna's samplers of the ``bo`` extra, run when named with ``--optimizers``).
DEFAULT_OPTIMIZERS: tuple[str, ...] = tuple(name for name, method in methods.METHODS.items() if method.extra is None)
DEFAULT_MAX_EVALS = 300  # distinct simulations per run
DEFAULT_SEEDS = 5
MAX_SEEDS = 250  # 50 times DEFAULT_SEEDS
#: The methods whose run does not depend on the seed.
DETERMINISTIC = frozenset(name for name, method in methods.METHODS.items() if method.deterministic)

RUN_INFO_NAME = "compare_run.json"
STARTS_FOLDER = "starts"
#: ``progress(index, total, optimizer, seed, state)`` before each run; ``state``
#: is "done" (read back), "resume" or "new".  For runs that learn it may return a
#: context manager whose value is a ProgressFn (or None) for that run.
CompareProgress = Callable[[int, int, str, int, str], "ContextManager[ProgressFn | None] | None"]
#: ``on_start(seed, report)`` after each automatic-start search (``report.found`` says how it went).
StartCallback = Callable[[int, Any], None]


# --- arguments ------------------------------------------------------------------


def check_optimizers(names: Sequence[str]) -> tuple[str, ...]:
    """Returns ``names`` as a tuple of distinct registered optimisers, or raises BipedError."""
    if isinstance(names, str) or not names:
        raise BipedError(f"a comparison needs at least one optimizer; choose from {', '.join(methods.METHODS)}")
    out: list[str] = []
    for name in names:
        if name not in methods.METHODS:
            raise BipedError(f"unknown optimizer {name!r}; choose from {', '.join(methods.METHODS)}")
        if name in out:
            raise BipedError(f"optimizer {name!r} is given twice; give each once")
        out.append(name)
    return tuple(out)


def parse_optimizers(text: str) -> tuple[str, ...]:
    """Parses ``"powell,cma"`` into registered optimiser names."""
    return check_optimizers([p.strip() for p in text.split(",") if p.strip()])




def planned_seeds(optimizer: str, seeds: int, start: str) -> tuple[int, ...]:
    """The seeds ``optimizer`` runs: one for a deterministic method from a fixed start, else all."""
    if optimizer in DETERMINISTIC and start != "auto":
        return (0,)
    return tuple(range(seeds))


def run_folder(out: str | Path, optimizer: str, seed: int) -> Path:
    """The learn run folder of ``(optimizer, seed)``: ``DIR/<optimizer>/seed_<k>``."""
    return Path(out) / optimizer / f"seed_{seed}"


# --- one run --------------------------------------------------------------------


def _run_state(folder: Path, config: LearnConfig, sim: SimConfig, fitness_config: FitnessConfig) -> str:
    """"new", "resume" or "done"; raises BipedError if ``folder`` holds a run with other settings."""
    return RunFolder(folder).state(
        run_identity(config, sim, fitness_config),
        clash=f"{folder} holds a run with other settings than this comparison's; use another --out or remove {folder}",
    )


def run_row(folder: str | Path) -> dict[str, Any]:
    """One run's row (:data:`RUN_COLUMNS` and ``curve``) from its folder.

    Raises:
      BipedError: if ``folder`` holds no finished run.
    """
    run = RunFolder(folder)
    folder = run.path
    best = run.read_best()
    info_path = folder / RUN_INFO_NAME
    info = json.loads(info_path.read_text()) if info_path.is_file() else {}
    rows = run.rows()
    f_t = np.array([r["fitness"]["F_t"] for r in rows], dtype=float)
    walks = [k for k, r in enumerate(rows, start=1) if verdict(r["summary"]) == "walks"]
    f, s = best["fitness"], best["summary"]
    start = best.get("start", {})
    return {
        "optimizer": best["optimizer"],
        "seed": info.get("seed", _seed_of(folder)),
        **{c: float(f[c]) for c in ("F_t", *PAPER_CRITERIA)},
        "steps": int(s["steps"]),
        "distance_m": float(s["distance_m"]),
        "balance_time_s": float(s["balance_time_s"]),
        "cost_of_transport": None if s.get("cost_of_transport") is None else float(s["cost_of_transport"]),
        "fell": bool(s["fell"]),
        "verdict": verdict(s),
        "evaluations": int(best["evaluations"]),
        "evals_to_walk": walks[0] if walks else None,
        "wall_s": info.get("wall_s"),
        "sim_s": float(sum(r["wall_s"] for r in rows)),
        "start_F_t": float(start["fitness"]["F_t"]) if "fitness" in start else None,
        "start_steps": int(start["summary"]["steps"]) if "summary" in start else None,
        "start_verdict": start.get("verdict"),
        "message": best.get("optimizer_message", ""),
        "folder": str(folder),
        "curve": np.maximum.accumulate(f_t).tolist() if f_t.size else [],
    }


def _seed_of(folder: Path) -> int | None:
    name = folder.name
    return int(name[5:]) if name.startswith("seed_") and name[5:].isdigit() else None


# --- running ------------------------------------------------------------------------


def run_compare(
    out: str | Path,
    optimizers: Sequence[str] = DEFAULT_OPTIMIZERS,
    *,
    seeds: int = DEFAULT_SEEDS,
    max_evals: int = DEFAULT_MAX_EVALS,
    base_config: LearnConfig | None = None,
    sim: SimConfig | None = None,
    fitness_config: FitnessConfig | None = None,
    progress: CompareProgress | None = None,
    on_start: StartCallback | None = None,
    start_search: Mapping[str, Any] | None = None,
) -> Comparison:
    """Learns with every optimiser from the same start(s) and tabulates the results.

    Args:
      out: the comparison folder (see the module docstring for its layout).
      optimizers: names in :data:`biped.optimize.methods.METHODS` (default :data:`DEFAULT_OPTIMIZERS`:
        the five of the base install), in table order.
      seeds: how many seeds, 0 .. seeds-1 (see the module docstring for which runs use them).
      max_evals: the budget of every run, in distinct simulations.
      base_config: every ``[learn]`` setting but optimizer, seed and max_evals
        (which the comparison sets) and options (which must be empty: each
        optimiser runs with its defaults); default ``LearnConfig()`` (p0, W = [3 2 1 1]).
      sim, fitness_config: what each evaluation simulates and how it is scored.
      progress: see :data:`CompareProgress`.
      on_start: see :data:`StartCallback` (only with ``start = "auto"``).
      start_search: more :func:`biped.experiments.autostart.find_start`
        keywords (budget, min_steps, batch) for the automatic start.

    Returns:
      A :class:`Comparison`; its table, runs and plot are also written to ``out``.

    Raises:
      BipedError: for an unknown optimiser, bad counts, optimiser options in
        ``base_config``, a bad start, or a run folder holding a run with other settings.
    """
    optimizers = check_optimizers(optimizers)
    seeds = check_count(seeds, "seeds")
    if seeds > MAX_SEEDS:  # --seeds 1000000000 planned a billion runs in memory (a MemoryError traceback)
        raise BipedError(f"--seeds (the comparison's seeds) must be at most {MAX_SEEDS} (50 times the default {DEFAULT_SEEDS}), "
                         f"got {seeds:,}; each seed is one learning run per random optimizer")
    max_evals = check_budget(check_count(max_evals, "max_evals"), "max_evals")
    base_config = base_config or LearnConfig()
    if base_config.options:
        raise BipedError("a comparison runs every optimizer with its default options; remove options from [learn]")
    sim = sim or SimConfig()
    check_variables_act(base_config, sim)  # before the comparison's folder, as every other setting
    fitness_config = fitness_config or FitnessConfig()
    search = dict(start_search or {})
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise BipedError(f"comparison folder {out} is a file; give a folder")
    auto = base_config.start == "auto"
    fixed_start = None if auto else load_gains(base_config.start)  # a bad start fails before any work

    plan = [
        (name, seed, dataclasses.replace(base_config, optimizer=name, seed=seed, max_evals=max_evals))
        for seed in range(seeds)
        for name in optimizers
        if seed in planned_seeds(name, seeds, base_config.start)
    ]
    # Check every folder first, so a clash stops the comparison before any learning.
    states = [_run_state(run_folder(out, name, seed), config, sim, fitness_config) for name, seed, config in plan]
    out.mkdir(parents=True, exist_ok=True)

    starts: list[dict[str, Any]] | None = [] if auto else None
    start_of: dict[int, Gains | None] = {}
    runs = []
    for k, ((name, seed, config), state) in enumerate(zip(plan, states), start=1):
        if auto and seed not in start_of:
            from biped.experiments.autostart import search_start_in

            gains, report = search_start_in(
                out / STARTS_FOLDER / f"seed_{seed}", seed=seed, sim=sim, fitness_config=fitness_config,
                weights=base_config.weights, executor=base_config.executor, workers=base_config.workers,
                address=base_config.address, **search,
            )  # fmt: skip
            start_of[seed] = gains
            starts.append({"seed": seed, "found": gains is not None, "report": report.to_dict()})
            if on_start is not None:
                on_start(seed, report)
        start = start_of[seed] if auto else fixed_start
        if start is None:
            continue  # no automatic start for this seed: no runs
        folder = run_folder(out, name, seed)
        context = progress(k, len(plan), name, seed, state) if progress is not None else None
        if state != "done":
            with context if context is not None else contextlib.nullcontext() as fn:
                result = learn_in_folder(
                    folder, config, sim=sim, fitness_config=fitness_config, resume=state == "resume",
                    progress=fn, render=False, start=start,
                )  # fmt: skip
            write_json(folder / RUN_INFO_NAME, {
                "optimizer": name, "seed": seed, "wall_s": result.wall_s, "simulated": result.simulated,
                "resumed": state == "resume", "nfev": result.nfev,
            })  # fmt: skip
        runs.append(run_row(folder))
    table = summarize(runs, optimizers, seeds=seeds, start=base_config.start, starts=starts)
    comparison = Comparison(table=table, runs=runs, starts=starts, start=base_config.start, max_evals=max_evals)
    write_outputs(comparison, out, duration=sim.episode.duration)
    return comparison

