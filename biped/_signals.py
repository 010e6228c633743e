"""Holding SIGTERM and Ctrl-C back over a few lines that must not be cut in half.

The command line turns SIGTERM and SIGINT into an exception in the main
thread (:mod:`biped.cli`), which can surface between any two bytecodes.  A
few steps must not be cut there: a process pool spawning its workers (a
worker already forked reads its start-up state, the pool's semaphores among
it, from the pool; stopped half-way, the pool removed them and the worker
printed a traceback).  Inside :func:`hold`, a handler that asks
:func:`defer` first keeps the signal, and it is raised again when the
outermost hold ends, at once.

A blocked signal mask would not do: a signal for the process is delivered
to any thread that has it unblocked (numba's and MuJoCo's included), and
Python runs its handler in the main thread regardless.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from typing import Iterator

_lock = threading.Lock()
_depth = 0  # how many holds are open (main thread)
_pending: list[int] = []  # the signals deferred while held, first first


def defer(signum: int) -> bool:
    """Called by a signal handler first: True if the signal is kept for the end of the current :func:`hold`."""
    with _lock:
        if _depth == 0:
            return False
        _pending.append(signum)
        return True


@contextlib.contextmanager
def hold() -> Iterator[None]:
    """Defers SIGTERM and SIGINT (for handlers that ask :func:`defer`) until the block ends."""
    global _depth
    if threading.current_thread() is not threading.main_thread():
        yield  # handlers run in the main thread: nothing of this thread's to hold
        return
    with _lock:
        _depth += 1
    try:
        yield
    finally:
        with _lock:
            _depth -= 1
            first = _pending[0] if _depth == 0 and _pending else None
            if first is not None:
                _pending.clear()
        if first is not None:
            signal.raise_signal(first)  # the handler runs now, as if the signal came at this line
