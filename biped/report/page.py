"""``biped report DIR``: one self-contained HTML page of a run folder.

The page answers what a user asks first, in that order: did it walk (the
verdict and the walk in one sentence), the summary and criteria, the
learning curve, the walk before and after (filmstrips and animations), the
best evaluations of the journal (a table sortable by any column, with each
one's gains and verdict) and the settings that made it; for a sweep or a
comparison its table, figure and a link to each run's own page; for a
robustness study the survival map and the largest pushes and ranges; for a
limit-cycle analysis its numbers and figures.

Self-contained: the figures the commands already drew (PNG, GIF) are
embedded as base64 ``data:`` URIs, the style and the few lines of sorting
script are inline, nothing is fetched, so the file opens from disk offline.
Safe: every string read from the folder is escaped (Jinja2 autoescape), and
a Content-Security-Policy lets only the page's own script run.
"""

from __future__ import annotations

import base64
import dataclasses
import hashlib
import math
import os
from pathlib import Path
from typing import Any, Mapping
from urllib.parse import quote

import jinja2
from markupsafe import Markup

from biped.criteria import CRITERIA, PAPER_WEIGHT_KEYS, Criterion
from biped.errors import BipedError
from biped.sim.axes import AXES
from biped.report import read
from biped.report.cells import (MISSING, Cell, Table, cell, finite, fmt, number, percent, short, significant, sort_key,
                                table, verdict_tag, weights_label)

REPORT_NAME = "report.html"
_MIME = {".png": "image/png", ".gif": "image/gif"}
_SORT_SCRIPT = "sort.js"


# --- pieces -------------------------------------------------------------------------------


def data_uri(path: Path) -> str:
    """An image file as a ``data:`` URI (base64), so the page needs no other file."""
    payload = base64.b64encode(read.read_image(path)).decode("ascii")  # bounded, never through a link out of the folder
    return f"data:{_MIME.get(path.suffix.lower(), 'application/octet-stream')};base64,{payload}"


def _figure(path: Path | None, caption: str, *, alt: str = "") -> dict[str, str] | None:
    """A figure for the page: the image embedded, and a link to the full-size file beside the page."""
    if path is None:
        return None
    return {"src": data_uri(path), "caption": caption, "alt": alt or caption, "name": path.name, "href": quote(path.name)}


def _link(target: Path, base: Path) -> str:
    """A relative, percent-encoded link from the folder ``base`` to ``target``/report.html."""
    relative = Path(os.path.relpath(target, base)) / REPORT_NAME
    return "/".join(quote(part) for part in relative.parts)


def describe_walk(summary: Mapping[str, Any], verdict: str) -> str:
    """What a walk did, in one sentence fragment ("walks the whole 5.5 s: 6 steps, 1.90 m")."""
    steps, distance = fmt(summary.get("steps")), fmt(summary.get("distance_m"), 2, "m")
    duration = finite(summary.get("duration_s"))
    whole = f"the whole {duration:g} s" if duration is not None else "the whole episode"
    if verdict == "falls":
        reason = summary.get("fall_reason")
        return (f"falls at {fmt(summary.get('balance_time_s'), 2, 's')}" + (f" ({reason})" if reason else "")
                + f" after {steps} steps and {distance}")  # fmt: skip
    if verdict == "walks":
        return f"walks {whole}: {steps} steps, {distance}"
    return f"stays up {whole} but hardly walks: {steps} steps, {distance}"


# --- a learn run ----------------------------------------------------------------------------

_SUMMARY_ROWS = (
    ("steps", "steps", None), ("distance_m", "distance", "m"), ("balance_time_s", "balance time T_b", "s"),
    ("duration_s", "episode", "s"), ("energy_J", "energy (eq. 9)", "J"), ("cost_of_transport", "cost of transport", None),
    ("mean_speed_mps", "mean speed", "m/s"),
)  # fmt: skip
_FRACTION_ROWS = (("foot_flat_fraction", "support foot flat (of stance)"), ("saturated_fraction", "torque clipped (of the time)"))


def _summary_value(summary: Mapping[str, Any], key: str, unit: str | None) -> str:
    if key not in summary:
        return MISSING
    return fmt(summary[key], 3, unit or "")


def _result_text(summary: Mapping[str, Any]) -> str:
    fell = summary.get("fell")
    if fell is True:
        reason = summary.get("fall_reason")
        return f"fell at {fmt(summary.get('balance_time_s'), 3, 's')}" + (f" ({reason})" if reason else "")
    return "no fall" if fell is False else fmt(fell)


