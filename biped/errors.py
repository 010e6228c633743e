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


class BipedError(ValueError):
    """A user-facing error whose message is one line: what is wrong, and the fix."""

    def __init__(self, message: str):
        super().__init__(" ".join(str(message).split()))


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
    value = float(value)
    if not math.isfinite(value):
        raise BipedError(f"{name} must be finite, got {value!r}; give a finite decimal")
    return value
