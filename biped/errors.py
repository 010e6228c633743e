"""The one exception type that reaches a user.

Every error caused by the user's input (a bad gains file, an unknown config
key, a NaN parameter, a missing file) is raised as :class:`BipedError` with a
one-line message that names the offending value and says how to fix it.  The
command line turns it into that line on stderr and exit code 2, with no
traceback.
"""

from __future__ import annotations

import math
from typing import Any


#: Control characters (C0, DEL, C1) as escapes: a user's text quoted in a message (a TOML table
#: name, a file name) never sends an ESC sequence to the terminal.
_CONTROLS = {c: f"\\x{c:02x}" for c in (*range(0x20), 0x7F, *range(0x80, 0xA0))}


class BipedError(ValueError):
    """A user-facing error whose message is one line: what is wrong, and the fix.

    Whitespace runs become one space; control characters are written as ``\\xNN`` escapes.
    """

    def __init__(self, message: str):
        super().__init__(" ".join(str(message).split()).translate(_CONTROLS))


def in_source(exc: BipedError, source: str) -> BipedError:
    """``exc`` with where its value came from: `` (in SOURCE)`` appended, unless its message names it already.

    What reads a file's table calls this once for every value error of that
    table, so each message names the file (``sampling.slopes must be within
    +-30 degrees, got 90 (in [sampling] of run.toml)``), as an unknown key's does.
    """
    return exc if source in str(exc) else BipedError(f"{exc} (in {source})")


def check_finite_number(value: Any, name: str) -> float:
    """Returns ``value`` as a float, or raises BipedError naming ``name``.

    Args:
      value: anything the user supplied as a number.
      name: how the user knows that value (a gains name, a config key).

    Raises:
      BipedError: if ``value`` is not a real number (bools, strings and None
        included) or is NaN or infinite.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        try:
            import numpy as np  # numpy scalars are numbers too

            if isinstance(value, np.generic) and np.issubdtype(type(value), np.number):
                value = float(value)
            else:
                raise TypeError
        except TypeError:
            raise BipedError(
                f"{name} must be a number, got {value!r} ({type(value).__name__}); "
                "give a plain decimal such as 1.5"
            ) from None
    try:
        value = float(value)
    except OverflowError:  # an int beyond the float range
        raise BipedError(f"{name} must be finite, got an integer beyond the float range (1.8e308); give a finite decimal") from None
    if not math.isfinite(value):
        raise BipedError(f"{name} must be finite, got {value!r}; give a finite decimal")
    return value


def check_texts(settings: Any, table: str) -> None:
    """Refuses an array in a field of the dataclass ``settings`` whose default is a text (a mode such as
    ``"off"``): ``mode not in ("off", ...)`` of an array was NumPy's "truth value of an array is ambiguous"."""
    import dataclasses

    for field in dataclasses.fields(settings):
        value = getattr(settings, field.name)
        if isinstance(field.default, str) and hasattr(value, "shape") and getattr(value, "ndim", 0):
            raise BipedError(f"{table}.{field.name} must be a text such as {field.default!r}, got an array of shape "
                             f"{tuple(value.shape)}")


def dataclass_from_mapping(cls, mapping, *, what: str, source: str):
    """Builds the dataclass ``cls`` from a mapping of its field names (a TOML table, say).

    Lists become tuples.  Unknown keys and values of the wrong kind are
    BipedErrors naming the key and ``source``.

    Args:
      cls: a dataclass whose __post_init__ validates its values.
      mapping: field name -> value.
      what: how the user calls these keys ("robot parameter", "learn parameter").
      source: where the mapping came from, for the message.
    """
    import dataclasses

    if not isinstance(mapping, dict) and not hasattr(mapping, "keys"):
        raise BipedError(f"the {what}s in {source} must be a table of key = value lines")
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(mapping) - names)
    if unknown:
        raise BipedError(f"unknown {what} {unknown[0]!r} in {source}; known: {', '.join(sorted(names))}")
    values = {key: tuple(value) if isinstance(value, list) else value for key, value in mapping.items()}
    try:
        return cls(**values)
    except TypeError as exc:  # e.g. a table where a number belongs
        raise BipedError(f"bad value in {source}: {exc}") from None
    except BipedError as exc:  # a bad value (its __post_init__): the message names where it was written
        raise in_source(exc, source) from None


def check_positive(value: Any, name: str) -> float:
    """``value`` as a float > 0 (see :func:`check_finite_number`), or a BipedError naming ``name``."""
    value = check_finite_number(value, name)
    if value <= 0:
        raise BipedError(f"{name} must be > 0, got {value!r}")
    return value


def check_count(value: Any, name: str, *, minimum: int = 1) -> int:
    """``value`` as an int >= ``minimum`` (a Python or NumPy integer, not a bool), or a BipedError naming ``name``."""
    import numpy as np

    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise BipedError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)
