"""The shape every optimiser has: ask, tell, stop, and what it found.

An optimiser here never calls the objective.  It hands out points
(:meth:`Optimizer.ask`), is told their values (:meth:`Optimizer.tell`) and
says when it is done (:meth:`Optimizer.stop`), as pycma's ``purecma`` does.
Whoever drives it owns the evaluation: :func:`biped.optimize.loop.run` is the
one loop that does, with an evaluator (serial, a process pool, Ray), a
journal, a budget and a callback, for every method alike.

Contract (checked by the loop and the tests):

* ``ask()`` returns one or more points, each of shape (n,), in the
  optimiser's coordinates; the first ``ask()`` of every method returns
  ``[x0]`` alone, so every run's first evaluation is its start.
* Every ``ask()`` is followed by one ``tell()`` of the same points, in order,
  with their values (lower is better; ``+inf`` for a failed evaluation),
  before the next ``ask()``.  A run may end between the two (a budget, a
  callback, Ctrl-C); :meth:`close` is then called all the same.
* ``stop()`` is True once the method's own test ends the run; ``success``,
  ``message``, ``nit`` and ``trace`` then say how.
"""

from __future__ import annotations

import abc
import dataclasses
from typing import Any, Sequence

import numpy as np


def point_key(x: np.ndarray) -> bytes:
    """A point's identity: its float64 bytes, with -0.0 read as 0.0 (the same point)."""
    return (np.asarray(x, dtype=np.float64).reshape(-1) + 0.0).tobytes()


class Optimizer(abc.ABC):
    """An ask/tell optimiser; see the module docstring for the contract.

    Attributes:
      name: the method's name in :data:`biped.optimize.methods.METHODS`.
      success: True if the method stopped by its own convergence test.
      message: why it stopped (or ``"running"``).
      nit: iterations so far, in the method's own sense (Powell iterations,
        CMA-ES generations, random-search batches ...).
      trace: method-specific records, in order (Powell's line searches and
        iteration ends; one :class:`Generation` per population).
    """

    name: str = ""

    def __init__(self) -> None:
        self.success = False
        self.message = "running"
        self.nit = 0
        self.trace: list[Any] = []
        self._seen: set[bytes] = set()

    @abc.abstractmethod
    def ask(self) -> list[np.ndarray]:
        """The next points to evaluate (at least one)."""

    @abc.abstractmethod
    def tell(self, points: Sequence[np.ndarray], values: Sequence[float], records: Sequence[Any] | None = None) -> None:
        """The values of the points of the last :meth:`ask`, in order.

        Args:
          points: the points asked for.
          values: their objective values (lower is better, NaN already read as +inf).
          records: what the evaluator returned for each point, for methods that
            rank by more than one number (the automatic start); most ignore it.
        """

    @abc.abstractmethod
    def stop(self) -> bool:
        """True once the method's own stopping test ends the run."""

    def close(self) -> None:
        """Releases what the optimiser holds (a thread); called once when the run ends."""

    def budget_message(self, max_evals: int) -> str:
        """The message of a run that spent its budget before this method's own test stopped it."""
        return f"max_evals={max_evals} distinct evaluations spent before the method converged"

    def speculate(self, n: int) -> list[np.ndarray]:
        """Up to ``n`` points the method may ask for after the pending ones, most likely first.

        A loop with idle workers evaluates them ahead of time; they are
        counted, journaled and told only if and when they are asked for, so a
        run's result never depends on them.  The default: none.
        """
        return []

    def _count_new(self, points: Sequence[np.ndarray]) -> int:
        """How many of ``points`` this optimiser has not been told before (and remembers them)."""
        new = 0
        for p in points:
            key = point_key(p)
            if key not in self._seen:
                self._seen.add(key)
                new += 1
        return new

    @property
    def nfev(self) -> int:
        """Distinct points told so far (the loop's count, as this optimiser sees it)."""
        return len(self._seen)


@dataclasses.dataclass(frozen=True)
class Generation:
    """One batch of a population method (CMA-ES generation, random-search batch).

    Attributes:
      iteration: its number, from 1.
      nfev: distinct evaluations after it.
      f_best: the lowest value in the batch.
      sigma: CMA-ES's step size after the update, or random search's spread.
    """

    iteration: int
    nfev: int
    f_best: float
    sigma: float
