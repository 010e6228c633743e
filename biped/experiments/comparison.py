"""The optimiser comparison's table: statistics over runs, and the files ``biped compare`` writes.

:func:`summarize` turns one row per run (:data:`RUN_COLUMNS`, from
:func:`biped.experiments.compare.run_row`) into one row per optimiser: mean,
sample standard deviation (none for one run), min and max of every metric in
:data:`METRICS`.  :func:`write_outputs` writes ``compare.csv`` (one row per
optimiser), ``compare.md`` (the table and what it means), ``compare.json``
(the table, one object per optimiser keyed by its name), ``runs.csv`` (one
row per run) and ``compare.png`` (best-so-far F_t against evaluations).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from biped.experiments.artifacts import write_csv_rows, write_json
from biped.outputs import write_text
from biped.optimize.methods import METHODS
from biped.sim.gait import WALK_MIN_SPEED, WALK_STEP_PERIOD


CSV_NAME = "compare.csv"
MD_NAME = "compare.md"
JSON_NAME = "compare.json"
PNG_NAME = "compare.png"
RUNS_CSV_NAME = "runs.csv"

#: The metrics summarised per optimiser (mean, std, min, max over its runs).
METRICS = ("F_t", "steps", "distance_m", "cost_of_transport", "evals_to_walk", "wall_s", "sim_s")

#: The columns of ``runs.csv``, one row per run.
RUN_COLUMNS = (
    "optimizer", "seed", "F_t", "F_l", "F_b", "F_e", "F_c", "steps", "distance_m", "balance_time_s",
    "cost_of_transport", "fell", "verdict", "evaluations", "evals_to_walk", "wall_s", "sim_s",
    "start_F_t", "start_steps", "start_verdict", "message", "folder",
)  # fmt: skip


@dataclasses.dataclass
class Comparison:
    """What :func:`run_compare` found.

    Attributes:
      table: one summary per optimiser, keyed by its name (what ``--json`` prints).
      runs: one row per run (:data:`RUN_COLUMNS` plus ``curve``, the best-so-far F_t
        after each evaluation).
      starts: with an automatic start, one entry per seed: ``{seed, found, report}``;
        otherwise None.
      start: the start as configured (``p0``, a file, ``auto``).
      max_evals: the budget of every run.
    """

    table: dict[str, dict[str, Any]]
    runs: list[dict[str, Any]]
    starts: list[dict[str, Any]] | None
    start: str
    max_evals: int


# --- the table --------------------------------------------------------------------


def _stats(values: Sequence[Any]) -> dict[str, float | int | None] | None:
    """mean, std (sample, None for one value), min, max and n of the non-None values; None if there are none."""
    a = np.array([float(v) for v in values if v is not None], dtype=float)
    if a.size == 0:
        return None
    return {
        "mean": float(a.mean()),
        "std": float(a.std(ddof=1)) if a.size > 1 else None,
        "min": float(a.min()),
        "max": float(a.max()),
        "n": int(a.size),
    }


def summarize(
    runs: Sequence[Mapping[str, Any]],
    optimizers: Sequence[str],
    *,
    seeds: int,
    start: str,
    starts: Sequence[Mapping[str, Any]] | None = None,
) -> dict[str, dict[str, Any]]:
    """The per-optimiser table: one object per optimiser, keyed by its name."""
    found = None if starts is None else sum(1 for s in starts if s["found"])
    table = {}
    for name in optimizers:
        mine = [r for r in runs if r["optimizer"] == name]
        deterministic = METHODS[name].deterministic
        table[name] = {
            "optimizer": name,
            "deterministic": deterministic,
            # a deterministic method from a fixed start: every seed would repeat this run
            "seed_independent": deterministic and start != "auto",
            "seeds": sorted(int(r["seed"]) for r in mine if r["seed"] is not None),
            "seeds_asked": seeds,
            "runs": len(mine),
            "full_walks": sum(1 for r in mine if r["verdict"] == "walks"),
            "reached_walk": sum(1 for r in mine if r["evals_to_walk"] is not None),
            "starts_found": found,
            **{m: _stats([r[m] for r in mine]) for m in METRICS},
        }
    return table


def _number(value: float, key: str) -> str:
    if key in ("evals_to_walk", "steps"):
        return f"{value:.0f}" if float(value).is_integer() else f"{value:.1f}"
    if key in ("wall_s", "sim_s"):
        return f"{value:.1f}"
    return f"{value:.2f}"


def format_stats(stats: Mapping[str, Any] | None, key: str) -> str:
    """``mean ± std (min–max)``, or the value alone for one run, or ``-`` for none."""
    if stats is None:
        return "-"
    if stats["n"] == 1:
        return _number(stats["mean"], key)
    return (f"{_number(stats['mean'], key)} ± {_number(stats['std'], key)} "
            f"({_number(stats['min'], key)}–{_number(stats['max'], key)})")


_MD_COLUMNS = (
    ("runs", "runs"), ("full_walks", "best walks 5.5 s"), ("F_t", "best F_t"), ("steps", "steps"),
    ("distance_m", "distance (m)"), ("cost_of_transport", "cost of transport"),
    ("evals_to_walk", "evals to first walk"), ("wall_s", "wall (s)"),
)  # fmt: skip


def _md_cell(row: Mapping[str, Any], key: str) -> str:
    if key == "runs":
        return f"{row['runs']} (deterministic)" if row["seed_independent"] else str(row["runs"])
    if key == "full_walks":
        return f"{row['full_walks']}/{row['runs']}"
    if key == "evals_to_walk":
        if row["reached_walk"] == 0:
            return "never"
        cell = format_stats(row[key], key)
        return cell if row["reached_walk"] == row["runs"] else f"{cell} [{row['reached_walk']}/{row['runs']} runs]"
    return format_stats(row[key], key)


def format_markdown(comparison: Comparison, *, title: str | None = "Optimizer comparison", duration: float | None = None) -> str:
    """``compare.md``: the table and what it means (with a ``# title`` line unless ``title`` is None)."""
    episode = f"{duration:g} s" if duration else "the whole episode"
    lines = [f"# {title}", ""] if title else []
    first = next(iter(comparison.table.values()), None)
    seeds = first["seeds_asked"] if first else 0
    lines.append(f"Start: {comparison.start}; budget: {comparison.max_evals} distinct simulations per run; "
                 f"seeds 0..{seeds - 1}.")
    lines.append("")
    headers = [h.replace("5.5 s", episode) for _, h in _MD_COLUMNS]
    lines.append("| optimizer | " + " | ".join(headers) + " |")
    lines.append("|---|" + "|".join("---:" for _ in _MD_COLUMNS) + "|")
    for name, row in comparison.table.items():
        lines.append(f"| {name} | " + " | ".join(_md_cell(row, key) for key, _ in _MD_COLUMNS) + " |")
    lines.append("")
    lines.append("Cells: mean ± sample std (min–max) over the runs; a single value for one run.")
    fixed = [name for name, row in comparison.table.items() if row["seed_independent"]]
    if fixed:
        lines.append(f"{', '.join(fixed)}: deterministic; from the fixed start {comparison.start} every seed gives "
                     "the same run, so each was run once.")
    lines.append(f"best walks: runs whose best gains walk {episode} (no fall, a step per {WALK_STEP_PERIOD:g} s "
                 f"and {WALK_MIN_SPEED:g} m/s at least); "
                 "evals to first walk: distinct simulations until the first such walk, over the runs that had one.")
    lines.append("wall: the session that finished each run (it depends on the executor and the machine's load).")
    if comparison.starts is not None:
        found = [s for s in comparison.starts if s["found"]]
        lost = [s for s in comparison.starts if not s["found"]]
        walking = sum(1 for s in found if not s["report"]["summary"]["fell"])
        lines.append(f"auto start: found for {len(found)} of {len(comparison.starts)} seeds"
                     + (f" (not for seed {', '.join(str(s['seed']) for s in lost)})" if lost else "")
                     + f"; {walking} of the found starts already walk {episode}.")
    lines.append("")
    return "\n".join(lines)


def write_csv(table: Mapping[str, Mapping[str, Any]], path: Path) -> Path:
    """``compare.csv``: one row per optimiser; each metric as ``<m>_mean, _std, _min, _max, _n``."""
    head = ["optimizer", "deterministic", "seed_independent", "seeds_asked", "runs", "full_walks", "reached_walk",
            "starts_found"]
    columns = head + [f"{m}_{s}" for m in METRICS for s in ("mean", "std", "min", "max", "n")]
    stats = ("mean", "std", "min", "max", "n")
    rows = ([row[c] for c in head] + [(row[m] or {}).get(s) for m in METRICS for s in stats] for row in table.values())
    return write_csv_rows(path, columns, rows)


def write_runs_csv(runs: Sequence[Mapping[str, Any]], path: Path) -> Path:
    """``runs.csv``: one row per run (:data:`RUN_COLUMNS`)."""
    return write_csv_rows(path, RUN_COLUMNS, ([run[c] for c in RUN_COLUMNS] for run in runs))


def plot_curves(comparison: Comparison, path: str | Path, *, title: str = "") -> Path:
    """Best-so-far F_t against evaluations, per optimiser (:func:`biped.viz.study_plots.comparison_curves`)."""
    from biped.viz.study_plots import comparison_curves

    series = []
    for name, row in comparison.table.items():
        curves = [r["curve"] for r in comparison.runs if r["optimizer"] == name and r["curve"]]
        label = f"{name} ({len(curves)} run{'s' if len(curves) > 1 else ''}" + (", deterministic)" if row["seed_independent"] else ")")
        walks = [r["evals_to_walk"] for r in comparison.runs if r["optimizer"] == name and r["evals_to_walk"]]
        series.append((label, curves, walks))
    return comparison_curves(series, comparison.max_evals, path,
                             title=title or f"From {comparison.start}: mean over runs, band min–max, | first full walk")  # fmt: skip


def write_outputs(comparison: Comparison, out: str | Path, *, duration: float | None = None) -> list[Path]:
    """Writes compare.csv, compare.md, compare.json, runs.csv and compare.png into ``out``."""
    out = Path(out)
    written = [write_csv(comparison.table, out / CSV_NAME)]
    md = out / MD_NAME
    write_text(md, format_markdown(comparison, duration=duration))
    written.append(md)
    write_json(out / JSON_NAME, comparison.table)
    written.append(out / JSON_NAME)
    written.append(write_runs_csv(comparison.runs, out / RUNS_CSV_NAME))
    written.append(plot_curves(comparison, out / PNG_NAME))
    return written
