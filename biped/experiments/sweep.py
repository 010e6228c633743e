"""``biped sweep``: the weight study of section V (Figs. 4 and 5).

The paper chose its fitness weights W = [w_l w_b w_e w_c] by learning once
per candidate W and comparing the best results' criteria:

* Fig. 4: W = [1 1 1 1], [2 1 1 1], [1 2 1 1], [1 1 2 1], [1 1 1 2], to find
  the first priority (the paper: only w_l first makes the robot walk);
* Fig. 5: W = [3 2 1 1], [3 1 2 1], [3 1 1 2], to find the second one (the
  paper: [3 2 1 1] performs best, and is kept for the rest of the paper).

:func:`run_sweep` runs one learning per W, each in its own run folder
``DIR/w_<wl>-<wb>-<we>-<wc>/`` written by
:func:`biped.experiments.learn.learn_in_folder`, so an interrupted sweep is
resumed by running it again: finished runs (those with a ``best.json``) are
read back, not re-learned, and a half-done run resumes from its journal.
It then writes ``sweep.csv``, ``sweep.md``, ``sweep.png`` (every W) and
``fig4.png`` / ``fig5.png`` (the W of each paper figure that the sweep has).

F_t depends on W, so the F_t of two rows are not comparable; every row also
carries ``F_t_paper``, its criteria weighted with the paper's final W =
[3 2 1 1], as one common yardstick.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, Callable, ContextManager, Mapping, Sequence

from biped.errors import BipedError
from biped.experiments.artifacts import write_csv_rows
from biped.experiments.learn import LearnConfig, ProgressFn, check_variables_act, learn_in_folder, run_identity
from biped.experiments.runfolder import BEST_NAME, RunFolder
from biped.outputs import write_text
from biped.sim.gait import verdict
from biped.criteria import PAPER_CRITERIA, PAPER_WEIGHTS, FitnessConfig, check_weights, weights_label
from biped.sim.config import SimConfig

Weights = tuple[float, float, float, float]

#: Fig. 4's weight vectors: which criterion comes first.
FIG4_WEIGHTS: tuple[Weights, ...] = ((1, 1, 1, 1), (2, 1, 1, 1), (1, 2, 1, 1), (1, 1, 2, 1), (1, 1, 1, 2))
#: Fig. 5's weight vectors: w_l = 3 first, then which criterion second.
FIG5_WEIGHTS: tuple[Weights, ...] = ((3, 2, 1, 1), (3, 1, 2, 1), (3, 1, 1, 2))
#: The whole study of section V, in the paper's order.
DEFAULT_WEIGHTS: tuple[Weights, ...] = FIG4_WEIGHTS + FIG5_WEIGHTS

#: The weight vectors each paper figure shows.
FIGURE_WEIGHTS: dict[str, tuple[Weights, ...]] = {"fig4": FIG4_WEIGHTS, "fig5": FIG5_WEIGHTS}

CSV_NAME = "sweep.csv"
MD_NAME = "sweep.md"
PNG_NAME = "sweep.png"

#: The columns of ``sweep.csv``, ``sweep.md`` and ``--json``, in order.
COLUMNS = (
    "weights", "F_l", "F_b", "F_e", "F_c", "F_t", "F_t_paper", "steps", "distance_m", "balance_time_s",
    "fell", "verdict", "evaluations", "start_F_t", "folder",
)

#: ``progress(index, total, weights, state)`` before each run; ``state`` is
#: "done" (read back, not learned), "resume" or "new".  For the runs that
#: learn, it may return a context manager whose value is a
#: :data:`biped.experiments.learn.ProgressFn` (or None) for that run.
SweepProgress = Callable[[int, int, Weights, str], "ContextManager[ProgressFn | None] | None"]


def _number(w: float) -> str:
    # repr is the shortest text that reads back as the same float, so two weights never share a name
    # (%g made 0.1234567 and 0.12345671 one folder); a whole number drops its ".0" (w_3-2-1-1).
    text = repr(float(w) + 0.0).removesuffix(".0")  # + 0.0: -0.0 is 0
    return text.replace("-", "m")  # a folder name without a leading or doubled '-'


def run_folder_name(weights: Sequence[float]) -> str:
    """The sub-folder of one W's run: ``w_3-2-1-1``, ``w_0.1234567-1-1-1`` (``m`` for a minus sign).

    Exact: two different weight vectors always get two different folders.
    """
    return "w_" + "-".join(_number(w) for w in check_weights(weights))


def check_weights_list(weights_list: Sequence[Sequence[float]]) -> tuple[Weights, ...]:
    """Returns ``weights_list`` as a tuple of distinct 4-tuples, or raises BipedError."""
    if isinstance(weights_list, str) or not isinstance(weights_list, Sequence) or not weights_list:
        raise BipedError(f"a sweep needs at least one weight vector, got {weights_list!r}")
    out: list[Weights] = []
    for k, weights in enumerate(weights_list, start=1):
        if isinstance(weights, str) or not isinstance(weights, Sequence) or len(weights) != 4:
            raise BipedError(
                f"weight vector {k} {weights!r} needs 4 numbers w_l,w_b,w_e,w_c (e.g. 3,2,1,1)"
            )
        w = check_weights(weights)
        if w in out:
            raise BipedError(f"weight vector {k} {weights_label(w)} is given twice; give each W once")
        out.append(w)
    return tuple(out)


def parse_weights_list(text: str) -> tuple[Weights, ...]:
    """Parses ``"1,1,1,1;2,1,1,1"`` (``;`` between vectors, ``,`` within one).

    Raises:
      BipedError: naming the first vector that is not 4 finite numbers, or a repeated one.
    """
    vectors = [v.strip() for v in text.split(";") if v.strip()]
    if not vectors:
        raise BipedError(f"--weights-list needs weight vectors like '1,1,1,1;2,1,1,1', got {text!r}")
    parsed = []
    for k, vector in enumerate(vectors, start=1):
        parts = [p for p in vector.replace(" ", "").split(",") if p]
        if len(parts) != 4:
            raise BipedError(
                f"--weights-list vector {k} {vector!r} has {len(parts)} numbers; each needs 4 (w_l,w_b,w_e,w_c)"
            )
        try:
            parsed.append(tuple(float(p) for p in parts))
        except ValueError:
            raise BipedError(f"--weights-list vector {k} {vector!r} holds a non-number") from None
    try:
        return check_weights_list(parsed)
    except BipedError as exc:
        raise BipedError(f"--weights-list: {exc}") from None


# --- rows --------------------------------------------------------------------


def paper_weighted(fitness: Mapping[str, float]) -> float:
    """F_t of the criteria under the paper's final W = [3 2 1 1] (eq. 6)."""
    return sum(w * float(fitness[c]) for w, c in zip(PAPER_WEIGHTS, PAPER_CRITERIA))


