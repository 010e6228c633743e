"""Every optimiser by name, and the SciPy-style front ``minimize(fun, x0, method=...)``.

The registry :data:`METHODS` holds

* ``"powell"``: the paper's Powell method (:mod:`biped.optimize.powell`);
* ``"scipy-powell"``: ``scipy.optimize.minimize(method="Powell")`` (Brent line searches);
* ``"nelder-mead"``: ``scipy.optimize.minimize(method="Nelder-Mead")``;
* ``"cma"``: CMA-ES from pycma;
* ``"random"``: random search around ``x0``, the baseline.

Each is an ask/tell :class:`~biped.optimize.base.Optimizer`
(:func:`make_optimizer`), run by the one loop :func:`biped.optimize.loop.run`.
What holds for every method (the loop's guarantees):

* ``max_evals`` counts *distinct* objective evaluations and is never
  exceeded; a method that would go on past it is stopped there and returns
  its best point with ``success=False``.
* The first evaluation is always ``x0``, so every ``Result.history`` (and
  learning curve) starts from the same point.
* The same ``seed`` gives the same history.  Randomness comes only from
  ``numpy.random.default_rng(seed)``; the global NumPy state is not touched.
* Objective values that are NaN count as ``+inf`` (worst possible).
* The methods work in the coordinates they are given.  Step sizes (``sigma0``,
  ``spread``, Powell's ``min_step``) are absolute in those coordinates, so the
  caller should scale the variables to comparable ranges, about 1 (the
  learning layer maps the gains to such scaled coordinates).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from biped.errors import BipedError
from biped.optimize import loop, powell
from biped.optimize.base import Generation, Optimizer
from biped.optimize.population import CMA, RandomSearch
from biped.optimize.result import BatchObjective, Objective, Result
from biped.optimize.scipy_methods import ScipyMinimizer

Factory = Callable[[np.ndarray, np.random.Generator, dict[str, Any], int], Optimizer]
"""``make(x0, rng, options, max_evals) -> Optimizer``."""


@dataclasses.dataclass(frozen=True)
class Method:
    """One registered optimiser.

    Attributes:
      name: its key in :data:`METHODS`.
      summary: one line for help texts.
      options: every option it accepts, with its default.
      make: ``make(x0, rng, options, max_evals)``: a fresh optimiser.
      deterministic: its run does not depend on the seed.
    """

    name: str
    summary: str
    options: Mapping[str, Any]
    make: Factory
    deterministic: bool


METHODS: dict[str, Method] = {
    m.name: m
    for m in (
        Method(
            "powell",
            "the paper's Powell method with parabolic bracketing line searches (deterministic)",
            {"order": None, "d": 0.1, "min_step": 1e-3, "xtol": 1e-4, "ftol": 1e-6, "maxiter": None},
            lambda x0, rng, o, max_evals: powell.Powell(x0, **o),
            True,
        ),
        Method(
            "scipy-powell",
            "scipy.optimize.minimize(method='Powell'), Brent line searches (deterministic)",
            {"xtol": 1e-4, "ftol": 1e-4, "maxiter": None},
            lambda x0, rng, o, max_evals: ScipyMinimizer("scipy-powell", "Powell", x0, o, max_evals=max_evals),
            True,
        ),
        Method(
            "nelder-mead",
            "scipy.optimize.minimize(method='Nelder-Mead'); initial_step: simplex edge (None: SciPy's 5% of x0)",
            {"xatol": 1e-4, "fatol": 1e-4, "adaptive": False, "initial_step": None, "maxiter": None},
            lambda x0, rng, o, max_evals: ScipyMinimizer("nelder-mead", "Nelder-Mead", x0, o, max_evals=max_evals),
            True,
        ),
        Method(
            "cma",
            "CMA-ES (pycma, ask/tell); sigma0: initial step size; popsize: None for 4 + 3 ln n; restarts: IPOP "
            "(or with bipop = true, BIPOP) restarts from restart_from ('start' or 'best')",
            {"sigma0": 0.2, "popsize": None, "restarts": 0, "bipop": False, "restart_from": "start"},
            lambda x0, rng, o, max_evals: CMA(x0, rng, **o),
            False,
        ),
        Method(
            "random",
            "random search: x0 + spread * N(0, I) ('gaussian') or x0 + U(-spread, spread) ('uniform'), in batches",
            {"distribution": "gaussian", "spread": 0.2, "batch": 10},
            lambda x0, rng, o, max_evals: RandomSearch(x0, rng, max_evals=max_evals, **o),
            False,
        ),
    )
}
"""Every method :func:`minimize` knows, by name."""


def make_optimizer(
    method: str,
    x0: Sequence[float] | np.ndarray,
    *,
    max_evals: int,
    seed: int | np.random.Generator = 0,
    options: Mapping[str, Any] | None = None,
) -> Optimizer:
    """A fresh ask/tell optimiser ``method`` starting at ``x0``.

    Args:
      method: a key of :data:`METHODS`.
      x0: the start point, shape (n,), finite.
      max_evals: the run's budget (random search samples exactly that many;
        SciPy's own limits are set above it).
      seed: an integer seed or a ``numpy.random.Generator`` for the random
        methods (ignored by the deterministic ones).
      options: method options; see ``METHODS[method].options``.

    Raises:
      BipedError: for an unknown method or option, a non-finite ``x0``, a bad
        seed or a bad option value.
    """
    spec = check_method(method)
    max_evals = loop.check_max_evals(max_evals)
    x = powell.check_start_point(x0)
    return spec.make(x, check_seed(seed), check_options(spec, options), max_evals)


def minimize(
    fun: Objective,
    x0: Sequence[float] | np.ndarray,
    *,
    method: str,
    max_evals: int,
    seed: int | np.random.Generator = 0,
    fmap: BatchObjective | None = None,
    options: Mapping[str, Any] | None = None,
    callback: loop.Callback | None = None,
) -> Result:
    """Minimises ``fun`` from ``x0`` with one of the registered methods.

    Args:
      fun: the objective, ``fun(x) -> float`` for ``x`` of shape (n,); NaN
        counts as ``+inf``.
      x0: the start point, shape (n,), finite, in scaled coordinates (see the
        module docstring).
      method: a key of :data:`METHODS`.
      max_evals: the most distinct evaluations, >= 1; never exceeded.
      seed: an integer seed or a ``numpy.random.Generator`` for the random
        methods (ignored by the deterministic ones).
      fmap: optional batch evaluator ``fmap(list_of_x) -> list_of_f`` (CMA-ES
        and random search hand it whole populations; the Powell methods hand it
        what is independent); results do not depend on whether it is given.
      options: method options; see ``METHODS[method].options`` for the names
        and defaults.
      callback: called with the run so far after every batch; returning True
        stops the run (as SciPy's ``callback(intermediate_result)``).

    Returns:
      A :class:`~biped.optimize.result.Result` whose ``x`` is the best point
      evaluated and whose ``method`` is ``method``.

    Raises:
      BipedError: for an unknown method or option, ``max_evals < 1``, a
        non-finite ``x0``, a bad seed, or a bad option value.
    """
    optimizer = make_optimizer(method, x0, max_evals=max_evals, seed=seed, options=options)
    return loop.run(optimizer, fmap or loop.serial(fun), max_evals=max_evals, callback=callback)


# --------------------------------------------------------------------------- input checks


def check_method(method: Any) -> Method:
    """The registered :class:`Method` named ``method``, or a BipedError listing them."""
    if not isinstance(method, str) or method not in METHODS:
        raise BipedError(f"unknown method {method!r}; choose one of: {', '.join(METHODS)}")
    return METHODS[method]


def check_options(spec: Method, options: Mapping[str, Any] | None) -> dict[str, Any]:
    """``options`` over ``spec``'s defaults, or a BipedError naming an unknown one."""
    if options is None:
        return dict(spec.options)
    if not isinstance(options, Mapping):
        raise BipedError(f"options must be a mapping of option names to values, got {type(options).__name__}")
    unknown = sorted(set(options) - set(spec.options), key=str)
    if unknown:
        raise BipedError(
            f"unknown option {unknown[0]!r} for method {spec.name!r}; valid options: {', '.join(spec.options)}"
        )
    for name, value in options.items():
        if isinstance(value, float) and not math.isfinite(value):
            raise BipedError(f"option {name!r} of method {spec.name!r} must be finite, got {value!r}")
        default = spec.options[name]
        if isinstance(default, bool) and not isinstance(value, bool):
            raise BipedError(f"option {name!r} of method {spec.name!r} must be true or false, got {value!r}")
        if isinstance(default, (int, float)) and not isinstance(default, bool):
            if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
                raise BipedError(f"option {name!r} of method {spec.name!r} must be a number, got {value!r}")
    return {**spec.options, **options}


def check_seed(seed: Any) -> np.random.Generator:
    """A generator from an integer seed >= 0 (or the generator itself)."""
    if isinstance(seed, np.random.Generator):
        return seed
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise BipedError(f"seed must be an integer >= 0 or a numpy.random.Generator, got {seed!r}")
    return np.random.default_rng(int(seed))


__all__ = ["METHODS", "Generation", "Method", "check_method", "make_optimizer", "minimize"]
