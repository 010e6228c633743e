"""Population methods as ask/tell optimisers: CMA-ES (pycma) and random search.

Both hand out whole populations, so the loop evaluates a generation on every
worker at once.  Randomness comes only from the ``numpy.random.Generator``
they are given; the global NumPy state is never touched.
"""

from __future__ import annotations

import operator
from typing import Any

import numpy as np

from biped.errors import BipedError, check_finite_number
from biped.optimize.base import Generation, Optimizer


class CMA(Optimizer):
    """CMA-ES from pycma (``cma.CMAEvolutionStrategy``), whose ask/tell this forwards.

    The first ask is ``[x0]`` alone (every method's first evaluation is its
    start); then each ask is one generation.

    Args:
      x0: the start point and the initial mean, shape (n,).
      rng: where every random number comes from.
      sigma0: the initial step size, in the coordinates of ``x0`` (> 0).
      popsize: the population size (>= 2); None for pycma's 4 + 3 ln n.
    """

    name = "cma"

    def __init__(self, x0: np.ndarray, rng: np.random.Generator, *, sigma0: float = 0.2, popsize: int | None = None):
        super().__init__()
        import cma

        self._x0 = np.array(x0, dtype=float)
        sigma0 = check_positive(sigma0, "sigma0")
        options: dict[str, Any] = {
            # pycma draws from `randn`; with a custom one and seed=nan it never
            # touches (or reseeds) the global NumPy state.
            "randn": lambda *shape: rng.standard_normal(shape),
            "seed": np.nan,
            "verbose": -9,
            "verb_disp": 0,
            "verb_log": 0,
        }
        if popsize is not None:
            options["popsize"] = check_int(popsize, "popsize", minimum=2)
        self._es: Any = None
        self._make = lambda: cma.CMAEvolutionStrategy(self._x0, sigma0, options)

    def ask(self) -> list[np.ndarray]:
        if self._es is None:
            return [self._x0]
        return list(self._es.ask())

    def tell(self, points, values, records=None) -> None:
        self._count_new(points)
        if self._es is None:  # x0 evaluated: start the strategy
            self._es = self._make()
            return
        self._es.tell(list(points), list(values))
        self.nit += 1
        self.trace.append(Generation(self.nit, self.nfev, float(min(values)), float(self._es.sigma)))

    def stop(self) -> bool:
        if self._es is None or not self._es.stop():
            return False
        self.success = True
        self.message = "CMA-ES stopped: " + ", ".join(f"{key}={value}" for key, value in self._es.stop().items())
        return True


DISTRIBUTIONS = ("gaussian", "uniform")


class RandomSearch(Optimizer):
    """Random search around ``x0``: the baseline every method should beat.

    Samples ``x0 + spread * N(0, I)`` (``"gaussian"``) or ``x0 + U(-spread,
    spread)`` (``"uniform"``) in batches, until ``max_evals`` points are
    evaluated (its only stopping rule: spending the budget is its normal end).

    Args:
      x0: the centre, shape (n,).
      rng: where every random number comes from.
      max_evals: how many points in all, x0 included.
      distribution, spread, batch: see above; ``batch`` points per ask.
    """

    name = "random"

    def __init__(
        self,
        x0: np.ndarray,
        rng: np.random.Generator,
        *,
        max_evals: int,
        distribution: str = "gaussian",
        spread: float = 0.2,
        batch: int = 10,
    ):
        super().__init__()
        if distribution not in DISTRIBUTIONS:
            raise BipedError(f"distribution must be one of {', '.join(DISTRIBUTIONS)}, got {distribution!r}")
        self._x0 = np.array(x0, dtype=float)
        self._rng = rng
        self._distribution = distribution
        self._spread = check_positive(spread, "spread")
        self._batch = check_int(batch, "batch", minimum=1)
        self._max_evals = int(max_evals)
        self._told = 0

    def ask(self) -> list[np.ndarray]:
        if self._told == 0:
            return [self._x0]
        k = min(self._batch, self._max_evals - self._told)
        if self._distribution == "gaussian":
            offsets = self._spread * self._rng.standard_normal((k, self._x0.size))
        else:
            offsets = self._rng.uniform(-self._spread, self._spread, size=(k, self._x0.size))
        return list(self._x0 + offsets)

    def tell(self, points, values, records=None) -> None:
        self._count_new(points)
        first = self._told == 0
        self._told += len(points)
        if not first:
            self.nit += 1
            self.trace.append(Generation(self.nit, self.nfev, float(min(values)), self._spread))

    def stop(self) -> bool:
        if self._told < self._max_evals:
            return False
        self.success = True
        self.message = f"random search used its budget of {self._max_evals} evaluations"
        return True


# --------------------------------------------------------------------------- checks


def check_positive(value: Any, name: str) -> float:
    """``value`` as a float > 0, or a BipedError naming ``name``."""
    value = check_finite_number(value, name)
    if value <= 0:
        raise BipedError(f"{name} must be > 0, got {value!r}")
    return value


def check_int(value: Any, name: str, *, minimum: int) -> int:
    """``value`` as an int >= ``minimum``, or a BipedError naming ``name``."""
    try:
        if isinstance(value, bool):
            raise TypeError
        value = operator.index(value)
    except TypeError:
        raise BipedError(f"{name} must be an integer >= {minimum}, got {value!r}") from None
    if value < minimum:
        raise BipedError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return value