def read_best(folder: Path) -> dict[str, Any]:
    """The ``best.json`` of a run folder, or raises BipedError naming what is missing."""
    return RunFolder(folder).read_best()


def row_from_best(best: Mapping[str, Any], folder: Path | str) -> dict[str, Any]:
    """One table row (:data:`COLUMNS`) from a run's ``best.json``.

    Raises:
      BipedError: naming the field of a damaged ``best.json``.
    """
    try:
        return _row(best, folder)
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise BipedError(
            f"{Path(folder) / BEST_NAME} is damaged ({type(exc).__name__}: {exc}); run its biped learn again or remove it"
        ) from None


def _row(best: Mapping[str, Any], folder: Path | str) -> dict[str, Any]:
    f, s = best["fitness"], best["summary"]
    start = best.get("start", {}).get("fitness", {})
    return {
        "weights": [float(w) for w in best["weights"]],
        **{c: float(f[c]) for c in (*PAPER_CRITERIA, "F_t")},
        "F_t_paper": paper_weighted(f),
        "steps": int(s["steps"]),
        "distance_m": float(s["distance_m"]),
        "balance_time_s": float(s["balance_time_s"]),
        "fell": bool(s["fell"]),
        "verdict": best.get("verdict") or verdict(s),
        "evaluations": int(best.get("evaluations", 0)),
        "start_F_t": float(start["F_t"]) if "F_t" in start else None,
        "folder": str(folder),
    }


