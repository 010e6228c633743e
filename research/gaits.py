"""The shipped gaits refereed side by side, and how many verdicts two referee reports disagree on.

Studies that made shipped gain sets live in ``research/``; this one referees
them with the product's own commands and writes what it measured as JSON
(``docs/results/gaits_v1_vs_v2.json`` is its output for the research's gaits
before and after they were re-learned on the product).

``referee NAME...``: for every gain set (a shipped name or a JSON file),
``biped robustness --gains NAME --json`` (the referee's held-out grid; any
flags after ``--`` go to it, e.g. a smaller grid) and ``biped walk --gains
NAME --duration WALK --json`` (default a 60 s walk).  Each gait's entry keeps
the referee's summary (the nominal walk, the largest push survived at every
phase, the survived range of every other axis), the labels of the cases it
did not survive (what ``compare`` reads), and the long walk's speed, cost of
transport, foot flat fraction and joints out of range; with ``--analyze``
also ``biped analyze --gains NAME --json``'s largest Floquet multiplier (the
walking cycle's local stability); with the commands, so every number can be
re-made.  The document is ``{"command", "measured", "cpus", "load_average",
"result": {NAME: entry}}``, the shape of every ``docs/results/*.json`` file
(the docs render its rows).

``table FILE``: a referee document as a markdown table, one row a gait (it
replaces the removed benchmarks/gait_table.py).

``plot FILE OUT.png``: the trade-off plot of a referee document: every gait's
cost of transport against its mean speed over the long walk, the marker's size
and label the largest push it survived at every phase of the step (the
referee's smallest over the phases, forward / backward); a gait whose long
walk fell is drawn hollow (it replaces benchmarks/gait_table.py --plot).

``compare A B``: how many of the referee's verdicts two reports disagree on
(a step size's, a re-learning's or a code change's effect).  A report is a
``biped robustness --json`` output or ``robustness.json`` (``FILE``), or one
gait of a ``referee`` document (``FILE:NAME``).

Usage:
  nice -n 10 python research/gaits.py referee sturdy sturdy-v1 --out runs/gaits.json [--walk 60] [-- --workers 2]
  python research/gaits.py compare runs/gaits.json:sturdy runs/gaits.json:sturdy-v1
  python research/gaits.py table runs/gaits.json
  python research/gaits.py plot runs/gaits.json docs/images/tradeoff.png

Bad input (an unknown gain set, a failing command, an unreadable report) is
one line on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import json
import shlex
import subprocess
import sys
from pathlib import Path
from typing import Any, Sequence

from biped.outputs import command_line, results_document

#: The long walk's summary entries a gait's row keeps.
WALK_FIELDS = ("fell", "fall_reason", "balance_time_s", "steps", "distance_m", "mean_speed_mps", "cost_of_transport",
               "foot_flat_fraction", "joints_out_of_range", "mean_abs_torso_pitch_rad")  # fmt: skip
WALK_DURATION = 60.0  # s, the long walk (the targets' "walks a minute")


class ResearchError(Exception):
    """Bad input or a failing product command: one line for the user."""


def biped_command(*args: str) -> list[str]:
    """The command line of ``biped ARGS`` run by this interpreter (the product's CLI, ``python -m biped``)."""
    return [sys.executable, "-m", "biped", *args]


def run_json(command: Sequence[str]) -> Any:
    """Runs a product command that prints one JSON document and returns it.

    Raises:
      ResearchError: naming the command and its last line on stderr when it fails or prints no JSON.
    """
    proc = subprocess.run(list(command), capture_output=True, text=True)
    shown = shlex.join(["biped", *command[3:]])
    if proc.returncode != 0:
        last = (proc.stderr.strip().splitlines() or ["(no message)"])[-1]
        raise ResearchError(f"{shown} failed (exit {proc.returncode}): {last}")
    try:
        return json.loads(proc.stdout)
    except json.JSONDecodeError:
        raise ResearchError(f"{shown} printed no JSON document") from None


def case_label(case: dict[str, Any]) -> str:
    """A referee case as one label: ``push +2.5 @0.375``, ``slope -3``, ``friction 0.25``."""
    label = f"{case['kind']} {case['value']:+g}"
    return label if case.get("phase") is None else f"{label} @{case['phase']:g}"


def failed_cases(report: dict[str, Any]) -> list[str]:
    """The labels of the cases a ``biped robustness`` report did not survive, in its order."""
    return [case_label(case) for case in report["cases"] if not case["survived"]]


def referee_gait(
    name: str, *, walk: float = WALK_DURATION, robustness_args: Sequence[str] = (), analyze: bool = False
) -> dict[str, Any]:
    """One gait's entry: the referee's summary and failed cases, and the long walk's summary.

    Args:
      name: a shipped gain set or a gains JSON file.
      walk: s, the long walk's duration.
      robustness_args: more ``biped robustness`` flags (a grid, ``--workers``).
      analyze: also ``biped analyze``'s Floquet multipliers (its default 30 s walk).
    """
    robustness_cmd = biped_command("robustness", "--gains", name, "--json", *robustness_args)
    walk_cmd = biped_command("walk", "--gains", name, "--duration", f"{walk:g}", "--json")
    report = run_json(robustness_cmd)
    summary = run_json(walk_cmd)
    entry: dict[str, Any] = {
        "commands": [shlex.join(["biped", *robustness_cmd[3:]]), shlex.join(["biped", *walk_cmd[3:]])],
        "robustness": {
            "nominal": report["nominal"],
            "largest_push_Ns": report["largest_push_Ns"],
            "ranges": report["ranges"],
            "note": report.get("note"),
            "cases": len(report["cases"]),
            "survived": sum(1 for case in report["cases"] if case["survived"]),
            "failed": failed_cases(report),
        },
        "walk": {"duration_s": walk, **{field: summary[field] for field in WALK_FIELDS}},
    }
    if analyze:
        analyze_cmd = biped_command("analyze", "--gains", name, "--json")
        cycle = run_json(analyze_cmd)
        entry["commands"].append(shlex.join(["biped", *analyze_cmd[3:]]))
        entry["cycle"] = {key: cycle[key] for key in ("converged", "reason", "max_floquet", "max_floquet_interval")}
    return entry


def referee(
    names: Sequence[str], *, walk: float = WALK_DURATION, robustness_args: Sequence[str] = (), analyze: bool = False
) -> dict[str, Any]:
    """Every gait's entry (:func:`referee_gait`), by name, in the order given: a referee document's ``result``."""
    if not names:
        raise ResearchError("give at least one gain set to referee, e.g. sturdy sturdy-v1")
    if len(set(names)) != len(names):
        raise ResearchError(f"a gain set is named twice: {' '.join(names)}")
    if not walk > 0:
        raise ResearchError(f"--walk must be > 0 s, got {walk:g}")
    return {name: referee_gait(name, walk=walk, robustness_args=robustness_args, analyze=analyze) for name in names}


def document(result: dict[str, Any], argv: Sequence[str]) -> dict[str, Any]:
    """A referee document: ``result`` with the command that made it (``argv``, without ``--out``), when and where."""
    return results_document(result, command=command_line("research/gaits.py", list(argv), drop="--out"))


def _gaits(document: Any, path: str) -> dict[str, Any]:
    if not isinstance(document, dict) or not isinstance(document.get("result"), dict):
        raise ResearchError(f"{path} is not a referee document (no 'result'); make one with research/gaits.py referee")
    return document["result"]


def _read_gaits(path: str) -> dict[str, Any]:
    """The gaits of the referee document at ``path`` (ResearchError for a missing or malformed one)."""
    try:
        return _gaits(json.loads(Path(path).read_text()), path)
    except FileNotFoundError:
        raise ResearchError(f"no referee document {path}; make one with: research/gaits.py referee NAME... --out {path}") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ResearchError(f"cannot read {path} as JSON ({error}); make one with research/gaits.py referee") from None


def load_verdicts(spec: str) -> tuple[set[str], int]:
    """The failed cases and the number of cases of a report: ``FILE`` (biped robustness JSON) or ``FILE:NAME``.

    Raises:
      ResearchError: for a missing or malformed file or an unknown gait.
    """
    path, _, name = spec.partition(":") if not Path(spec).exists() else (spec, "", "")
    try:
        document = json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise ResearchError(f"no report {path}; give a biped robustness JSON file or FILE:NAME of a referee document") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ResearchError(f"cannot read {path} as JSON ({error}); give a biped robustness or referee JSON file") from None
    if name:
        gaits = _gaits(document, path)
        if name not in gaits:
            raise ResearchError(f"{path} has no gait {name!r}; it has: {', '.join(gaits) or 'none'}")
        entry = gaits[name]["robustness"]
        return set(entry["failed"]), entry["cases"]
    if not isinstance(document, dict) or not isinstance(document.get("cases"), list):
        raise ResearchError(f"{path} is not a biped robustness report (no 'cases'); for a referee document give FILE:NAME")
    return set(failed_cases(document)), len(document["cases"])


def compare(a: str, b: str) -> dict[str, Any]:
    """How many verdicts reports ``a`` and ``b`` disagree on, and which (survived in one, not in the other)."""
    (failed_a, n_a), (failed_b, n_b) = load_verdicts(a), load_verdicts(b)
    differ = sorted(failed_a ^ failed_b)
    return {
        "a": a,
        "b": b,
        "cases": [n_a, n_b],
        "failed": [len(failed_a), len(failed_b)],
        "differ": len(differ),
        "differ_pushes": sum(1 for label in differ if label.startswith("push")),
        "only_a_failed": sorted(failed_a - failed_b),
        "only_b_failed": sorted(failed_b - failed_a),
    }


def _span(ranges: dict[str, Any], axis: str) -> str:
    """An axis's survived range; "falls" where the nominal value itself failed, "-" where the grid had no such axis."""
    if axis not in ranges:
        return "-"
    values = ranges[axis]
    return "falls" if values is None else f"{values[0]:g} .. {values[1]:g}"


def table(path: str) -> str:
    """A referee document (``referee``'s output) as a markdown table, one row a gait.

    Raises:
      ResearchError: for a missing or malformed document.
    """
    gaits = _read_gaits(path)
    head = ["gait", "long walk", "speed (m/s)", "CoT", "push at every phase (N s)", "slopes (deg)", "start speeds (m/s)",
            "masses (%)", "friction", "foot flat", "joints out of range", "max abs Floquet"]  # fmt: skip
    rows = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for name, entry in gaits.items():
        walk, ref = entry["walk"], entry["robustness"]
        every = ref["largest_push_Ns"].get("overall", {})  # the smallest over the phases
        forward, backward = every.get("forward"), every.get("backward")
        push = (f"{'none tried' if forward is None else f'+{forward:g}'} / "
                f"{'none tried' if backward is None else f'{backward:g}'}") if every else "-"  # fmt: skip
        ranges = ref["ranges"]
        cycle = entry.get("cycle")
        floquet = "-" if not cycle or cycle["max_floquet"] is None else f"{cycle['max_floquet']:.2f}"
        cot = walk["cost_of_transport"]
        rows.append("| " + " | ".join([
            f"`{name}`",
            f"falls at {walk['balance_time_s']:.1f} s" if walk["fell"] else f"walks {walk['duration_s']:g} s",
            f"{walk['mean_speed_mps']:.3f}",
            "-" if cot is None else f"{cot:.3f}",
            push,
            _span(ranges, "slope"),
            _span(ranges, "start_speed"),
            _span(ranges, "mass" if "mass" in ranges else "mass_all"),  # the axis registry's name, or the old one
            _span(ranges, "friction"),
            f"{100 * walk['foot_flat_fraction']:.0f} %",
            ", ".join(walk["joints_out_of_range"]) or "none",
            floquet,
        ]) + " |")  # fmt: skip
    return "\n".join(rows) + "\n"


def _push_label(entry: dict[str, Any]) -> tuple[str, float]:
    """A gait's largest push at every phase as a label (``+2.5/-2 N s``) and its size (the smaller magnitude, N s)."""
    every = entry["robustness"]["largest_push_Ns"].get("overall") or {}
    forward, backward = every.get("forward"), every.get("backward")
    label = f"{'-' if forward is None else f'+{forward:g}'}/{'-' if backward is None else f'{backward:g}'} N s"
    return label, min(abs(forward or 0.0), abs(backward or 0.0))


def plot(path: str, out: str) -> list[dict[str, Any]]:
    """Writes the trade-off plot of a referee document to ``out`` and returns its points, one a gait.

    Each point is ``{"name", "speed_mps", "cost_of_transport", "label", "fell"}`` (the long walk's
    mean speed and cost of transport; the label the largest push survived at every phase).

    Raises:
      ResearchError: for a missing or malformed document, or a gait without a cost of transport.
    """
    gaits = _read_gaits(path)
    if not out.endswith(".png"):
        raise ResearchError(f"the plot is a PNG: name it OUT.png, got {out}")
    points = []
    for name, entry in gaits.items():
        walk = entry["walk"]
        if walk.get("cost_of_transport") is None:
            raise ResearchError(f"gait {name!r} of {path} has no cost of transport (its long walk did not move)")
        label, size = _push_label(entry)
        points.append({"name": name, "speed_mps": walk["mean_speed_mps"], "cost_of_transport": walk["cost_of_transport"],
                       "label": label, "size_Ns": size, "fell": bool(walk["fell"])})  # fmt: skip
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 5), dpi=100)
    drawn: list[dict[str, Any]] = []  # one label per spot: gaits within 0.005 m/s and 0.005 share it
    for p in points:
        same = next((q for q in drawn if abs(q["speed_mps"] - p["speed_mps"]) < 0.005
                     and abs(q["cost_of_transport"] - p["cost_of_transport"]) < 0.005 and q["label"] == p["label"]), None)
        if same is not None:
            same["names"].append(p["name"])
        else:
            drawn.append({**p, "names": [p["name"]]})
        area = 40 + 40 * p["size_Ns"] ** 2
        face = "none" if p["fell"] else "tab:blue"
        ax.scatter([p["speed_mps"]], [p["cost_of_transport"]], s=area, facecolors=face, edgecolors="tab:blue", alpha=0.8)
    walk_s = next(iter(gaits.values()))["walk"]["duration_s"]
    ax.set_xlabel(f"mean speed over {walk_s:g} s (m/s)")
    ax.set_ylabel("cost of transport (eq. 9 work / m g d)")
    ax.set_title(f"{Path(path).name}: size and label, the largest push survived at every phase of the step;\n"
                 "hollow: fell in the long walk", fontsize=9)  # fmt: skip
    ax.grid(alpha=0.3)
    ax.margins(x=0.12, y=0.1)  # room for the labels of the outermost points
    ax.autoscale_view()
    fig.tight_layout()  # fixes the axes' size and limits, which the label spots are measured in
    for p, spot, moved in _label_spots(ax, drawn):
        ax.annotate("\n".join([*p["names"], p["label"]]), (p["speed_mps"], p["cost_of_transport"]),
                    xytext=spot, textcoords="axes fraction", ha="left", va="bottom", fontsize=8,
                    arrowprops={"arrowstyle": "-", "color": "0.3", "lw": 0.8, "shrinkA": 0, "shrinkB": 4} if moved else None)  # fmt: skip
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    plt.close(fig)
    return points