def _walks_table(walks: list[tuple[str, Mapping[str, Any], str]]) -> Table:
    """The summary of each walk (start, best) side by side."""
    rows = [[Cell("verdict")] + [Cell(v, tag=verdict_tag(v)) for _, _, v in walks],
            [Cell("result")] + [Cell(_result_text(s)) for _, s, _ in walks]]  # fmt: skip
    for key, label, unit in _SUMMARY_ROWS:
        if any(key in s for _, s, _ in walks):
            rows.append([Cell(label)] + [Cell(_summary_value(s, key, unit), tag="num") for _, s, _ in walks])
    for key, label in _FRACTION_ROWS:
        if any(key in s for _, s, _ in walks):
            rows.append([Cell(label)] + [Cell(percent(s.get(key)), tag="num") for _, s, _ in walks])
    if any("joints_out_of_range" in s for _, s, _ in walks):
        rows.append([Cell("joints out of range")] + [Cell(_joints(s.get("joints_out_of_range"))) for _, s, _ in walks])
    return table([""] + [name for name, _, _ in walks], rows, sortable=False)


def _joints(value: Any) -> str:
    if isinstance(value, list):
        return ", ".join(str(v) for v in value) if value else "none"
    return fmt(value)


def _criteria_table(walks: list[tuple[str, Mapping[str, Any]]], weight_of: Mapping[str, Any], shown: list[str],
                    combined: Mapping[str, str]) -> Table:  # fmt: skip
    """One line per criterion: what it measures, its equation, its weight, how the episodes were combined, its values."""
    info = {c.name: c for c in criteria()}
    rows = []
    for c in shown:
        what = (f"{info[c].label}: {info[c].doc}", info[c].equation) if c in info else ("total fitness, the weighted sum", "eq. (6)")
        rows.append([Cell(c), Cell(what[0], tag="wrap"), Cell(what[1]), Cell(short(weight_of[c]) if c in weight_of else MISSING, tag="num"),
                     Cell(combined.get(c, MISSING), tag="wrap")] + [cell(f.get(c)) for _, f in walks])  # fmt: skip
    return table(["criterion", "what it measures", "from", "weight", "per evaluation"] + [name for name, _ in walks], rows,
                 sortable=False, id="criteria")  # fmt: skip


def _gains_table(start: Mapping[str, Any] | None, best: Mapping[str, Any]) -> Table:
    names = list(best) + [n for n in (start or {}) if n not in best]
    rows = []
    for name in names:
        b, s = best.get(name), (start or {}).get(name)
        fb, fs = finite(b), finite(s)
        if fb is None or fs is None or fs == 0:
            change = MISSING
        else:
            change = "0 %" if fb == fs else f"{100 * (fb - fs) / abs(fs):+.1f} %"
        rows.append([Cell(str(name)), cell(s, None), cell(b, None), Cell(change, tag="num")])
    return table(["gain", "start", "best", "change"], rows, sortable=False)


def _table(config: Mapping[str, Any], name: str) -> Mapping[str, Any]:
    value = config.get(name)
    return value if isinstance(value, dict) else {}


def criteria() -> list[Criterion]:
    """Every criterion the page can show, in F_t's order: :data:`biped.criteria.CRITERIA`, the one place they are declared
    (each with its name, label, equation, one-line doc and how its weight is read)."""
    return list(CRITERIA.values())


def _weights(run: read.LearnRun) -> dict[str, Any]:
    """The weight of each criterion in F_t: W from [learn] (or best.json), the others' from their [fitness] field."""
    w = _table(run.config, "learn").get("weights", (run.best or {}).get("weights"))
    w = list(w) if isinstance(w, list) and len(w) == 4 else [None] * 4
    fitness = _table(run.config, "fitness")
    return {c.name: w[PAPER_WEIGHT_KEYS.index(c.weight)] if c.paper else fitness.get(c.weight) for c in criteria()}


def _shown_criteria(run: read.LearnRun) -> list[str]:
    """The paper's four criteria and F_t, with the others only where the run weighs them."""
    weights = _weights(run)
    return [c.name for c in criteria() if c.paper or (finite(weights[c.name]) and weights[c.name])] + ["F_t"]


_RULES = {"mean": "mean", "min": "worst", "cvar": "CVaR"}


