"""Reading a run folder: the files that ``biped learn``, ``sweep``, ``compare``, ``robustness`` and ``analyze`` leave.

Only the files are read: the journal read-only through
:class:`biped.experiments.journal.Journal` (the one place its format and
checks live; imported lazily), the rest through :mod:`biped.inputs`, the
bounded reader of user files, with the run folder as the limit: a file that
is a symbolic link out of its folder (or into /proc, /sys, /dev) is refused,
and so is a sweep or comparison member that is a link.  Each kind of file
has its size bound (JSON results :data:`biped.inputs.MAX_RESULT_BYTES`,
``config.toml`` :data:`~biped.inputs.MAX_CONFIG_BYTES`, CSV tables
:data:`~biped.inputs.MAX_TABLE_BYTES`, embedded PNG and GIF images
:data:`~biped.inputs.MAX_IMAGE_BYTES`), checked before the file is read,
and JSON and TOML their bounded nesting and digits.  A report reads a
journal's count, its best ``top`` rows and its first, each row checked as
it is read: a million-row journal costs what a small one does.  Nothing of
the learning code is imported (a report of a run can be made while the run
is still writing it, and reading a folder costs no numba compilation).

A folder's kinds are recognised by their files (:data:`MARKERS`); a folder
may hold more than one (an ``analyze`` and a ``robustness`` written into the
same folder).  Every unreadable or corrupt file is a one-line
:class:`biped.errors.BipedError` naming the file and the fix.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import os
import sqlite3
from pathlib import Path
from typing import Any, Mapping

from biped.errors import BipedError
from biped.inputs import (check_path, MAX_CONFIG_BYTES, MAX_IMAGE_BYTES, MAX_RESULT_BYTES, MAX_TABLE_BYTES, confined, parse_json,
                          parse_toml, read_bytes, read_text)  # fmt: skip

# The file names the writers use (biped.experiments.*; tests/test_report.py checks they agree).
JOURNAL_NAME = "journal.sqlite"
BEST_NAME = "best.json"
RUN_NAME = "run.json"  # biped.experiments.learn.RUN_NAME: the last session's context
CONFIG_NAME = "config.toml"
AUTOSTART_NAME = "autostart.json"
SWEEP_CSV_NAME = "sweep.csv"
SWEEP_FIGURES = ("sweep.png", "fig4.png", "fig5.png")
COMPARE_JSON_NAME = "compare.json"
COMPARE_RUNS_NAME = "runs.csv"
COMPARE_FIGURE = "compare.png"
ROBUSTNESS_NAME = "robustness.json"
ROBUSTNESS_FIGURE = "survival.png"
ANALYSIS_NAME = "analysis.json"
ANALYSIS_FIGURES = ("phase_portraits.png", "convergence.png", "steps.png")
INPUTS_NAME = "inputs.json"  # biped.experiments.artifacts.INPUTS_NAME: what a walk, analysis or study walked
#: A learn run's figures and animations, in the order a reader wants them.
LEARN_FIGURES = ("learning_curve.png", "before_filmstrip.png", "after_filmstrip.png", "before.gif", "after.gif")

#: The file that marks each kind of folder, and the command that writes it.
MARKERS = {
    "learn": (JOURNAL_NAME, "biped learn"),
    "sweep": (SWEEP_CSV_NAME, "biped sweep"),
    "compare": (COMPARE_JSON_NAME, "biped compare"),
    "robustness": (ROBUSTNESS_NAME, "biped robustness"),
    "analysis": (ANALYSIS_NAME, "biped analyze"),
}

CRITERIA = ("F_l", "F_b", "F_e", "F_c", "F_f", "F_p", "F_v", "F_cot", "F_t")
#: How many of the journal's best evaluations a report lists by default.
TOP_DEFAULT = 25


def verdict(summary: Mapping[str, Any]) -> str:
    """"walks", "stands" or "falls" for a walk summary: the project's one definition, imported here only.

    Raises:
      BipedError: if the summary lacks what the verdict reads.
    """
    from biped.sim.gait import verdict as gait_verdict

    try:
        return gait_verdict(summary)
    except (KeyError, TypeError, ValueError) as exc:
        raise BipedError(f"a walk summary lacks a usable {exc} for its verdict; the file was not written by biped") from None


# --- learn runs -------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Evaluation:
    """One journal row.

    Attributes:
      seq: the evaluation's place in the run (1 is the start).
      gains: the 13 gains by name, as journaled.
      fitness: F_l .. F_t.
      summary: the walk summary (steps, distance_m, balance_time_s, fell, ...).
      wall_s: s, the time the evaluation took.
      verdict: "walks", "stands" or "falls".
    """

    seq: int
    gains: dict[str, Any]
    fitness: dict[str, float]
    summary: dict[str, Any]
    wall_s: float
    verdict: str


@dataclasses.dataclass(frozen=True)
class LearnRun:
    """What a learn run folder holds.

    Attributes:
      folder: the run folder.
      best: ``best.json`` (gains, fitness, summary, verdict, start, evaluations,
        optimizer, optimizer_message, weights), or None while the run has not finished.
      config_text: ``config.toml`` as written, or None if absent.
      config: ``config.toml`` parsed (its tables), or the journal's stored settings.
      evaluations: how many evaluations the journal holds.
      sim_s: s, the summed time of those evaluations.
      top: the journal's best evaluations by F_t, best first.
      start: the journal's first evaluation (the start), or None for an empty journal.
      autostart: ``autostart.json`` when the start was searched automatically.
      figures: file name -> path of the figures and animations present (:data:`LEARN_FIGURES`).
      context: ``run.json`` (when, with which biped and at what cost the last session ran), or None.
    """

    folder: Path
    best: dict[str, Any] | None
    config_text: str | None
    config: dict[str, Any]
    evaluations: int
    sim_s: float
    top: list[Evaluation]
    start: Evaluation | None
    autostart: dict[str, Any] | None
    figures: dict[str, Path]
    context: dict[str, Any] | None = None


def _journal_error(path: Path, what: str) -> BipedError:
    return BipedError(f"{path} is not a readable biped journal ({what}); point biped report at a run folder biped learn wrote")


def _evaluation(row: Mapping[str, Any]) -> Evaluation:
    """An Evaluation from a checked journal row (biped.experiments.journal.Journal)."""
    return Evaluation(seq=row["seq"], gains=row["gains"], fitness=row["fitness"], summary=row["summary"],
                      wall_s=float(row["wall_s"]), verdict=verdict(row["summary"]))  # fmt: skip


def read_journal(path: Path, *, top: int = TOP_DEFAULT) -> tuple[int, float, list[Evaluation], Evaluation | None, Any]:
    """Reads a journal read-only: (count, summed wall s, best ``top`` rows, first row, stored config).

    Only the rows shown are read (and each is checked: its digest and its
    contents), never the whole journal.

    Raises:
      BipedError: if the file is no SQLite database, lacks the journal's
        tables, or a row read fails its checks.
    """
    from biped.experiments.journal import Journal  # the one place the journal's format and checks live

    confined(path, path.parent, what="journal")
    try:
        with Journal(path, readonly=True, verify=False) as journal:
            count, sim_s = len(journal), journal.wall_s()
            best, first = journal.top(top), journal.first()
            stored = journal.get_meta("config")
    except sqlite3.Error as exc:  # a page damaged after it was opened
        raise _journal_error(path, str(exc)) from None
    return count, sim_s, [_evaluation(r) for r in best], None if first is None else _evaluation(first), stored


def read_json(path: Path, *, what: str) -> Any:
    """A JSON file of a run folder, or raises BipedError naming it (``what`` says which command writes it)."""
    text = read_text(path, what="result file", max_bytes=MAX_RESULT_BYTES, within=path.parent)
    try:
        return parse_json(text, source=str(path))
    except BipedError as exc:
        raise BipedError(f"{str(exc).removesuffix('; fix the file')}; it is corrupt: run {what} again or remove it") from None


def read_image(path: Path) -> bytes:
    """A PNG or GIF of a run folder, for a report to embed: a file of the folder, at most MAX_IMAGE_BYTES.

    Raises:
      BipedError: if it leads out of its folder, is too large, or is no PNG or GIF.
    """
    data = read_bytes(path, what="figure", max_bytes=MAX_IMAGE_BYTES, within=path.parent)
    if not data.startswith((b"\x89PNG\r\n\x1a\n", b"GIF87a", b"GIF89a")):
        raise BipedError(f"figure {path} is not a PNG or GIF image; remove it or run the command that drew it again")
    return data


def _read_best(path: Path) -> dict[str, Any]:
    best = read_json(path, what="biped learn")
    if not isinstance(best, dict):
        raise BipedError(f"{path} is not a best.json written by biped learn (not a JSON object)")
    for key in ("gains", "fitness", "summary"):
        if not isinstance(best.get(key), dict):
            raise BipedError(f"{path} is not a best.json written by biped learn (it lacks the object {key!r})")
    from biped.control.gains import Gains

    # the gains the report shows and walks a minute: a hand-edited or corrupt entry (a NaN, a string, a
    # missing gain) is told in one line, as `biped walk --gains best.json` tells it, not drawn as a blank
    Gains.from_mapping(best["gains"], source=f"{path} (its 'gains' entry)")
    if "verdict" not in best:
        best["verdict"] = verdict(best["summary"])
    start = best.get("start")
    if isinstance(start, dict) and isinstance(start.get("summary"), dict) and "verdict" not in start:
        start["verdict"] = verdict(start["summary"])
    return best


def _read_config(path: Path) -> tuple[str, dict[str, Any]]:
    try:
        text = read_text(path, what="config file", max_bytes=MAX_CONFIG_BYTES, within=path.parent)
        return text, parse_toml(text, source=str(path))
    except BipedError as exc:
        raise BipedError(f"cannot read {path} ({exc}); it is corrupt: remove it (the journal keeps the run's settings)") from None


def read_learn(folder: Path, *, top: int = TOP_DEFAULT) -> LearnRun:
    """Reads a learn run folder.

    Args:
      folder: a folder ``biped learn --out`` wrote (finished or not).
      top: how many of the best evaluations to keep.

    Raises:
      BipedError: if the folder has no journal, or a file is corrupt.
    """
    journal = folder / JOURNAL_NAME
    if not journal.is_file():
        raise BipedError(f"{folder} holds no {JOURNAL_NAME}, so no learning run to report; give the folder biped learn --out wrote")
    count, sim_s, best_rows, first, stored = read_journal(journal, top=top)
    best = _read_best(folder / BEST_NAME) if (folder / BEST_NAME).is_file() else None
    config_text, config = None, stored if isinstance(stored, dict) else {}
    if (folder / CONFIG_NAME).is_file():
        config_text, config = _read_config(folder / CONFIG_NAME)
    autostart = read_json(folder / AUTOSTART_NAME, what="biped learn --start auto") if (folder / AUTOSTART_NAME).is_file() else None
    figures = {name: folder / name for name in LEARN_FIGURES if (folder / name).is_file()}
    context = read_json(folder / RUN_NAME, what="biped learn's run context") if (folder / RUN_NAME).is_file() else None
    return LearnRun(folder=folder, best=best, config_text=config_text, config=config, evaluations=count, sim_s=sim_s,
                    top=best_rows, start=first, autostart=autostart if isinstance(autostart, dict) else None,
                    figures=figures, context=context if isinstance(context, dict) else None)  # fmt: skip


# --- sweeps and comparisons --------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class CsvTable:
    """A CSV table as written: its header and its rows (strings, as in the file)."""

    path: Path
    header: list[str]
    rows: list[dict[str, str]]


def read_csv(path: Path) -> CsvTable:
    """A CSV table with a header line, or raises BipedError naming the file."""
    text = read_text(path, what="table", max_bytes=MAX_TABLE_BYTES, within=path.parent)
    try:
        reader = csv.DictReader(io.StringIO(text, newline=""))
        rows = list(reader)
        header = list(reader.fieldnames or [])
    except csv.Error as exc:
        raise BipedError(f"cannot read {path} ({exc}); it is corrupt: run the command that wrote it again") from None
    if not header or any(None in row or None in row.values() for row in rows):
        raise BipedError(f"{path} is not a table biped wrote (no header, or a row shorter or longer than the header)")
    return CsvTable(path=path, header=header, rows=rows)


def sub_run(folder: Path, recorded: str, depth: int) -> Path | None:
    """The sub-run folder of a table row: the last ``depth`` parts of the path it recorded, under ``folder``.

    A sweep or comparison records each run's folder as it was given (relative to
    where it ran, or absolute); under ``folder`` it is the last one (``w_3-2-1-1``)
    or two (``cma/seed_0``) parts.  None if that folder holds no finished run.
    """
    parts = Path(recorded).parts[-depth:] if recorded else ()
    if len(parts) != depth or any(p in ("..", ".") for p in parts):
        return None
    path = folder.joinpath(*parts)
    if not ((path / BEST_NAME).is_file() and (path / JOURNAL_NAME).is_file()):
        return None
    if os.path.realpath(path) != os.path.join(os.path.realpath(folder), *parts):
        raise BipedError(
            f"{path} is a link to another folder ({os.path.realpath(path)}), not a run of {folder}; a report writes "
            "its page into each run: replace the link by the run's folder or remove it"
        )
    return path


@dataclasses.dataclass(frozen=True)
class Sweep:
    """A ``biped sweep`` folder: ``sweep.csv``, its figures, a run folder per W."""

    folder: Path
    table: CsvTable
    figures: dict[str, Path]
    runs: dict[int, Path]  # row index -> its run folder (finished runs only)


def read_sweep(folder: Path) -> Sweep:
    table = read_csv(folder / SWEEP_CSV_NAME)
    runs = {k: path for k, row in enumerate(table.rows) if (path := sub_run(folder, row.get("folder", ""), 1))}
    figures = {name: folder / name for name in SWEEP_FIGURES if (folder / name).is_file()}
    return Sweep(folder=folder, table=table, figures=figures, runs=runs)


@dataclasses.dataclass(frozen=True)
class Compare:
    """A ``biped compare`` folder: the per-optimizer table, every run, the curves, a run folder per run."""

    folder: Path
    table: dict[str, dict[str, Any]]
    runs_table: CsvTable | None
    figures: dict[str, Path]
    runs: dict[int, Path]  # runs.csv row index -> its run folder (finished runs only)


def read_compare(folder: Path) -> Compare:
    table = read_json(folder / COMPARE_JSON_NAME, what="biped compare")
    if not isinstance(table, dict) or not all(isinstance(row, dict) for row in table.values()):
        raise BipedError(f"{folder / COMPARE_JSON_NAME} is not a comparison biped compare wrote (one object per optimizer)")
    runs_table = read_csv(folder / COMPARE_RUNS_NAME) if (folder / COMPARE_RUNS_NAME).is_file() else None
    rows = runs_table.rows if runs_table else []
    runs = {k: path for k, row in enumerate(rows) if (path := sub_run(folder, row.get("folder", ""), 2))}
    figures = {COMPARE_FIGURE: folder / COMPARE_FIGURE} if (folder / COMPARE_FIGURE).is_file() else {}
    return Compare(folder=folder, table=table, runs_table=runs_table, figures=figures, runs=runs)


# --- robustness and limit-cycle analyses ---------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Study:
    """A folder of one JSON result and its figures (``robustness`` or ``analyze``)."""

    folder: Path
    data: dict[str, Any]
    figures: dict[str, Path]
    inputs: dict[str, Any] | None = None  # inputs.json: the command, gains and settings (older folders have none)


def _read_study(folder: Path, name: str, figures: tuple[str, ...], what: str) -> Study:
    data = read_json(folder / name, what=what)
    if not isinstance(data, dict):
        raise BipedError(f"{folder / name} is not a result {what} wrote (not a JSON object)")
    inputs = read_json(folder / INPUTS_NAME, what=what) if (folder / INPUTS_NAME).is_file() else None
    return Study(folder=folder, data=data, figures={f: folder / f for f in figures if (folder / f).is_file()},
                 inputs=inputs if isinstance(inputs, dict) else None)


def read_robustness(folder: Path) -> Study:
    study = _read_study(folder, ROBUSTNESS_NAME, (ROBUSTNESS_FIGURE,), "biped robustness")
    if not isinstance(study.data.get("nominal"), dict):
        raise BipedError(f"{folder / ROBUSTNESS_NAME} is not a result biped robustness wrote (it lacks 'nominal')")
    return study


def read_analysis(folder: Path) -> Study:
    return _read_study(folder, ANALYSIS_NAME, ANALYSIS_FIGURES, "biped analyze")


# --- a folder -------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class RunFolder:
    """Everything a report shows of one folder; a kind the folder does not hold is None."""

    folder: Path
    learn: LearnRun | None = None
    sweep: Sweep | None = None
    compare: Compare | None = None
    robustness: Study | None = None
    analysis: Study | None = None

    @property
    def kinds(self) -> list[str]:
        return [kind for kind in MARKERS if getattr(self, kind) is not None]


def folder_kinds(folder: Path) -> list[str]:
    """The kinds of run a folder holds, by their marker files (:data:`MARKERS`)."""
    return [kind for kind, (name, _) in MARKERS.items() if (folder / name).is_file()]


def read_folder(folder: str | Path, *, top: int = TOP_DEFAULT) -> RunFolder:
    """Reads every kind of run a folder holds.

    Args:
      folder: a folder written by ``biped learn``, ``sweep``, ``compare``,
        ``robustness`` or ``analyze`` (``--out``).
      top: how many of a learn run's best evaluations to keep (>= 1).

    Raises:
      BipedError: if the folder does not exist, holds none of those runs
        (a learn run's ``best.json`` without its journal included), or a file is corrupt.
    """
    folder = check_path(folder, "the report's folder")
    if isinstance(top, bool) or not isinstance(top, int) or top < 1:
        raise BipedError(f"top must be an integer >= 1, got {top!r}")
    if not folder.is_dir():
        what = "is a file" if folder.exists() else "does not exist"
        raise BipedError(f"{folder} {what}; give the folder a biped command wrote with --out")
    kinds = folder_kinds(folder)
    if not kinds:
        if (folder / BEST_NAME).is_file() or (folder / CONFIG_NAME).is_file():
            raise BipedError(f"{folder} holds a learning run without its {JOURNAL_NAME}; restore the journal to report it")
        known = ", ".join(f"{name} ({command})" for name, command in MARKERS.values())
        raise BipedError(f"{folder} holds no biped run: none of {known}; give a folder one of them wrote with --out")
    readers = {"learn": lambda: read_learn(folder, top=top), "sweep": lambda: read_sweep(folder),
               "compare": lambda: read_compare(folder), "robustness": lambda: read_robustness(folder),
               "analysis": lambda: read_analysis(folder)}  # fmt: skip
    return RunFolder(folder=folder, **{kind: readers[kind]() for kind in kinds})