def _label_spots(ax, drawn: list[dict[str, Any]]) -> list[tuple[dict[str, Any], tuple[float, float], bool]]:
    """Where each point's label goes (axes fraction, its lower left corner), and whether it left its point.

    Every label starts just above and to the right of its point; labels whose boxes overlap are pushed
    apart vertically, half the overlap each, until none do (at most 500 sweeps), and a label that ended
    more than a quarter line from its start gets a leader line.  Box sizes come from the font's size against
    the axes' size in points, so they hold for the figure as drawn.
    """
    bbox = ax.get_window_extent()
    width_pt, height_pt = bbox.width * 72 / ax.figure.dpi, bbox.height * 72 / ax.figure.dpi
    line, char = 8 * 1.25 / height_pt, 8 * 0.6 / width_pt  # an 8 pt font's line height and mean character width
    to_axes = ax.transData + ax.transAxes.inverted()
    boxes = []
    for p in drawn:
        fx, fy = to_axes.transform((p["speed_mps"], p["cost_of_transport"]))
        lines = [*p["names"], p["label"]]
        w, h = char * max(map(len, lines)), line * len(lines)
        x = min(fx + 0.012, 1.0 - w)  # a label at the right edge goes to the point's left
        boxes.append([x, fy + 0.012, w, h, fy + 0.012])
    for _ in range(500):
        overlaps = 0
        for i in range(len(boxes)):
            for j in range(i + 1, len(boxes)):
                a, b = boxes[i], boxes[j]
                if a[0] >= b[0] + b[2] or b[0] >= a[0] + a[2]:
                    continue
                low, high = (a, b) if a[1] + a[3] / 2 <= b[1] + b[3] / 2 else (b, a)
                overlap = low[1] + low[3] + 0.004 - high[1]
                if overlap > 0:
                    overlaps += 1
                    low[1] -= overlap / 2
                    high[1] += overlap / 2
            box = boxes[i]
            box[1] = min(max(box[1], 0.0), 1.0 - box[3])  # inside the axes
        if not overlaps:
            break
    return [(p, (b[0], b[1]), abs(b[1] - b[4]) > line / 4) for p, b in zip(drawn, boxes)]


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    given = list(argv)
    extra: list[str] = []
    if "--" in argv:
        i = argv.index("--")
        argv, extra = argv[:i], argv[i + 1 :]
    parser = argparse.ArgumentParser(prog="research/gaits.py", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("referee", help="biped robustness and a long walk of each gain set, as one JSON document")
    p.add_argument("names", nargs="+", metavar="NAME", help="shipped gain sets or gains JSON files")
    p.add_argument("--walk", type=float, default=WALK_DURATION, help="s, the long walk (default 60)")
    p.add_argument("--out", help="write the document here (default: print it)")
    p.add_argument("--analyze", action="store_true", help="also biped analyze's largest Floquet multiplier")
    p = sub.add_parser("compare", help="how many verdicts two referee reports disagree on")
    p.add_argument("a", metavar="A", help="FILE (biped robustness JSON) or FILE:NAME (a gait of a referee document)")
    p.add_argument("b", metavar="B")
    p = sub.add_parser("table", help="a referee document as a markdown table")
    p.add_argument("path", metavar="FILE", help="a referee document")
    p = sub.add_parser("plot", help="the trade-off plot of a referee document (CoT against speed, pushes survived)")
    p.add_argument("path", metavar="FILE", help="a referee document")
    p.add_argument("out", metavar="OUT.png", help="the PNG to write")
    args = parser.parse_args(argv)
    try:
        if extra and args.command != "referee":
            raise ResearchError(f"{args.command} takes no flags after --: {' '.join(extra)}")
        if args.command == "referee":
            result = document(referee(args.names, walk=args.walk, robustness_args=extra, analyze=args.analyze), given)
        elif args.command == "table":
            sys.stdout.write(table(args.path))
            return 0
        elif args.command == "plot":
            plot(args.path, args.out)
            print(f"wrote {args.out}", file=sys.stderr)
            return 0
        else:
            result = compare(args.a, args.b)
    except ResearchError as error:
        print(f"research/gaits.py: {error}", file=sys.stderr)
        return 2
    text = json.dumps(result, indent=2) + "\n"
    if args.command == "referee" and args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(text)
        print(f"wrote {args.out}", file=sys.stderr)
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
