"""The documentation's promises that run without Sphinx's full build (CI builds it with -W too).

* Every config dataclass documented by a reference table declares each field's unit and meaning
  (``biped.settings`` metadata), so the table is complete.
* The tutorials' code blocks run, and print what the page says they print.
* Every results table names keys that its JSON file holds, and every results file records the
  command that wrote it.
* The directives' helpers render what they should.
* A benchmark's ``--json-out`` writes the printed result with its provenance.
* Every ``biped COMMAND ... --option`` that the pages, the README or the package's own messages
  show is an option of that command.
"""

from __future__ import annotations

import dataclasses
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
sys.path.insert(0, str(DOCS / "_ext"))

import biped_docs  # noqa: E402

from biped.control.config import ControllerConfig  # noqa: E402
from biped.criteria import FitnessConfig  # noqa: E402
from biped.experiments.config import LearnConfig  # noqa: E402
from biped.robot.spec import RobotSpec  # noqa: E402
from biped.settings import DOC, UNIT, describe  # noqa: E402
from biped.sim.initial import InitialCondition  # noqa: E402

FENCE = re.compile(r"^```(\w+)\n(.*?)^```", re.S | re.M)


@pytest.mark.parametrize("cls", [RobotSpec, ControllerConfig, InitialCondition, FitnessConfig, LearnConfig],
                         ids=lambda c: c.__name__)
def test_every_config_field_declares_its_unit_and_meaning(cls):
    missing = [f.name for f in dataclasses.fields(cls) if UNIT not in f.metadata or not f.metadata.get(DOC)]
    assert not missing, f"{cls.__name__}: declare these with biped.settings.setting(..., unit=, doc=): {missing}"


def test_the_config_reference_covers_every_table():
    page = (DOCS / "reference" / "config.md").read_text()
    for table in ("robot", "controller", "initial", "episode", "perturbations", "fitness", "learn"):
        assert f":table: {table}\n" in page


def test_every_registered_environment_has_a_page_from_its_docstring():
    envs = pytest.importorskip("biped.envs")
    index = (DOCS / "reference" / "envs" / "index.md").read_text()
    for env_id, entry in envs.ENVIRONMENTS.items():
        module = entry.split(":")[0]
        pages = [p for p in (DOCS / "reference" / "envs").glob("*.md") if f"{{docstring}} {module}\n" in p.read_text()]
        assert len(pages) == 1, f"{env_id}: one docs/reference/envs page with ```{{docstring}} {module}"
        assert f"`{env_id}`" in pages[0].read_text() and f"\n{pages[0].stem}\n" in index


def _examples(page: Path) -> list[tuple[str, str | None]]:
    """The page's python blocks, each with the text block right after it (or None)."""
    blocks = FENCE.findall(page.read_text())
    out = []
    for i, (kind, code) in enumerate(blocks):
        if kind == "python":
            follows = blocks[i + 1] if i + 1 < len(blocks) else None
            out.append((code, follows[1] if follows and follows[0] == "text" else None))
    return out


def _runnable(page: Path) -> bool:
    """Tutorials run every python block; a how-to page only those with their output shown."""
    examples = _examples(page)
    return bool(examples) and (page.parent.name == "tutorials" or all(out is not None for _, out in examples))


PAGES = sorted(p for p in (DOCS / "tutorials").glob("*.md")) + sorted(p for p in (DOCS / "howto").glob("*.md"))


