"""Values as a report shows them: numbers formatted, anything else as text, tables sortable by any column.

Every value here comes from a run folder and may be anything a file can
hold (a string where a number belongs, a ``<script>``): it is formatted as
text and escaped by the template (Jinja2 autoescape), never trusted as HTML.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Iterable, Sequence

MISSING = "–"  # what an absent or undefined value reads as


def finite(value: Any) -> float | None:
    """``value`` as a finite float, or None (a string, None, a bool, NaN, infinity)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    value = float(value)
    return value if math.isfinite(value) else None


def number(text: str) -> Any:
    """A CSV cell as the value it stands for: int, float, bool, None (empty) or the text itself."""
    if text == "":
        return None
    if text in ("True", "False"):
        return text == "True"
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def fmt(value: Any, digits: int = 3, unit: str = "") -> str:
    """A value as text: ints as they are, floats to ``digits`` decimals, bools yes/no, None as a dash.

    Args:
      value: anything read from a run folder.
      digits: decimals of a float.
      unit: appended after a space to a number (``"m"``, ``"s"``).
    """
    if value is None:
        return MISSING
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return f"{value}{' ' + unit if unit else ''}"
    if isinstance(value, float):
        if not math.isfinite(value):
            return str(value)
        return f"{value:.{digits}f}{' ' + unit if unit else ''}"
    if isinstance(value, (list, tuple)):
        return "[" + " ".join(f"{v:g}" if finite(v) is not None else fmt(v, digits) for v in value) + "]"
    return str(value)


def short(value: Any, unit: str = "") -> str:
    """A number in its shortest form (``%g``: 1, 0.5, 9.4722), anything else as :func:`fmt` writes it."""
    v = finite(value)
    if v is None:
        return fmt(value)
    return f"{v:g}{' ' + unit if unit else ''}"


def percent(value: Any) -> str:
    """A fraction (0..1) as a whole percent."""
    v = finite(value)
    return MISSING if v is None else f"{100 * v:.0f} %"


def weights_label(value: Any) -> str:
    """A weight vector as the paper writes it, ``[3 2 1 1]``, from a list or a CSV cell ``"3 2 1 1"``."""
    if isinstance(value, str):
        value = [number(part) for part in value.split()] or value
    return fmt(value)


def sort_key(value: Any) -> str:
    """What a sortable column sorts a value by: the number itself (repr), else the text."""
    v = finite(value)
    if v is not None:
        return repr(v)
    if isinstance(value, bool) or value is None:
        return "" if value is None else str(int(value))
    return str(value)


@dataclasses.dataclass(frozen=True)
class Cell:
    """One table cell.

    Attributes:
      text: what it shows.
      sort: what its column sorts it by (a number's repr, or text; empty sorts last).
      href: a relative link, or None.
      tag: a CSS class for a verdict or a number ("walks", "falls", "num"...).
    """

    text: str
    sort: str = ""
    href: str | None = None
    tag: str = ""


def cell(value: Any, digits: int | None = 3, *, href: str | None = None, tag: str | None = None) -> Cell:
    """A cell of ``value``: formatted text (``digits`` decimals, None: :func:`short`), sorted by the value,
    right-aligned if it is a number."""
    if tag is None:
        tag = "num" if finite(value) is not None else verdict_tag(value)
    text = short(value) if digits is None else fmt(value, digits)
    return Cell(text=text, sort=sort_key(value), href=href, tag=tag)


def significant(value: Any, digits: int = 4) -> Cell:
    """A cell of a number to ``digits`` significant digits (``15.68``, ``0.4106``), sorted by its full value."""
    v = finite(value)
    if v is None:
        return cell(value)
    return Cell(text=f"{v:.{digits}g}", sort=sort_key(value), tag="num")


def verdict_tag(value: Any) -> str:
    """The CSS class of a verdict ("walks", "stands", "falls"), or "" for anything else."""
    return value if value in ("walks", "stands", "falls") else ""


@dataclasses.dataclass(frozen=True)
class Table:
    """A table of cells; ``sortable`` ones sort by any column when its header is clicked; ``compact`` ones
    (many numeric columns) are set tighter so that they fit a 1280 px window."""

    columns: list[str]
    rows: list[list[Cell]]
    sortable: bool = True
    caption: str = ""
    id: str = ""
    compact: bool = False


def table(columns: Sequence[str], rows: Iterable[Sequence[Cell]], **kwargs: Any) -> Table:
    """A :class:`Table`; every row must have one cell per column."""
    rows = [list(r) for r in rows]
    bad = [k for k, r in enumerate(rows) if len(r) != len(columns)]
    if bad:
        raise ValueError(f"row {bad[0]} has {len(rows[bad[0]])} cells for {len(columns)} columns")
    return Table(columns=list(columns), rows=rows, **kwargs)
