"""Sphinx directives that generate biped's reference and results pages from their one source.

``config-table``
    A config dataclass's fields as a table (key, default, unit, meaning), read with
    :func:`biped.settings.describe` from the fields' metadata::

        ```{config-table} biped.robot.spec.RobotSpec
        :table: robot
        :require-docs:
        ```

``results-table``
    A table rendered from a JSON file in ``docs/results/`` (written by a benchmark's
    ``--json-out``), with the command that measured it underneath.  Each body line is
    ``Header = key.path`` or ``Header = key.path:FORMAT`` (a Python format spec, or
    ``join`` for a list, ``range`` for a ``[low, high]`` pair).  With ``:rows: key.path``
    the rows are that list (or mapping: ``@key`` is the row's key) and each line is a
    column; without it, each line is a row of a two-column table::

        ```{results-table} rollout.json
        :headers: quantity, ms per 5.5 s episode
        evaluation = evaluation_ms:.1f
        MuJoCo alone, zero control = zero_control_ms:.1f
        ```

``criteria-table``
    Every criterion of ``biped.criteria.CRITERIA`` (name, label, equation, weight, formula).

``axes-table``
    Every perturbation axis of ``biped.sim.axes.AXES`` (key, flag, unit, meaning, referee values).

``parser-epilog``
    A ``biped`` subcommand's epilog (the registries' listings of ``--help``), preformatted.

``docstring``
    An object's docstring rendered as MyST Markdown (``:func:`x``` roles become
    ``{func}`x```), for pages such as one per Gymnasium environment::

        ```{docstring} biped.envs.torque
        ```

A key that a results file lacks, or a config field without unit and meaning under
``:require-docs:``, is a warning, so ``sphinx-build -W`` fails on a stale page.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import json
import re
from pathlib import Path
from typing import Any

from docutils import nodes
from docutils.parsers.rst import directives
from docutils.statemachine import StringList
from sphinx.util import logging
from sphinx.util.docutils import SphinxDirective

LOGGER = logging.getLogger(__name__)
RESULTS = Path(__file__).resolve().parents[1] / "results"
_ROLE = re.compile(r":(func|class|meth|mod|data|attr|obj|exc|ref|doc|py:\w+):`([^`]+)`")


def import_object(path: str) -> Any:
    """Imports ``a.b.C`` (a module, or an attribute of one)."""
    parts = path.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        for name in parts[cut:]:
            obj = getattr(obj, name)
        return obj
    raise ImportError(f"cannot import {path}")


def myst_from_docstring(text: str) -> str:
    """A docstring (Markdown with reST roles) as MyST: roles rewritten, indentation removed."""
    text = inspect.cleandoc(text)
    return _ROLE.sub(lambda m: f"{{{m.group(1)}}}`{m.group(2)}`", text)


def cell(text: Any) -> str:
    """One Markdown table cell: pipes escaped, newlines folded."""
    return " ".join(str(text).split()).replace("|", "\\|")


def markdown_table(header: list[str], rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(cell(h) for h in header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(cell(c) for c in row) + " |" for row in rows]
    return lines


def format_default(value: Any) -> str:
    if value is dataclasses.MISSING:
        return "(required)"
    if isinstance(value, str):
        return f'`"{value}"`'
    if value is None:
        return "unset"
    if isinstance(value, (tuple, list)):
        return "`[" + ", ".join(format_default(v).strip("`") for v in value) + "]`"
    if isinstance(value, dict):
        return "`{}`" if not value else f"`{json.dumps(value)}`"
    if isinstance(value, bool):
        return f"`{str(value).lower()}`"
    if dataclasses.is_dataclass(value):
        return f"a `{type(value).__name__}`"
    return f"`{value!r}`"


def display_unit(unit: str) -> str:
    """A unit as a table shows it: powers as superscripts, never broken across lines."""
    return unit.replace("^2", "\u00b2").replace("^3", "\u00b3").replace(" ", "\u00a0")


def lookup(data: Any, path: str) -> Any:
    """``data["a"]["b"][0]`` for the path ``a.b.0``; KeyError naming the missing part.

    A mapping's key may hold dots itself (``"5.5"``, a duration): at each level the
    longest run of parts that is a key wins.
    """
    parts = path.split(".")
    while parts:
        if isinstance(data, list):
            data, parts = data[int(parts[0])], parts[1:]
            continue
        for n in range(len(parts), 0, -1):
            key = ".".join(parts[:n])
            if isinstance(data, dict) and key in data:
                data, parts = data[key], parts[n:]
                break
        else:
            raise KeyError(parts[0])
    return data


def format_value(value: Any, spec: str) -> str:
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if spec == "join":
        return ", ".join(str(v) for v in value)
    if spec == "range":
        low, high = value
        return f"{low:g} .. {high:g}"
    if spec:
        return format(value, spec)
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


def parse_column(line: str) -> tuple[str, str, str]:
    """``Header = key.path:fmt`` -> (header, path, fmt)."""
    header, sep, expr = line.rpartition("=")
    if not sep:
        raise ValueError(f"a results-table line needs 'Header = key', got {line!r}")
    path, _, spec = expr.strip().partition(":")
    return header.strip(), path.strip(), spec.strip()


class _MarkdownDirective(SphinxDirective):
    def render(self, lines: list[str]) -> list[nodes.Node]:
        container = nodes.container()
        self.state.nested_parse(StringList(lines, source=self.get_source_info()[0]), self.content_offset, container)
        return container.children

    def warn(self, message: str) -> None:
        LOGGER.warning(message, location=self.get_location())


class ConfigTable(_MarkdownDirective):
    """A config dataclass's fields: key, default, unit, meaning (from ``biped.settings``)."""

    required_arguments = 1
    option_spec = {"table": directives.unchanged, "require-docs": directives.flag, "exclude": directives.unchanged}

    def run(self):
        from biped.settings import describe

        cls = import_object(self.arguments[0])
        exclude = {name.strip() for name in self.options.get("exclude", "").split(",") if name.strip()}
        rows = []
        for row in describe(cls):
            if row.name in exclude:
                continue
            if "require-docs" in self.options and not row.doc:
                self.warn(f"{self.arguments[0]}.{row.name} has no doc: declare it with biped.settings.setting(..., unit=, doc=)")
            rows.append([f"`{row.name}`", format_default(row.default), display_unit(row.unit), row.doc])
        table = self.options.get("table")
        key = f"key in `[{table}]`" if table else "field"
        return self.render(markdown_table([key, "default", "unit", "meaning"], rows))


