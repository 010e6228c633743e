"""One result type for every optimiser, and the ledger of evaluations that fills it.

Every method in :mod:`biped.optimize` (the paper's Powell, SciPy's Powell and
Nelder-Mead, CMA-ES, random search) returns the same :class:`Result`, with
SciPy's contract (``x, fun, nfev, nit, success, message``) plus the full
evaluation ``history`` and a method-specific ``trace``.

:class:`Evaluations` is the one place where objective values are computed,
memoised, counted and recorded, so ``nfev`` means the same thing for every
method: the number of *distinct* points whose objective was actually computed.
A point asked for twice is looked up, not recomputed, and is counted once.

Objective values that are NaN are recorded as ``+inf``: a failed evaluation
(a simulation that blew up, say) is the worst possible value, which every
method handles by comparison alone.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Callable, Iterable, Sequence

import numpy as np

from biped.errors import BipedError

Objective = Callable[[np.ndarray], float]
"""``fun(x) -> float``, with ``x`` of shape (n,)."""

BatchObjective = Callable[[list[np.ndarray]], Sequence[float]]
"""``fmap(list_of_x) -> list_of_f``: evaluates independent points, maybe concurrently."""


@dataclasses.dataclass(frozen=True)
class Result:
    """What every optimiser returns.

    Attributes:
      x: the best point evaluated, shape (n,).
      fun: the objective at ``x``.
      nfev: the number of distinct objective evaluations actually computed
        (memoised repeats are not counted); equals ``len(history)``.
      nit: the number of iterations, in the method's own sense (Powell
        iterations, CMA-ES generations, random-search batches, ...).
      success: True if the method stopped by its own convergence test; False
        if a budget ran out or the callback stopped it.
      message: why it stopped, one line.
      history: every evaluated point and its value, ``(x, f)`` with ``x`` of
        shape (n,), in evaluation order.  NaN values appear as ``inf``.
      trace: method-specific records (for Powell: every line search and every
        iteration end, see :mod:`biped.optimize.powell`); may be empty.
      method: the name of the method that produced it.
    """

    x: np.ndarray
    fun: float
    nfev: int
    nit: int
    success: bool
    message: str
    history: list[tuple[np.ndarray, float]] = dataclasses.field(default_factory=list, repr=False)
    trace: list[Any] = dataclasses.field(default_factory=list, repr=False)
    method: str = ""

    def best_so_far(self) -> np.ndarray:
        """The running best objective value against evaluation count, shape (nfev,).

        Element ``k`` is the lowest value among the first ``k + 1`` evaluations,
        which is what a learning curve plots.
        """
        return best_so_far(self.history)


def best_so_far(history: Iterable[tuple[np.ndarray, float]] | Iterable[float]) -> np.ndarray:
    """The running minimum of a sequence of objective values, shape (len,).

    Args:
      history: ``(x, f)`` pairs as in :attr:`Result.history`, or plain values.

    Returns:
      ``best[k] = min(f_0, ..., f_k)``; an empty array for an empty history.
    """
    values = [item[1] if isinstance(item, tuple) else item for item in history]
    if not values:
        return np.zeros(0)
    return np.minimum.accumulate(np.asarray(values, dtype=float))


class BudgetExhausted(Exception):
    """Raised by :class:`Evaluations` when a run has spent its evaluation budget.

    Internal: every method catches it and returns its best point so far with
    ``success=False``.
    """


class Evaluations:
    """The ledger of one run: memoised, counted, budgeted objective evaluations.

    Points are memoised by their exact bytes (after turning ``-0.0`` into
    ``0.0``), so asking for the same point twice costs one evaluation.

    Args:
      fun: the objective, ``fun(x) -> float`` for ``x`` of shape (n,).
      fmap: optional batch evaluator, ``fmap(list_of_x) -> list_of_f``.  When
        given, every evaluation goes through it (a single point as a
        one-element list), so the objective always runs on the same engine.
      max_evals: the most distinct evaluations allowed; None for no limit.
        A batch that would overrun it is cut to the points that still fit,
        those are evaluated, and then :class:`BudgetExhausted` is raised.
    """

    def __init__(self, fun: Objective, *, fmap: BatchObjective | None = None, max_evals: int | None = None):
        if not callable(fun):
            raise BipedError(f"the objective must be callable as fun(x) -> float, got {type(fun).__name__}")
        if fmap is not None and not callable(fmap):
            raise BipedError(f"fmap must be callable as fmap(list_of_x) -> list_of_f, got {type(fmap).__name__}")
        self._fun = fun
        self._fmap = fmap
        self.max_evals = max_evals
        self.history: list[tuple[np.ndarray, float]] = []
        self._cache: dict[bytes, float] = {}
        self.batch_sizes: list[int] = []  # points per call of fun/fmap, for tests and benchmarks

    @property
    def nfev(self) -> int:
        return len(self.history)

    @property
    def remaining(self) -> float:
        return math.inf if self.max_evals is None else self.max_evals - self.nfev

    def __call__(self, x: np.ndarray) -> float:
        """The objective at one point, shape (n,)."""
        return self.map([x])[0]

    def map(self, points: Sequence[np.ndarray]) -> list[float]:
        """The objective at several independent points, new ones in one batch.

        Args:
          points: points of shape (n,).

        Returns:
          one value per point, in order (NaN turned into ``inf``).

        Raises:
          BudgetExhausted: if some new points did not fit in the budget (the
            ones that fitted were evaluated and recorded first).
        """
        points = [_frozen_copy(p) for p in points]
        keys = [p.tobytes() for p in points]
        new: dict[bytes, np.ndarray] = {}
        for key, p in zip(keys, points):
            if key not in self._cache and key not in new:
                new[key] = p
        todo = list(new.items())
        overrun = len(todo) > self.remaining
        if overrun:
            todo = todo[: max(0, int(self.remaining))]
        if todo:
            values = self._evaluate([p for _, p in todo])
            for (key, p), value in zip(todo, values):
                self._cache[key] = value
                self.history.append((p, value))
        if overrun:
            raise BudgetExhausted(f"max evaluations {self.max_evals} reached")
        return [self._cache[key] for key in keys]

    def _evaluate(self, points: list[np.ndarray]) -> list[float]:
        self.batch_sizes.append(len(points))
        if self._fmap is None:
            raw = [self._fun(p.copy()) for p in points]
        else:
            raw = list(self._fmap([p.copy() for p in points]))
            if len(raw) != len(points):
                raise BipedError(
                    f"fmap returned {len(raw)} values for {len(points)} points; it must return one value per point"
                )
        return [_as_value(v) for v in raw]

    def best(self) -> tuple[np.ndarray, float]:
        """The lowest point evaluated so far and its value (the first one on ties)."""
        if not self.history:
            raise RuntimeError("no evaluation yet")
        k = int(np.argmin([f for _, f in self.history]))
        return self.history[k]

    def result(self, *, nit: int, success: bool, message: str, trace: list[Any] | None = None, method: str = "") -> Result:
        """A :class:`Result` whose ``x``/``fun`` are the best point evaluated."""
        x, fun = self.best()
        return Result(
            x=x.copy(),
            fun=float(fun),
            nfev=self.nfev,
            nit=int(nit),
            success=bool(success),
            message=message,
            history=list(self.history),
            trace=list(trace or []),
            method=method,
        )


def _frozen_copy(x: Any) -> np.ndarray:
    # "+ 0.0" maps -0.0 to 0.0, so the two spellings of zero share a cache entry.
    p = np.array(x, dtype=float).reshape(-1) + 0.0
    p.flags.writeable = False
    return p


def _as_value(value: Any) -> float:
    value = float(value)
    return math.inf if math.isnan(value) else value