def combination(run: read.LearnRun, summary: Mapping[str, Any] | None) -> dict[str, str]:
    """How each criterion of an evaluation was combined over its episodes ("mean over 20 episodes").

    Args:
      run: the run (its [perturbations] table says the rule and what it combines).
      summary: a walk summary of the run; its ``episodes`` list, if any, counts the episodes.

    Returns:
      ``{criterion: how}`` for every criterion and F_t.
    """
    episodes = summary.get("episodes") if isinstance(summary, Mapping) else None
    n = len(episodes) if isinstance(episodes, list) else 1
    names = [c.name for c in criteria()]
    if n <= 1:
        return {name: "the nominal walk (one episode)" for name in names} | {"F_t": "eq. (6) of the criteria"}
    perturbations = _table(run.config, "perturbations")
    rule, alpha = perturbations.get("combine", "mean"), finite(perturbations.get("cvar_alpha"))
    if rule == "min":
        how = f"the worst of {n} episodes (by F_t)"
    elif rule == "cvar" and alpha is not None:
        worst = max(1, math.ceil(alpha * n - 1e-9))
        how = f"mean of the worst {worst} of {n} episodes by F_t (CVaR, α = {alpha:g})"
    else:
        how = f"mean over {n} episodes"
    if perturbations.get("combined") == "balance":
        return {name: how if name == "F_b" else "the nominal walk's" for name in names} | {"F_t": "eq. (6) of these"}
    return {name: how for name in names} | {"F_t": "eq. (6) of these"}


def _tie_key(e: read.Evaluation) -> tuple:
    """What two evaluations share when they tie: every criterion and the walk's numbers (their gains differ)."""
    summary = e.summary
    return (tuple(sorted((k, repr(v)) for k, v in e.fitness.items())),
            tuple(repr(summary.get(k)) for k in ("steps", "distance_m", "balance_time_s", "fell")))  # fmt: skip


def _ties(top: list[read.Evaluation]) -> list[tuple[int, list[read.Evaluation]]]:
    """The best evaluations grouped into runs of ties (consecutive in rank order), each with its first rank."""
    groups: list[tuple[int, list[read.Evaluation]]] = []
    for rank, e in enumerate(top, start=1):
        if groups and _tie_key(groups[-1][1][0]) == _tie_key(e):
            groups[-1][1].append(e)
        else:
            groups.append((rank, [e]))
    return groups


def journal_table(run: read.LearnRun) -> Table:
    """The journal's best evaluations: rank, criteria, the walk and its verdict; ties shown once; sortable."""
    criteria = _shown_criteria(run)
    columns = ["rank", "eval", "ties", "F_t"] + [c for c in criteria if c != "F_t"] + ["verdict", "steps", "distance (m)", "T_b (s)"]
    rows = []
    for rank, group in _ties(run.top):
        e, n = group[0], len(group)
        ranks = Cell(str(rank) if n == 1 else f"{rank}–{rank + n - 1}", sort=sort_key(rank), tag="num")
        ties = Cell("" if n == 1 else f"{n} tie", sort=sort_key(n), tag="num")
        rows.append([ranks, cell(e.seq), ties, cell(e.fitness["F_t"])] + [cell(e.fitness.get(c)) for c in criteria if c != "F_t"]
                    + [cell(e.verdict), cell(e.summary.get("steps")), cell(e.summary.get("distance_m")),
                       cell(e.summary.get("balance_time_s"))])  # fmt: skip
    tied = sum(len(g) for _, g in _ties(run.top) if len(g) > 1)
    note = (f" Evaluations with the same criteria and walk are one row ({tied} of them tie): 'eval' is the first of them, "
            "the gains table below lists each." if tied else "")  # fmt: skip
    return table(columns, rows, id="journal",
                 caption=f"The {len(run.top)} best of {run.evaluations} evaluations by F_t (click a column to sort).{note}")


def journal_gains_table(run: read.LearnRun) -> Table:
    """The gains of the journal's best evaluations (every one, ties included), Table II order; sortable."""
    names: list[str] = []
    for e in run.top:
        names += [n for n in e.gains if n not in names]
    rows = [[cell(rank), cell(e.seq), cell(e.fitness["F_t"])] + [significant(e.gains.get(n)) for n in names]
            for rank, e in enumerate(run.top, start=1)]  # fmt: skip
    return table(["rank", "eval", "F_t"] + [str(n) for n in names], rows, id="journal-gains", compact=True,
                 caption="The gains of the same evaluations, one row each, to 4 significant digits (sorted by the full value).")


def _settings(run: read.LearnRun) -> list[tuple[str, str]]:
    learn, episode = _table(run.config, "learn"), _table(run.config, "episode")
    best = run.best or {}
    items = [
        ("optimizer", fmt(learn.get("optimizer", best.get("optimizer")))),
        ("start", fmt(learn.get("start"))),
        ("weights W", weights_label(learn.get("weights", best.get("weights")))),
        ("budget", f"{fmt(learn.get('max_evals'))} evaluations"),
        ("seed", fmt(learn.get("seed"))),
        ("episode", fmt(episode.get("duration"), 3, "s")),
    ]
    if "executor" in learn:
        items.append(("executor", fmt(learn.get("executor")) + (f", {fmt(learn['workers'])} workers" if learn.get("workers") else "")))
    return items