class CriteriaTable(_MarkdownDirective):
    """Every criterion of :data:`biped.criteria.CRITERIA`: name, what it measures, equation, weight, formula."""

    def run(self):
        from biped.criteria import CRITERIA

        rows = [
            [f"`{c.name}`", c.label, c.equation, f"`{c.weight}`" + (" (W)" if c.paper else " (`[fitness]`)"), c.doc]
            for c in CRITERIA.values()
        ]
        return self.render(markdown_table(["criterion", "measures", "from", "weight", "formula"], rows))


class AxesTable(_MarkdownDirective):
    """Every perturbation axis of :data:`biped.sim.axes.AXES`: key, unit, meaning, the referee's values."""

    def run(self):
        from biped.sim.axes import AXES

        rows = []
        for a in AXES.values():
            referee = ", ".join(f"{v:g}" for v in a.referee) if a.referee else "—"
            keys = f"`{a.key}`, `{a.flag}`" if a.refereed else f"`{a.key}` (training only)"
            rows.append([f"`{a.name}`", keys, display_unit(a.unit), a.doc, referee])
        return self.render(markdown_table(
            ["axis", "`[perturbations]` key, `biped robustness` flag", "unit", "a value means", "the referee's values"], rows
        ))


class ResultsTable(_MarkdownDirective):
    """A table rendered from ``docs/results/FILE.json``, with the command that measured it."""

    required_arguments = 1
    has_content = True
    option_spec = {
        "rows": directives.unchanged,
        "keys": directives.unchanged,
        "headers": directives.unchanged,
        "command": directives.unchanged,
        "no-source": directives.flag,
    }

    def run(self):
        path = RESULTS / self.arguments[0]
        self.env.note_dependency(str(path))
        if not path.exists() and "command" in self.options:  # an expensive study not run for this build
            return self.render([
                f"*Not measured for this build of the documentation: `{self.options['command']}` "
                f"writes `docs/results/{path.name}`, and this table is rendered from it.*"
            ])
        try:
            record = json.loads(path.read_text())
        except (OSError, ValueError) as exc:
            self.warn(f"cannot read results file {path}: {exc}")
            return []
        data = record.get("result", record)
        columns = [parse_column(line) for line in self.content if line.strip()]
        if "rows" in self.options:
            try:
                rows_data = data if self.options["rows"] == "." else lookup(data, self.options["rows"])
            except (KeyError, IndexError, ValueError):
                self.warn(f"{path.name} has no {self.options['rows']!r}")
                return []
            items = list(rows_data.items()) if isinstance(rows_data, dict) else [(str(i), r) for i, r in enumerate(rows_data)]
            if "keys" in self.options:
                wanted = [k.strip() for k in self.options["keys"].split(",") if k.strip()]
                found = dict(items)
                for key in wanted:
                    if key not in found:
                        self.warn(f"{path.name} has no row {key!r}")
                items = [(key, found[key]) for key in wanted if key in found]
            header = [c[0] for c in columns]
            rows = [[self._value(key if p == "@key" else None, row, p, spec, path) for _, p, spec in columns] for key, row in items]
        else:
            header = [h.strip() for h in self.options.get("headers", "quantity, value").split(",")]
            rows = [[label, self._value(None, data, p, spec, path)] for label, p, spec in columns]
        lines = markdown_table(header, rows)
        if "no-source" not in self.options and "command" in record:
            load = record.get("load_average")
            lines += ["", f"*Measured by `{record['command']}` on {record.get('measured', '?')}, "
                      + (f"biped {record['biped_version']}, " if record.get("biped_version") else "")
                      + f"{record.get('cpus', '?')} CPUs"
                      + (f", load average {load[0]:g}" if load else "")
                      + f" (`docs/results/{path.name}`).*"]
        return self.render(lines)

    def _value(self, key, row, path, spec, file):
        if key is not None:
            return key
        try:
            return format_value(lookup(row, path), spec)
        except (KeyError, IndexError, ValueError, TypeError) as exc:
            self.warn(f"{file.name}: no value at {path!r} ({exc})")
            return "?"