@pytest.mark.slow  # one fresh interpreter per page
@pytest.mark.parametrize("page", [p for p in PAGES if _runnable(p)], ids=lambda p: f"{p.parent.name}/{p.name}")
def test_the_pages_code_examples_run_and_print_what_they_say(page):
    examples = _examples(page)
    if any("gymnasium" in code for code, _ in examples):
        pytest.importorskip("gymnasium")
    # One fresh interpreter per page (its blocks share it, in order), so a page that registers
    # something (an optimizer) leaves no trace in this test process.
    separator = "\n#@@biped-docs-block@@\n"
    program = "\n".join(
        [f"{code}\nprint({separator!r}, end='')" for code, _ in examples]
    )
    done = subprocess.run([sys.executable, "-c", program], capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert done.returncode == 0, done.stderr[-3000:]
    printed = done.stdout.split(separator)
    for (code, expected), out in zip(examples, printed):
        if expected is not None:
            assert out == expected, f"{page.name}: the block\n{code}\nprinted\n{out}"


def _results_directives():
    """(page, file, options, column lines) for every results-table directive in the docs."""
    found = []
    for page in sorted(DOCS.rglob("*.md")):
        if "_build" in page.parts:
            continue
        for match in re.finditer(r"^```\{results-table\} (\S+)\n(.*?)^```", page.read_text(), re.S | re.M):
            options, columns = {}, []
            for line in match.group(2).splitlines():
                if line.startswith(":"):
                    key, _, value = line[1:].partition(":")
                    options[key] = value.strip()
                elif line.strip():
                    columns.append(line)
            found.append((page, match.group(1), options, columns))
    return found


def test_every_results_table_reads_keys_its_file_holds():
    directives = _results_directives()
    assert len(directives) >= 8
    checked = 0
    for page, name, options, columns in directives:
        path = DOCS / "results" / name
        if not path.exists():
            assert "command" in options, f"{page.name}: {name} is missing and the table names no :command: that writes it"
            continue
        data = json.loads(path.read_text())
        data = data.get("result", data)
        parsed = [biped_docs.parse_column(line) for line in columns]
        if "rows" in options:
            rows = data if options["rows"] == "." else biped_docs.lookup(data, options["rows"])
            items = dict(rows.items()) if isinstance(rows, dict) else {str(i): r for i, r in enumerate(rows)}  # as the directive
            if "keys" in options:
                items = {k.strip(): items[k.strip()] for k in options["keys"].split(",")}
            for row in items.values():
                for _, key, spec in parsed:
                    if key != "@key":
                        biped_docs.format_value(biped_docs.lookup(row, key), spec)
        else:
            for _, key, spec in parsed:
                biped_docs.format_value(biped_docs.lookup(data, key), spec)
        checked += 1
    assert checked >= 5


def test_every_results_file_records_how_it_was_made():
    files = sorted((DOCS / "results").glob("*.json"))
    assert files
    for path in files:
        record = json.loads(path.read_text())
        assert {"command", "measured", "result"} <= set(record), path.name
        assert record["command"].startswith(("python benchmarks/", "python research/", "biped ", "python examples/"))


def test_helpers_render_values_tables_and_docstrings():
    assert biped_docs.lookup({"a": {"b": [10, 20]}}, "a.b.1") == 20
    assert biped_docs.lookup({"5.5": {"steps": 8}, "5": {}}, "5.5.steps") == 8  # keys with dots
    with pytest.raises(KeyError):
        biped_docs.lookup({"a": {}}, "a.c")
    assert biped_docs.format_value(0.12345, ".2f") == "0.12"
    assert biped_docs.format_value([1, 2], "join") == "1, 2"
    assert biped_docs.format_value([-3, 4.5], "range") == "-3 .. 4.5"
    assert biped_docs.format_value(True, "") == "yes" and biped_docs.format_value(None, "") == "—"
    assert biped_docs.parse_column("ratio = a.b:.2f") == ("ratio", "a.b", ".2f")
    assert biped_docs.markdown_table(["a", "b"], [["x|y", "1\n2"]]) == ["| a | b |", "|---|---|", "| x\\|y | 1 2 |"]
    assert biped_docs.myst_from_docstring("  See :func:`biped.simulate` and ``x``.") == "See {func}`biped.simulate` and ``x``."
    assert biped_docs.display_unit("kg m^2") == "kg\u00a0m\u00b2"
    assert biped_docs.format_default(dataclasses.MISSING) == "(required)"
    assert biped_docs.format_default("load") == '`"load"`' and biped_docs.format_default((1.0, 2.0)) == "`[1.0, 2.0]`"
    rows = {row.name: row for row in describe(RobotSpec)}
    assert rows["knee_damping"].unit == "N m s/rad" and rows["knee_damping"].default == 2.0


def test_docstrings_plain_habits_are_kept_from_rest_markup():
    lines = ["Attributes (N ticks; columns):", "  time: s.", "max |lambda| < 1"]
    biped_docs.normalise_docstring(None, "class", "x", None, {}, lines)
    assert lines == ["N ticks; columns.", "", "Attributes:", "  time: s.", "max \\|lambda\\| < 1"]


def test_json_out_writes_the_printed_result_with_its_command(tmp_path, monkeypatch, capsys):
    monkeypatch.syspath_prepend(str(ROOT / "benchmarks"))
    import _results

    monkeypatch.setattr(sys, "argv", ["benchmarks/rollout.py", "--repeats", "3", "--json-out", str(tmp_path / "r.json")])
    _results.emit({"ratio": 1.25}, tmp_path / "r.json")
    assert json.loads(capsys.readouterr().out) == {"ratio": 1.25}
    record = json.loads((tmp_path / "r.json").read_text())
    assert record["command"] == "python benchmarks/rollout.py --repeats 3"
    assert record["result"] == {"ratio": 1.25} and record["cpus"] >= 1 and len(record["load_average"]) == 3


@pytest.mark.parametrize("page", sorted((DOCS / "tutorials").glob("*.md")), ids=lambda p: p.name)
def test_the_tutorials_config_files_load(page, tmp_path):
    from biped.experiments.config import ExperimentConfig

    for i, (kind, text) in enumerate(FENCE.findall(page.read_text())):
        if kind == "toml":
            path = tmp_path / f"{page.stem}-{i}.toml"
            path.write_text(text)
            config = ExperimentConfig.load(path)
            config.learn_config(source=str(path))  # the [learn] table too


# What a page may show that the parser does not have yet: the how-to that adds it.
_ADDED_BY_THE_PAGE = {("docs/howto/add-axis.md", "robustness", "--ankle-spring-changes")}


def test_every_option_a_page_or_a_message_shows_is_its_commands():
    import argparse

    from biped import cli

    sub = next(a for a in cli.build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    options = {name: {o for a in p._actions for o in a.option_strings} for name, p in sub.choices.items()}
    # A command runs to the end of its code span, its line or its table cell (``\\|`` inside one is a
    # literal bar: ``--gains NAME\\|FILE``).
    command = re.compile(r"biped (" + "|".join(options) + r")\b((?:\\\||[^`\n|])*)")
    sources = [ROOT / "README.md", *DOCS.rglob("*.md"), *(ROOT / "biped").rglob("*.py"),
               *(ROOT / "biped").rglob("*.toml"), *(ROOT / "examples").rglob("*.py")]
    unknown, shown = [], 0
    for path in sources:
        text = path.read_text()
        where = str(path.relative_to(ROOT))
        for match in command.finditer(text):
            for flag in re.findall(r"(?<![\w-])(--[a-z][a-z0-9-]*)", match.group(2)):
                shown += 1
                if flag not in options[match.group(1)] and (where, match.group(1), flag) not in _ADDED_BY_THE_PAGE:
                    line = text.count("\n", 0, match.start()) + 1
                    unknown.append(f"{where}:{line}: biped {match.group(1)} {flag}")
    assert shown > 300, shown  # the scan reads the commands it should
    assert not unknown, "\n".join(unknown)