@dataclasses.dataclass(frozen=True)
class _Walk:
    """One walk the page compares: the start's or the best gains'."""

    name: str
    summary: Mapping[str, Any]
    verdict: str
    fitness: Mapping[str, Any]
    gains: Mapping[str, Any]

    @classmethod
    def of(cls, name: str, record: Mapping[str, Any] | read.Evaluation) -> "_Walk":
        if isinstance(record, read.Evaluation):
            return cls(name, record.summary, record.verdict, record.fitness, record.gains)
        fitness, gains = record.get("fitness"), record.get("gains")
        return cls(name, record["summary"], str(record.get("verdict")), fitness if isinstance(fitness, dict) else {},
                   gains if isinstance(gains, dict) else {})  # fmt: skip


def _walks(run: read.LearnRun) -> tuple[_Walk | None, _Walk | None]:
    """(start, best): from best.json when the run finished, else from the journal (its first and its best row)."""
    best = run.best
    if best is not None:
        after = _Walk.of("best", best)
    else:
        after = _Walk.of("best so far", run.top[0]) if run.top else None
    start = best.get("start") if best is not None else None
    if isinstance(start, dict) and isinstance(start.get("summary"), dict):
        before = _Walk.of("start", start)
    else:
        before = _Walk.of("start", run.start) if run.start is not None else None
    return before, after


LONG_WALK = 60.0  # s: the verdict also asks whether the best gains walk this long (a minute, as the README's gaits)


def long_walk(run: read.LearnRun, walk: _Walk) -> dict[str, Any]:
    """The best gains walked ``LONG_WALK`` s on the run's robot and episode: did they keep walking?

    The run's settings (``config.toml``, else the journal's) with the best's
    learned controller constants (best.json's ``[controller]``) over them, as
    ``biped walk --gains best.json`` walks it.  About 0.3 s of computing.

    Returns:
      ``{"walks": bool, "text": str}``; ``text`` says why not where it could not be simulated.
    """
    from biped.control.gains import NAMES, Gains
    from biped.experiments.config import sim_config_from_mapping
    from biped.sim.gait import verdict
    from biped.sim.simulate import simulate

    tables = {k: dict(v) for k, v in run.config.items() if isinstance(v, dict) and k in ("robot", "controller", "initial", "episode")}
    learned = (run.best or {}).get("controller")
    if not isinstance(learned, dict):  # a journal row: the learned constants, if any, beside the 13 gains
        learned = {k: v for k, v in walk.gains.items() if k not in NAMES}
    tables["controller"] = {**tables.get("controller", {}), **learned}
    try:
        sim = sim_config_from_mapping(tables, source=f"{run.folder}'s settings")
        gains = Gains.from_mapping({k: v for k, v in walk.gains.items() if k in NAMES}, source=f"the gains of {run.folder}")
        summary = simulate(gains, **{**sim.simulate_kwargs(), "duration": LONG_WALK, "record": "fitness"}).summary
    except BipedError as exc:
        return {"walks": False, "text": f"they could not be walked ({exc})"}
    outcome = verdict(summary)
    if outcome == "walks":
        return {"walks": True, "text": f"they walk the whole {LONG_WALK:g} s: {fmt(summary.get('steps'))} steps, "
                                       f"{fmt(summary.get('distance_m'), 1, 'm')} at {fmt(summary.get('mean_speed_mps'), 2, 'm/s')}"}
    if outcome == "falls":
        reason = summary.get("fall_reason")
        return {"walks": False, "text": f"they fall at {fmt(summary.get('balance_time_s'), 2, 's')}" + (f" ({reason})" if reason else "")
                                        + f" after {fmt(summary.get('steps'))} steps"}  # fmt: skip
    return {"walks": False, "text": f"they stay up but hardly walk ({fmt(summary.get('steps'))} steps)"}