def read_sweep(folder: str | Path) -> list[dict[str, Any]]:
    """The rows of every finished run under a sweep folder, ordered as :data:`DEFAULT_WEIGHTS`.

    Runs with other weights follow, in the order of their folder names.

    Raises:
      BipedError: if ``folder`` does not exist or holds no finished run.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise BipedError(f"sweep folder {folder} does not exist; run biped sweep --out {folder} first")
    rows = [row_from_best(read_best(sub), sub) for sub in sorted(folder.iterdir()) if (sub / BEST_NAME).is_file()]
    if not rows:
        raise BipedError(
            f"{folder} holds no sweep: no finished run in its sub-folders (*/{BEST_NAME}); run biped sweep --out {folder}"
        )
    order = {w: k for k, w in enumerate(DEFAULT_WEIGHTS)}
    return sorted(rows, key=lambda r: order.get(tuple(r["weights"]), len(order)))


def figure_rows(rows: Sequence[Mapping[str, Any]], name: str) -> list[Mapping[str, Any]]:
    """The rows of paper figure ``name`` ("fig4" or "fig5"), in the paper's order."""
    by_weights = {tuple(r["weights"]): r for r in rows}
    return [by_weights[w] for w in FIGURE_WEIGHTS[name] if w in by_weights]


# --- writing -----------------------------------------------------------------


def _cell(value: Any, key: str) -> str:
    if key == "weights":
        return weights_label(value)
    if value is None:
        return ""
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.3f}"
    return str(value)


def write_csv(rows: Sequence[Mapping[str, Any]], path: Path) -> Path:
    """``sweep.csv``: one row per W, full precision, weights as ``3 2 1 1``."""
    cells = ([" ".join(f"{w:g}" for w in row["weights"]) if c == "weights" else row[c] for c in COLUMNS] for row in rows)
    return write_csv_rows(path, COLUMNS, cells)


_MD_HEADERS = {
    "weights": "W", "F_t": "F_t (own W)", "F_t_paper": "F_t at [3 2 1 1]", "distance_m": "distance (m)",
    "balance_time_s": "T_b (s)", "evaluations": "evals", "start_F_t": "start F_t",
}


def format_markdown(rows: Sequence[Mapping[str, Any]], *, title: str | None = "Weight study (section V)") -> str:
    """``sweep.md``: the table as GitHub Markdown (with a ``# title`` line unless ``title`` is None)."""
    columns = [c for c in COLUMNS if c != "folder"]
    lines = [f"# {title}", ""] if title else []
    lines.append("| " + " | ".join(_MD_HEADERS.get(c, c) for c in columns) + " |")
    lines.append("|" + "|".join("---" if c in ("weights", "verdict") else "---:" for c in columns) + "|")
    for row in rows:
        lines.append("| " + " | ".join(_cell(row[c], c) for c in columns) + " |")
    lines += [
        "",
        "F_t (own W) is the fitness each run maximised; it is not comparable across rows.",
        "F_t at [3 2 1 1] weights every row's criteria with the paper's final W, a common yardstick.",
        "",
    ]
    return "\n".join(lines)


