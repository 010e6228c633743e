"""Every method's constants in one frozen dataclass, and options checked against it.

Each optimiser declares its strategy constants once, as a frozen dataclass
next to its code (as pycma's ``purecma.CMAESParameters``):
:class:`~biped.optimize.powell.PowellParams`,
:class:`~biped.optimize.scipy_methods.ScipyPowellParams`,
:class:`~biped.optimize.scipy_methods.NelderMeadParams`,
:class:`~biped.optimize.population.CMAParams` and
:class:`~biped.optimize.population.RandomSearchParams`.  Every field is a
:func:`biped.settings.setting`: its default, unit and meaning live there and
nowhere else; the registry, the help texts, the docs and the learning layer
read them back.  The dataclass's ``__post_init__`` checks the values; its
changing state lives in the optimiser.

:func:`from_options` turns a mapping of option names (a ``[learn.options]``
table, ``minimize(..., options=...)``) into such a dataclass, reporting an
unknown name instead of ignoring it, as SciPy's ``minimize`` does.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Mapping, TypeVar

import numpy as np

from biped.errors import BipedError

P = TypeVar("P")


def defaults(params: type) -> dict[str, Any]:
    """Every option of the params dataclass ``params`` with its default, in declaration order."""
    return {f.name: f.default for f in dataclasses.fields(params)}


def from_options(params: type[P], options: Mapping[str, Any] | None, *, method: str) -> P:
    """The params dataclass ``params`` with ``options`` over its defaults.

    Args:
      params: a frozen params dataclass (every field has a default).
      options: option names and values; None for the defaults.  An instance
        of ``params`` itself is returned as it is.
      method: the method's name, for messages.

    Returns:
      ``params(**options)``, its values checked by its ``__post_init__``.

    Raises:
      BipedError: for an options value that is not a mapping, an unknown
        option (the message lists the valid ones), a non-finite number, a
        non-bool for a flag, a non-number for a number, or a value the
        dataclass's checks refuse.
    """
    if isinstance(options, params):
        return options
    if options is None:
        return params()
    if not isinstance(options, Mapping):
        raise BipedError(f"options must be a mapping of option names to values, got {type(options).__name__}")
    known = defaults(params)
    unknown = sorted(set(options) - set(known), key=str)
    if unknown:
        raise BipedError(f"unknown option {unknown[0]!r} for method {method!r}; valid options: {', '.join(known)}")
    for name, value in options.items():
        if isinstance(value, float) and not math.isfinite(value):
            raise BipedError(f"option {name!r} of method {method!r} must be finite, got {value!r}")
        default = known[name]
        if isinstance(default, bool) and not isinstance(value, bool):
            raise BipedError(f"option {name!r} of method {method!r} must be true or false, got {value!r}")
        if isinstance(default, (int, float)) and not isinstance(default, bool):
            if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
                raise BipedError(f"option {name!r} of method {method!r} must be a number, got {value!r}")
    return params(**options)


__all__ = ["defaults", "from_options"]