def _context(run: read.LearnRun) -> list[tuple[str, str]]:
    """When, with what and at what cost the run was learned (``run.json``; older runs lack it)."""
    record = run.context or {}
    simulated, replayed = finite(record.get("evaluations_simulated")), finite(record.get("evaluations_replayed"))
    items = [("finished", fmt(record.get("finished_utc")) if record.get("finished_utc") else MISSING),
             ("biped version", fmt(record.get("biped_version")) if record.get("biped_version") else MISSING)]  # fmt: skip
    wall = finite(record.get("wall_s"))
    items.append(("wall time", MISSING if wall is None else f"{wall:.1f} s" + (" (the last session)" if replayed else "")))
    if simulated is not None and replayed is not None:
        items.append(("evaluations", f"{run.evaluations} in the journal: {simulated:.0f} simulated, {replayed:.0f} replayed "
                                     "from the journal"))  # fmt: skip
    else:
        items.append(("evaluations", f"{run.evaluations} in the journal"))
    seconds = finite(record.get("simulated_s"))
    items.append(("simulated time", MISSING if seconds is None else f"{seconds:.0f} s of robot time, every episode until it ended"))
    items.append(("compute time", f"{run.sim_s:.1f} s, summed over the evaluations (more than the wall time with workers)"))
    return items


def learn_section(run: read.LearnRun) -> dict[str, Any]:
    """Everything the page shows of a learn run."""
    best = run.best or {}
    learn = _table(run.config, "learn")
    before, after = _walks(run)
    walks = [w for w in (before, after) if w is not None]
    section: dict[str, Any] = {
        "finished": run.best is not None,
        "evaluations": fmt(best.get("evaluations", run.evaluations)),
        "journaled": run.evaluations,
        "context": _context(run),
        "stop": fmt(best["optimizer_message"]) if best.get("optimizer_message") else "",
        "settings": _settings(run),
        "config_text": run.config_text,
        "autostart": _autostart(run.autostart),
        "start_name": fmt(learn["start"]) if "start" in learn else "",
    }
    if after is not None:
        combined = combination(run, after.summary)
        long = long_walk(run, after)
        shown = after.verdict if after.verdict != "walks" or long["walks"] else "stands"
        section.update(
            verdict=after.verdict, walked=after.verdict == "walks", headline=describe_walk(after.summary, after.verdict),
            long=long, long_s=f"{LONG_WALK:g}", shown_verdict=shown,
            word="Walks" if shown == "walks" else ("Walks, then falls" if after.verdict == "walks" else after.verdict.capitalize()),
            F_t=fmt(after.fitness.get("F_t")), steps=fmt(after.summary.get("steps")),
            walks=_walks_table([(w.name, w.summary, w.verdict) for w in walks]),
            criteria=_criteria_table([(w.name, w.fitness) for w in walks], _weights(run), _shown_criteria(run), combined),
            gains=_gains_table(before.gains if before else None, after.gains),
        )  # fmt: skip
    if before is not None:
        section["start_line"] = f"{describe_walk(before.summary, before.verdict)}, F_t = {fmt(before.fitness.get('F_t'))}"
    figures = run.figures
    section["curve"] = _figure(figures.get("learning_curve.png"), "Learning curve: F_t of every evaluation, the best so far and "
                                                                  "its criteria")  # fmt: skip
    section["after_filmstrip"] = _figure(figures.get("after_filmstrip.png"), "After, the best gains: filmstrip")
    section["thumbnails"] = [f for f in (_figure(figures.get("before_filmstrip.png"), "Before, the start: filmstrip"),
                                         _figure(figures.get("before.gif"), "Before: animation"),
                                         _figure(figures.get("after.gif"), "After: animation")) if f]  # fmt: skip
    section["journal"] = journal_table(run) if run.top else None
    section["journal_gains"] = journal_gains_table(run) if run.top else None
    return section


def _autostart(report: Mapping[str, Any] | None) -> str:
    if not report:
        return ""
    text = f"searched automatically (--start auto, seed {fmt(report.get('seed'))}): "
    text += "found" if report.get("found") is True else "no sample walked far enough"
    text += f" after {fmt(report.get('evaluations'))} samples; sample {fmt(report.get('index'))} takes"
    return text + f" {fmt(report.get('forward_steps'))} forward steps"


# --- sweeps and comparisons ------------------------------------------------------------------

_CSV_LABELS = {
    "weights": "W", "F_t": "F_t (own W)", "F_t_paper": "F_t at [3 2 1 1]", "distance_m": "distance (m)",
    "balance_time_s": "T_b (s)", "evaluations": "evals", "start_F_t": "start F_t", "cost_of_transport": "cost of transport",
    "evals_to_walk": "evals to first walk", "wall_s": "wall (s)", "sim_s": "simulated (s)", "start_steps": "start steps",
    "start_verdict": "start verdict",
}  # fmt: skip


