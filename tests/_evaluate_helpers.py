"""Module-level, picklable functions for the evaluator tests.

Worker processes (a process pool, Ray workers) receive functions by
reference, so everything an evaluator runs in the tests lives here, at module
level, importable by a fresh interpreter.
"""

from __future__ import annotations

import os
import pathlib
import signal
import time

import numpy as np


class ItemError(ValueError):
    """A distinct exception type, so tests can check the type survives."""


def rollout(item: int) -> float:
    """A deterministic, float-heavy stand-in for one simulation.

    Args:
      item: a seed.

    Returns:
      A float whose every bit depends on the seed and on the order of the
      floating-point operations.
    """
    rng = np.random.default_rng(item)
    state = rng.standard_normal(8)
    matrix = rng.standard_normal((8, 8)) / 8.0
    for _ in range(50):
        state = np.tanh(matrix @ state + 0.1 * np.sin(state))
    return float(state.sum() + np.exp(-state @ state))


def cheap(item: int) -> int:
    """About the cheapest possible evaluation, for overhead measurements."""
    return item + 1


def pid_after_sleep(item: int) -> tuple[int, int]:
    """Sleeps 50 ms, then returns ``(item, worker pid)``."""
    time.sleep(0.05)
    return item, os.getpid()


def pid_of_worker(item: int) -> int:
    """Returns the pid of the process that ran it."""
    del item
    return os.getpid()


def fail_on_three(item: int) -> int:
    """Returns ``item`` squared, raising ItemError for item 3."""
    if item == 3:
        raise ItemError(f"item {item} is bad")
    return item * item


def sleep_then_pid(item: float) -> int:
    """Sleeps ``item`` seconds, then returns the worker's pid."""
    time.sleep(item)
    return os.getpid()


def always_die(item: int) -> int:
    """Kills its own process with SIGKILL, every time."""
    del item
    os.kill(os.getpid(), signal.SIGKILL)
    return 0  # not reached


class DieOnce:
    """Callable that kills its own worker the first time it sees ``victim``.

    The marker file records that the death happened, so the retry (in a new
    process, which has no memory of the old one) evaluates normally.  It is a
    picklable instance of a module-level class, which is how a caller passes
    configuration to a worker.

    Args:
      marker: a path that does not exist yet; created just before dying.
      victim: the item whose first evaluation kills the worker.
    """

    def __init__(self, marker: str | os.PathLike, victim: int):
        self.marker = str(marker)
        self.victim = victim

    def __call__(self, item: int) -> float:
        if item == self.victim:
            marker = pathlib.Path(self.marker)
            try:
                # O_EXCL: exactly one attempt, in whichever process, dies.
                fd = os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
            except FileExistsError:
                pass
            else:
                os.close(fd)
                os.kill(os.getpid(), signal.SIGKILL)
        return rollout(item)