def write_outputs(rows: Sequence[Mapping[str, Any]], out: Path) -> list[Path]:
    """Writes ``sweep.csv``, ``sweep.md``, ``sweep.png`` and ``fig4.png`` / ``fig5.png`` into ``out``.

    A paper figure is written only when the sweep holds at least one of its W.

    Returns:
      the paths written.
    """
    from biped.viz.study_plots import WEIGHT_FIGURE_TITLES, plot_weight_study

    out = Path(out)
    written = [write_csv(rows, out / CSV_NAME)]
    md = out / MD_NAME
    write_text(md, format_markdown(rows))
    written.append(md)
    written.append(plot_weight_study(rows, out / PNG_NAME, title="Criteria of the best result per weight vector"))
    for name, title in WEIGHT_FIGURE_TITLES.items():
        chosen = figure_rows(rows, name)
        if chosen:
            written.append(plot_weight_study(chosen, out / f"{name}.png", title=title))
    return written


# --- running -----------------------------------------------------------------


def _run_state(folder: Path, config: LearnConfig, sim: SimConfig, fitness_config: FitnessConfig) -> str:
    """"done", "resume" or "new" for the run of ``config`` in ``folder``.

    Raises:
      BipedError: if ``folder`` holds a run with other settings.
    """
    return RunFolder(folder).state(
        run_identity(config, sim, fitness_config),
        clash=f"{folder} holds a run with other settings than this sweep's; use another --out or remove {folder}",
    )


def run_sweep(
    out: str | Path,
    weights_list: Sequence[Sequence[float]] = DEFAULT_WEIGHTS,
    base_config: LearnConfig | None = None,
    *,
    sim: SimConfig | None = None,
    fitness_config: FitnessConfig | None = None,
    progress: SweepProgress | None = None,
    render: bool = True,
) -> list[dict[str, Any]]:
    """Learns once per weight vector and tabulates the best results.

    Args:
      out: the sweep folder; run ``k`` goes to ``out / run_folder_name(W_k)``.
      weights_list: the W = (w_l, w_b, w_e, w_c) to learn with, in table order
        (default :data:`DEFAULT_WEIGHTS`, the paper's eight).
      base_config: every ``[learn]`` setting but the weights (default
        ``LearnConfig()``: p0, the paper's Powell, 400 evaluations).
      sim: what each evaluation simulates (default ``SimConfig()``).
      fitness_config: fitness normalisers (default ``FitnessConfig()``).
      progress: see :data:`SweepProgress`.
      render: write each run's before/after filmstrips and animations.

    Returns:
      one row per W (keys :data:`COLUMNS`), as written to ``sweep.csv``.

    Raises:
      BipedError: for a bad weight vector, or a run folder holding a run with
        other settings.
    """
    weights_list = check_weights_list(weights_list)
    base_config = base_config or LearnConfig()
    sim = sim or SimConfig()
    check_variables_act(base_config, sim)  # before the sweep's folder, as every other setting
    fitness_config = fitness_config or FitnessConfig()
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise BipedError(f"sweep folder {out} is a file; give a folder")
    out.mkdir(parents=True, exist_ok=True)
    configs = [dataclasses.replace(base_config, weights=w) for w in weights_list]
    folders = [out / run_folder_name(w) for w in weights_list]
    # Check every folder first, so a clash stops the sweep before hours of learning.
    states = [_run_state(f, c, sim, fitness_config) for f, c in zip(folders, configs)]
    rows = []
    for k, (weights, config, folder, state) in enumerate(zip(weights_list, configs, folders, states), start=1):
        context = progress(k, len(weights_list), weights, state) if progress is not None else None
        if state != "done":
            if context is None:
                learn_in_folder(folder, config, sim=sim, fitness_config=fitness_config, resume=state == "resume", render=render)
            else:
                with context as fn:
                    learn_in_folder(
                        folder, config, sim=sim, fitness_config=fitness_config, resume=state == "resume",
                        progress=fn, render=render,
                    )
        rows.append(row_from_best(read_best(folder), folder))
    write_outputs(rows, out)
    return rows