def csv_table(data: read.CsvTable, runs: Mapping[int, Path], base: Path, *, skip: tuple[str, ...] = (), caption: str = "",
              labels: Mapping[str, str] | None = None, id: str = "") -> Table:
    """A CSV table as a sortable table, each row linked to its run's page when it has one."""
    labels = {**_CSV_LABELS, **(labels or {})}
    columns = [c for c in data.header if c not in skip]
    rows = []
    for k, row in enumerate(data.rows):
        cells = [Cell(weights_label(row[c]), sort=row[c]) if c == "weights" else cell(number(row[c])) for c in columns]
        sub = runs.get(k)
        cells.append(Cell("report", href=_link(sub, base)) if sub is not None else Cell(MISSING))
        rows.append(cells)
    return table([labels.get(c, c) for c in columns] + ["run"], rows, caption=caption, id=id)


def sweep_section(sweep: read.Sweep) -> dict[str, Any]:
    captions = {"sweep.png": "Criteria of the best result per weight vector",
                "fig4.png": "Fig. 4: which criterion first", "fig5.png": "Fig. 5: which criterion second"}  # fmt: skip
    return {
        "table": csv_table(sweep.table, sweep.runs, sweep.folder, skip=("folder",), id="sweep",
                           caption="One learning run per weight vector W; F_t (own W) is not comparable across rows, "
                                   "F_t at [3 2 1 1] is."),  # fmt: skip
        "figures": [_figure(path, captions.get(name, name)) for name, path in sweep.figures.items()],
        "runs": len(sweep.runs),
    }


def _stats_cell(stats: Any, digits: int = 2) -> Cell:
    """``mean ± std (min–max)`` of a comparison metric, sorted by the mean."""
    if not isinstance(stats, dict):
        return cell(stats, digits)
    mean = stats.get("mean")
    if stats.get("n") == 1 or stats.get("std") is None:
        return Cell(fmt(mean, digits), sort=cell(mean).sort, tag="num")
    text = f"{fmt(mean, digits)} ± {fmt(stats.get('std'), digits)} ({fmt(stats.get('min'), digits)}–{fmt(stats.get('max'), digits)})"
    return Cell(text, sort=cell(mean).sort, tag="num")


def compare_section(comparison: read.Compare) -> dict[str, Any]:
    rows = []
    for name, row in comparison.table.items():
        runs = row.get("runs")
        runs_text = f"{fmt(runs)} (deterministic)" if row.get("seed_independent") else fmt(runs)
        walks = f"{fmt(row.get('full_walks'))}/{fmt(runs)}"
        reached = row.get("reached_walk")
        to_walk = Cell("never", sort="") if reached == 0 else _stats_cell(row.get("evals_to_walk"), 1)
        rows.append([Cell(str(name)), Cell(runs_text, sort=cell(runs).sort, tag="num"),
                     Cell(walks, sort=cell(row.get("full_walks")).sort, tag="num"),
                     _stats_cell(row.get("F_t")), _stats_cell(row.get("steps"), 1), _stats_cell(row.get("distance_m")),
                     _stats_cell(row.get("cost_of_transport")), to_walk, _stats_cell(row.get("wall_s"), 1)])  # fmt: skip
    summary = table(["optimizer", "runs", "best walks", "best F_t", "steps", "distance (m)", "cost of transport",
                     "evals to first walk", "wall (s)"], rows, id="compare",
                    caption="Mean ± sample std (min–max) over each optimizer's runs; one value for one run.")  # fmt: skip
    runs_table = None
    if comparison.runs_table is not None:
        runs_table = csv_table(comparison.runs_table, comparison.runs, comparison.folder, skip=("folder", "message", "fell"),
                               labels={"F_t": "F_t"}, id="runs",
                               caption="Every run of the comparison (click a column to sort).")  # fmt: skip
    return {
        "table": summary,
        "runs_table": runs_table,
        "figures": [_figure(p, "Best-so-far F_t against evaluations: the mean over runs, the min-max band") for p in comparison.figures.values()],
        "runs": len(comparison.runs),
    }


# --- robustness and limit cycles --------------------------------------------------------------

def _range_label(kind: str) -> tuple[str, str]:
    """A referee axis' label and unit, from the axis registry (biped.sim.axes)."""
    axis = AXES.get(kind)
    return (str(kind), "") if axis is None else (axis.name.replace("_", " "), axis.unit)


def _mfpt_line(meta: Any) -> str:
    """The MFPT's one line (``biped robustness --mfpt``), its note after it; "" when it was not asked for."""
    if not isinstance(meta, dict) or not isinstance(meta.get("summary"), str):
        return ""
    return meta["summary"] + (f" ({meta['note']})" if isinstance(meta.get("note"), str) and meta["note"] else "")


