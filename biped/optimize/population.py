"""Population methods as ask/tell optimisers: CMA-ES (pycma) and random search.

Both hand out whole populations, so the loop evaluates a generation on every
worker at once.  Randomness comes only from the ``numpy.random.Generator``
they are given; the global NumPy state is never touched.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from biped.errors import BipedError, check_count, check_positive
from biped.optimize.base import Generation, Optimizer
from biped.settings import setting

RESTART_FROM = ("start", "best")  # where a CMA-ES restart puts its mean
#: The largest sigma0 (CMA-ES) or spread (random search and the Optuna box), a thousand units of x.  The
#: learning's unit is a quarter of each start value, so this already samples gains
#: hundreds of times the start's; far larger steps overflow to inf inside pycma (1e308).
MAX_STEP = 1e3  # units of x
DISTRIBUTIONS = ("gaussian", "uniform")  # random search's sampling laws


def _check_step(value, name: str) -> float:
    """A step size > 0 and at most :data:`MAX_STEP`, or a BipedError naming ``name``."""
    value = check_positive(value, name)
    if value > MAX_STEP:
        raise BipedError(f"{name} must be at most {MAX_STEP:g} units of x (one unit is 25 % of each start value), "
                         f"got {value:g}; give e.g. 0.2")  # fmt: skip
    return value


@dataclasses.dataclass(frozen=True)
class CMAParams:
    """The constants of CMA-ES with restarts, each declared once (pycma's own are its defaults).

    Lengths are in the optimiser's coordinates (the units of ``x``).

    Raises:
      BipedError: for ``sigma0 <= 0`` or above :data:`MAX_STEP`, ``popsize < 2``, ``restarts < 0`` or an
        unknown ``restart_from``.
    """

    sigma0: float = setting(
        0.2, unit="units of x", doc="The initial step size: the standard deviation of the first "
        "generation around x0, in every coordinate.")
    popsize: int | None = setting(
        None, unit="", doc="Points per generation (>= 2); None: pycma's 4 + 3 ln n.")
    restarts: int = setting(
        0, unit="", doc="How many restarts after the first strategy stops by its own tests "
        "(IPOP-CMA-ES: the population doubles each time).")
    bipop: bool = setting(
        False, unit="", doc="Alternate large- and small-population restarts (BIPOP-CMA-ES) instead of IPOP.")
    restart_from: str = setting(
        "start", unit="", doc="Where a restart's mean is: 'start' (x0) or 'best' (the best point told so far).")

    def __post_init__(self):
        object.__setattr__(self, "sigma0", _check_step(self.sigma0, "sigma0"))
        if self.popsize is not None:
            object.__setattr__(self, "popsize", check_count(self.popsize, "popsize", minimum=2))
        object.__setattr__(self, "restarts", check_count(self.restarts, "restarts", minimum=0))
        if self.restart_from not in RESTART_FROM:
            raise BipedError(f"restart_from must be 'start' or 'best', got {self.restart_from!r}")
        object.__setattr__(self, "bipop", bool(self.bipop))


@dataclasses.dataclass(frozen=True)
class RandomSearchParams:
    """The constants of random search around ``x0``, each declared once.

    Raises:
      BipedError: for an unknown ``distribution``, ``spread <= 0`` or above :data:`MAX_STEP`, or ``batch < 1``.
    """

    distribution: str = setting(
        "gaussian", unit="", doc="'gaussian': x0 + spread N(0, I); 'uniform': x0 + U(-spread, spread).")
    spread: float = setting(
        0.2, unit="units of x", doc="The standard deviation (gaussian) or half-width (uniform) of the samples "
        "around x0, in every coordinate.")
    batch: int = setting(10, unit="", doc="Points per ask: what the evaluator runs at once.")

    def __post_init__(self):
        if self.distribution not in DISTRIBUTIONS:
            raise BipedError(f"distribution must be one of {', '.join(DISTRIBUTIONS)}, got {self.distribution!r}")
        object.__setattr__(self, "spread", _check_step(self.spread, "spread"))
        object.__setattr__(self, "batch", check_count(self.batch, "batch", minimum=1))


class CMA(Optimizer):
    """CMA-ES from pycma (``cma.CMAEvolutionStrategy``), whose ask/tell this forwards, with restarts.

    The first ask is ``[x0]`` alone (every method's first evaluation is its
    start); then each ask is one generation.  When a strategy stops by its
    own tests and ``restarts`` remain, a new one starts (IPOP-CMA-ES, Auger &
    Hansen 2005): from ``x0`` (or the best point so far, ``restart_from =
    "best"``) with the population doubled each time.  With ``bipop`` the
    restarts alternate as in BIPOP-CMA-ES (Hansen 2009, pycma's ``fmin``): a
    large-population restart as IPOP, or a small-population one with
    ``popsize0 (n_large / popsize0)^(u^2)`` points and step size
    ``sigma0 10^(-2u)`` (``u`` uniform in [0, 1)), whichever regime has spent
    fewer evaluations so far.

    Args:
      x0: the start point and the initial mean, shape (n,).
      rng: where every random number comes from.
      params: the method's constants (:class:`CMAParams`); None for the defaults.
    """

    name = "cma"

    def __init__(self, x0: np.ndarray, rng: np.random.Generator, params: CMAParams | None = None):
        super().__init__()
        import cma

        params = CMAParams() if params is None else params
        self.params = params
        self._cma = cma
        self._x0 = np.array(x0, dtype=float)
        self._rng = rng
        self._sigma0 = params.sigma0
        self._popsize0 = params.popsize if params.popsize is not None else 4 + int(3 * np.log(self._x0.size))
        self._fixed_popsize = params.popsize is not None
        self._restarts = params.restarts
        self._restart_from, self._bipop = params.restart_from, params.bipop
        self._es: Any = None
        self._runs = 0  # strategies started
        self._large = 0  # large-population restarts (IPOP's doublings)
        self._spent = {"large": 0, "small": 0}  # evaluations per BIPOP regime
        self._regime = "large"
        self._best: tuple[float, np.ndarray] | None = None
        self._stops: list[str] = []

    def _start(self, mean: np.ndarray, sigma: float, popsize: int | None) -> None:
        rng = self._rng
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
            options["popsize"] = popsize
        self._es = self._cma.CMAEvolutionStrategy(mean, sigma, options)
        self._runs += 1

    def _restart(self) -> None:
        """The next strategy (see the class docstring)."""
        mean = self._x0 if self._restart_from == "start" or self._best is None else self._best[1]
        if self._bipop and self._large > 0 and self._spent["small"] < self._spent["large"]:
            u = float(self._rng.random())
            large = self._popsize0 * 2**self._large
            popsize = max(2, int(self._popsize0 * (large / (2 * self._popsize0)) ** (u * u)))
            self._regime = "small"
            self._start(mean, self._sigma0 * 10 ** (-2 * float(self._rng.random())), popsize)
            return
        self._large += 1
        self._regime = "large"
        self._start(mean, self._sigma0, self._popsize0 * 2**self._large)

    def ask(self) -> list[np.ndarray]:
        if self._es is None:
            return [self._x0]
        return list(self._es.ask())

    def tell(self, points, values, records=None) -> None:
        self._count_new(points)
        for p, v in zip(points, values):
            if self._best is None or v < self._best[0]:
                self._best = (float(v), np.array(p, dtype=float))
        if self._es is None:  # x0 evaluated: start the strategy
            self._start(self._x0, self._sigma0, self._popsize0 if self._fixed_popsize else None)
            return
        self._es.tell(list(points), list(values))
        self._spent[self._regime] += len(points)
        self.nit += 1
        self.trace.append(Generation(self.nit, self.nfev, float(min(values)), float(self._es.sigma)))

    def stop(self) -> bool:
        while self._es is not None and self._es.stop():
            self._stops.append(", ".join(f"{key}={value}" for key, value in self._es.stop().items()))
            if self._runs > self._restarts:
                self.success = True
                runs = f" after {self._runs - 1} restart{'s' if self._runs != 2 else ''}" if self._runs > 1 else ""
                self.message = f"CMA-ES stopped{runs}: {self._stops[-1]}"
                return True
            self._restart()
        return False


class RandomSearch(Optimizer):
    """Random search around ``x0``: the baseline every method should beat.

    Samples ``x0 + spread * N(0, I)`` (``"gaussian"``) or ``x0 + U(-spread,
    spread)`` (``"uniform"``) in batches, until ``max_evals`` points are
    evaluated (its only stopping rule: spending the budget is its normal end).

    Args:
      x0: the centre, shape (n,).
      rng: where every random number comes from.
      max_evals: how many points in all, x0 included.
      params: the method's constants (:class:`RandomSearchParams`); None for the defaults.
    """

    name = "random"

    def __init__(self, x0: np.ndarray, rng: np.random.Generator, *, max_evals: int,
                 params: RandomSearchParams | None = None):  # fmt: skip
        super().__init__()
        params = RandomSearchParams() if params is None else params
        self.params = params
        self._x0 = np.array(x0, dtype=float)
        self._rng = rng
        self._distribution = params.distribution
        self._spread = params.spread
        self._batch = params.batch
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
