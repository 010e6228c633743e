"""MuJoCo's warnings, collected where biped calls MuJoCo: never printed, never logged to a file.

Left alone, MuJoCo prints each warning ("Nan, Inf or huge value in QACC at
DOF 3. The simulation is unstable.") to the terminal and appends it to
``MUJOCO_LOG.TXT`` in the current working directory, the user's, whatever
that is.  (Its errors are no concern: the Python bindings turn them into
``mujoco.FatalError`` exceptions, and compile errors into ``ValueError``.)

Everything in biped that makes MuJoCo compute (compiling a model, an
episode, restoring a state, drawing) runs inside :func:`collect_warnings`,
which hands MuJoCo's messages to the caller as a list, the episode's
``info["mujoco_warnings"]`` for one.  The handler is installed whenever
biped collects (again, if someone replaced it meanwhile), and stays: on a
thread that is not collecting it passes a warning on to whatever handler was
installed before, or, if none was, prints it to stderr as MuJoCo would, but
writes no file.
"""

from __future__ import annotations

import contextlib
import sys
import threading
from typing import Callable, Iterator

import mujoco

_lock = threading.Lock()
_local = threading.local()  # .collectors: the thread's open collections, innermost last
_previous: Callable[[str], None] | None = None  # the handler biped's replaced


def _on_warning(message: str) -> None:
    collectors = getattr(_local, "collectors", None)
    text = " ".join(str(message).split())
    if collectors:
        collectors[-1].append(text)
    elif _previous is not None:
        _previous(message)
    else:
        print(f"MuJoCo warning: {text}", file=sys.stderr)


def _install() -> None:
    """Makes :func:`_on_warning` MuJoCo's handler (again, if someone replaced it since)."""
    global _previous
    if mujoco.get_mju_user_warning() is _on_warning:
        return
    with _lock:
        current = mujoco.get_mju_user_warning()
        if current is not _on_warning:
            _previous = current
            mujoco.set_mju_user_warning(_on_warning)


@contextlib.contextmanager
def collect_warnings() -> Iterator[list[str]]:
    """Collects MuJoCo's warnings raised on this thread inside the ``with`` block.

    Yields:
      A list that receives each warning's text, in order.  Collections nest:
      an inner one's messages are also added to the outer one on exit.
    """
    _install()
    collectors = _local.__dict__.setdefault("collectors", [])
    messages: list[str] = []
    collectors.append(messages)
    try:
        yield messages
    finally:
        collectors.pop()
        if collectors:
            collectors[-1].extend(messages)