def _sampled_part(data: Any) -> dict[str, Any] | None:
    """``biped robustness --sample``'s survival line and per-factor table; None when it was not run."""
    if not isinstance(data, dict) or finite(data.get("samples")) is None:
        return None
    interval = data.get("interval") if isinstance(data.get("interval"), list) and len(data["interval"]) == 2 else None

    def pct(v):
        return MISSING if finite(v) is None else f"{100 * v:.1f} %"

    line = (f"{fmt(data.get('survived'))} of {fmt(data.get('samples'))} random scenarios survive ({pct(data.get('fraction'))}"
            + (f", 95 % interval {pct(interval[0])} to {pct(interval[1])}" if interval else "") + "), every disturbance "
            f"at once (seed {fmt(data.get('seed'))}).")  # fmt: skip
    rows = []
    factors = data.get("factors") if isinstance(data.get("factors"), dict) else {}
    for name, f in factors.items():
        f = f if isinstance(f, dict) else {}
        halves = [f.get(side) if isinstance(f.get(side), dict) else {} for side in ("lower", "upper")]
        rows.append([Cell(str(name))] + [Cell(f"{fmt(h.get('half'))}: {fmt(h.get('survived'))} of {fmt(h.get('n'))}")
                                         for h in halves] + [cell(f.get("fisher_p"), None)])  # fmt: skip
    return {"line": line, "factors": table(["factor", "lower half survived", "upper half survived", "Fisher p"], rows,
                                           sortable=False, caption="Survival among the samples in each half of a factor's range.")
            if rows else None}  # fmt: skip


def _command(study: read.Study) -> str:
    """The command that made a study's folder, from its inputs.json ("" without one)."""
    command = (study.inputs or {}).get("command")
    return command if isinstance(command, str) else ""


def robustness_section(study: read.Study) -> dict[str, Any]:
    data = study.data
    nominal = data["nominal"]
    duration = short(data.get("duration_s"))
    survived = nominal.get("survived") is True
    pushes = data.get("largest_push_Ns") if isinstance(data.get("largest_push_Ns"), dict) else {}
    times = data.get("push_times_s") if isinstance(data.get("push_times_s"), dict) else {}
    push_rows = []
    for phase, p in pushes.items():
        p = p if isinstance(p, dict) else {}
        label = "overall (every phase)" if phase == "overall" else f"phase {phase}"
        push_rows.append([Cell(label), cell(p.get("forward"), None), cell(p.get("backward"), None),
                          cell(times.get(phase)) if phase in times else Cell(MISSING)])  # fmt: skip
    cases = data.get("cases") if isinstance(data.get("cases"), list) else []
    range_rows = []
    ranges = data.get("ranges") if isinstance(data.get("ranges"), dict) else {}
    for kind, r in ranges.items():
        label, unit = _range_label(str(kind))
        mine = [c for c in cases if isinstance(c, dict) and c.get("kind") == kind]
        every: dict = {}  # a value survives where each of its walks does (floor steps: every phase; rough: every seed)
        for c in mine:
            every[repr(c.get("value"))] = every.get(repr(c.get("value")), True) and c.get("survived") is True
        ok, mine = sum(every.values()), list(every)
        span = (f"{short(r[0])} .. {short(r[1])}" if isinstance(r, list) and len(r) == 2
                else "none (the nominal walk does not survive)")  # fmt: skip
        range_rows.append([Cell(label), Cell(span), Cell(unit), Cell(f"{ok} of {len(mine)}", tag="num")])
    return {
        "survived": survived,
        "headline": (f"The unperturbed walk {'survives' if survived else 'does not survive'} {duration} s: "
                     f"{fmt(nominal.get('steps'))} steps, {fmt(nominal.get('distance_m'), 2, 'm')}."),  # fmt: skip
        "definition": fmt(data.get("survived_definition")) if data.get("survived_definition") else "",
        "pushes": table(["push", "largest forward (N s)", "largest backward (N s)", "at time (s)"], push_rows, sortable=False,
                        caption="The largest push such that every push of that direction up to it is survived.")
        if push_rows else None,
        "ranges": table(["what changes", "range survived", "unit", "grid values survived"], range_rows, sortable=False,
                        caption="The contiguous range around the nominal value that survives.") if range_rows else None,
        "note": fmt(data.get("note")) if data.get("note") else "",
        "command": _command(study),
        "mfpt": _mfpt_line(data.get("metastability")),
        "sampled": _sampled_part(data.get("sampled")),
        "figures": [_figure(p, "Survival map: pushes by impulse and phase of the step, slopes, masses, friction") for p in study.figures.values()],
    }  # fmt: skip


