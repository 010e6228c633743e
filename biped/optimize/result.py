"""One result type for every optimiser.

Every method in :mod:`biped.optimize` (the paper's Powell, SciPy's Powell and
Nelder-Mead, CMA-ES, random search), run by the one loop
(:func:`biped.optimize.loop.run`), returns the same :class:`Result`, with
SciPy's contract (``x, fun, nfev, nit, success, message``) plus the full
evaluation ``history``, a method-specific ``trace`` and the best point's
``record`` (what the evaluator returned for it).

``nfev`` means the same thing for every method: the number of *distinct*
points evaluated.  A point asked for twice is looked up, not recomputed, and
is counted once.  Objective values that are NaN are recorded as ``+inf``: a
failed evaluation is the worst possible value, which every method handles by
comparison alone.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Callable, Iterable, Sequence

import numpy as np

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
      record: what the evaluator returned for ``x`` (with a journal, as it
        was journaled); for a plain objective, its value.
      evaluated: how many of the ``nfev`` points this run computed (the
        others came from its store, a journal being resumed).
      ahead: (points evaluated ahead of being asked for, of which asked for
        later); see :mod:`biped.optimize.loop`.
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
    record: Any = dataclasses.field(default=None, repr=False)
    evaluated: int = 0
    ahead: tuple[int, int] = (0, 0)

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