class Docstring(_MarkdownDirective):
    """An object's docstring, rendered as MyST Markdown."""

    required_arguments = 1
    option_spec = {"heading-offset": directives.nonnegative_int}

    def run(self):
        obj = import_object(self.arguments[0])
        text = myst_from_docstring(inspect.getdoc(obj) or "")
        offset = self.options.get("heading-offset", 0)
        if offset:
            text = re.sub(r"^(#+) ", lambda m: "#" * (len(m.group(1)) + offset) + " ", text, flags=re.M)
        return self.render(text.splitlines())


_SECTION_NOTE = re.compile(r"^(\s*)(Args|Arguments|Attributes|Returns|Yields|Raises) \((.+)\):\s*$")
_SUBSTITUTION = re.compile(r"(?<![\\`])\|(\w+)\|")


def normalise_docstring(app, what, name, obj, options, lines: list[str]) -> None:
    """Keeps plain-text habits of the docstrings from reading as reST markup.

    ``Attributes (N ticks; ...):`` becomes the note as a sentence and a plain
    ``Attributes:`` section napoleon recognises; ``|lambda|`` (an absolute value)
    is escaped instead of being read as a substitution.
    """
    out = []
    for line in lines:
        match = _SECTION_NOTE.match(line)
        if match:
            indent, section, note = match.groups()
            out += [f"{indent}{note[0].upper()}{note[1:]}.", "", f"{indent}{section}:"]
            continue
        out.append(_SUBSTITUTION.sub(r"\\|\1\\|", line))
    lines[:] = out


def cli_parser():
    """:func:`biped.cli.build_parser` for sphinx-argparse, without the subcommands' epilogs.

    sphinx-argparse reads a subcommand's epilog as reStructuredText whatever its options
    say, and the epilogs are preformatted listings (the registries' choices); the
    ``parser-epilog`` directive shows them as they are instead.
    """
    import argparse

    from biped.cli import build_parser

    parser = build_parser()
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for command in action.choices.values():
                command.epilog = None
    return parser


class ParserEpilog(SphinxDirective):
    """A subcommand's epilog of :func:`biped.cli.build_parser` (its registry listings) as preformatted text."""

    required_arguments = 1

    def run(self):
        import argparse

        from biped.cli import build_parser

        subparsers = [a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction)]
        command = subparsers[0].choices.get(self.arguments[0]) if subparsers else None
        if command is None:
            LOGGER.warning(f"biped has no command {self.arguments[0]!r}", location=self.get_location())
            return []
        text = command.epilog or ""
        return [nodes.literal_block(text, text)] if text else []


def setup(app):
    app.connect("autodoc-process-docstring", normalise_docstring, priority=400)
    app.add_directive("config-table", ConfigTable)
    app.add_directive("results-table", ResultsTable)
    app.add_directive("criteria-table", CriteriaTable)
    app.add_directive("axes-table", AxesTable)
    app.add_directive("parser-epilog", ParserEpilog)
    app.add_directive("docstring", Docstring)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