def analysis_section(study: read.Study) -> dict[str, Any]:
    data = study.data
    converged = data.get("converged") is True
    magnitudes = data.get("floquet_magnitudes") if isinstance(data.get("floquet_magnitudes"), list) else []
    interval = data.get("max_floquet_interval")
    rows = [
        ("converged to a limit cycle", "yes, from step " + fmt(data.get("converged_step")) if converged else "no"),
        ("why", fmt(data.get("reason")) if data.get("reason") else MISSING),
        ("stable (every |λ| < 1)", fmt(data.get("stable"))),
        ("max |λ| (Floquet)", fmt(data.get("max_floquet")) + (f" ({fmt(interval[0])}–{fmt(interval[1])})"
                                                                if isinstance(interval, list) and len(interval) == 2 else "")),
        ("|λ| of every multiplier", ", ".join(fmt(m) for m in magnitudes) if magnitudes else MISSING),
        ("steps", fmt(data.get("steps"))),
        ("step length", fmt(data.get("step_length_m"), 3, "m")),
        ("step period", fmt(data.get("step_period_s"), 3, "s")),
        ("speed", fmt(data.get("speed_mps"), 3, "m/s")),
        ("cost of transport", fmt(data.get("cost_of_transport"))),
    ]  # fmt: skip
    captions = {"phase_portraits.png": "Phase portraits of the joints", "convergence.png": "Distance of each section point "
                "to the fixed point", "steps.png": "Step length and period of every step"}  # fmt: skip
    return {
        "converged": converged,
        "command": _command(study),
        "facts": rows,
        "figures": [_figure(path, captions.get(name, name)) for name, path in study.figures.items()],
    }


# --- the page -----------------------------------------------------------------------------------

_KIND_TITLES = {"learn": "learning run", "sweep": "weight sweep", "compare": "optimizer comparison",
                "robustness": "robustness study", "analysis": "limit-cycle analysis"}  # fmt: skip


def _environment() -> jinja2.Environment:
    return jinja2.Environment(
        loader=jinja2.PackageLoader("biped.report", "templates"),
        autoescape=True,  # every template, every value: nothing from a run folder is trusted as HTML
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
    )


def render(run: read.RunFolder) -> str:
    """The report page of a read folder, as HTML text."""
    if not isinstance(run, read.RunFolder):  # a path or None was an AttributeError
        raise BipedError(f"render takes what biped.report.read_folder(folder) returns, got {type(run).__name__} {run!r:.40}; "
                         "for a folder's page call write_report(folder)")
    env = _environment()
    script = env.loader.get_source(env, _SORT_SCRIPT)[0]
    digest = base64.b64encode(hashlib.sha256(script.encode()).digest()).decode("ascii")
    sections = {
        "learn": learn_section(run.learn) if run.learn else None,
        "sweep": sweep_section(run.sweep) if run.sweep else None,
        "compare": compare_section(run.compare) if run.compare else None,
        "robustness": robustness_section(run.robustness) if run.robustness else None,
        "analysis": analysis_section(run.analysis) if run.analysis else None,
    }
    title = run.folder.resolve().name or str(run.folder)
    return env.get_template("report.html").render(
        title=title, folder=str(run.folder), kinds=[(k, _KIND_TITLES[k]) for k in run.kinds], **sections,
        script=Markup(script), script_hash=digest,
    )  # fmt: skip


def write_report(folder: str | Path, *, top: int = read.TOP_DEFAULT, sub_reports: bool = True) -> Path:
    """Writes ``report.html`` into a run folder; the page embeds everything it shows.

    Call it at the end of ``biped learn``, ``sweep``, ``compare`` and
    ``robustness`` (with their ``--out`` folder), or any time later.

    Args:
      folder: a folder written by ``biped learn``, ``sweep``, ``compare``,
        ``robustness`` or ``analyze``.
      top: how many of a learn run's best evaluations the journal table lists.
      sub_reports: for a sweep or a comparison, also write each finished run's
        own ``report.html`` (the page links to them).

    Returns:
      the path of the page written.

    Raises:
      BipedError: if the folder does not exist, holds no run, a file in it is
        corrupt, or the page cannot be written.
    """
    if not isinstance(sub_reports, bool):  # "no" was taken for True
        raise BipedError(f"write_report's sub_reports must be True or False, got {type(sub_reports).__name__} {sub_reports!r:.40}")
    run = read.read_folder(folder, top=top)
    if sub_reports:
        for study in (run.sweep, run.compare):
            for sub in (study.runs.values() if study else ()):
                write_report(sub, top=top, sub_reports=False)
    path = run.folder / REPORT_NAME
    from biped.outputs import write_text  # a temporary file no link can redirect, then a rename

    try:
        write_text(path, render(run))
    except OSError as exc:
        raise BipedError(f"cannot write {path} ({exc.strerror}); make the folder writable") from None
    return path
