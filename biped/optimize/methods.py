"""Every optimiser by name, and the SciPy-style front ``minimize(fun, x0, method=...)``.

The registry :data:`METHODS` holds

* ``"powell"``: the paper's Powell method (:mod:`biped.optimize.powell`);
* ``"scipy-powell"``: ``scipy.optimize.minimize(method="Powell")`` (Brent line searches);
* ``"nelder-mead"``: ``scipy.optimize.minimize(method="Nelder-Mead")``;
* ``"cma"``: CMA-ES from pycma;
* ``"random"``: random search around ``x0``, the baseline;
* ``"optuna-gp"``, ``"optuna-tpe"``: Optuna's Gaussian-process (Bayesian
  optimisation) and TPE samplers in a box around ``x0``
  (:mod:`biped.optimize.optuna_methods`; the optional ``bo`` extra).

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
* Each method's constants are one frozen params dataclass (``Method.params``:
  :class:`~biped.optimize.powell.PowellParams`, ...), where every default,
  unit and meaning is declared once; ``options`` go over those defaults, and
  an unknown option is an error, never ignored.
* The methods work in the coordinates they are given.  Step sizes (``sigma0``,
  ``spread``, Powell's ``min_step``) are absolute in those coordinates, so the
  caller should scale the variables to comparable ranges, about 1 (the
  learning layer maps the gains to such scaled coordinates).
"""

from __future__ import annotations

import dataclasses
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from biped.errors import BipedError
from biped.optimize import loop, powell
from biped.optimize.base import Generation, Optimizer
from biped.optimize.optuna_methods import OptunaGPParams, OptunaSampler, OptunaTPEParams
from biped.optimize.params import defaults, from_options
from biped.optimize.population import CMA, CMAParams, RandomSearch, RandomSearchParams
from biped.optimize.result import BatchObjective, Objective, Result
from biped.optimize.scipy_methods import NelderMeadParams, ScipyMinimizer, ScipyPowellParams

Factory = Callable[[np.ndarray, np.random.Generator, Any, int], Optimizer]
"""``make(x0, rng, params, max_evals) -> Optimizer``, ``params`` an instance of the method's params dataclass."""


@dataclasses.dataclass(frozen=True)
class Method:
    """One registered optimiser.

    Attributes:
      name: its key in :data:`METHODS` (what ``--optimizer`` takes).
      summary: one line for help texts.
      params: its frozen params dataclass: every option it accepts, each with
        its default, unit and meaning (:func:`biped.settings.describe` lists them).
      make: ``make(x0, rng, params, max_evals)``: a fresh optimiser.
      deterministic: its run does not depend on the seed.
      extra: the optional install it needs (``pip install -e ".[EXTRA]"``), or None for
        the base install; such a method is registered all the same (choosing it without
        the extra is a one-line error naming the command), but ``biped compare`` runs it
        only when asked for.
    """

    name: str
    summary: str
    params: type
    make: Factory
    deterministic: bool
    extra: str | None = None

    @property
    def options(self) -> dict[str, Any]:
        """Every option it accepts with its default, read from :attr:`params`."""
        return defaults(self.params)


METHODS: dict[str, Method] = {}
"""Every method :func:`minimize` knows, by name, in registration order (add one with :func:`register`)."""


def register(method: Method) -> Method:
    """Adds ``method`` to :data:`METHODS`, so that :func:`minimize`, ``biped learn --optimizer``,
    ``biped compare`` and the help texts know it.

    Returns:
      ``method``.

    Raises:
      BipedError: if a method of that name is registered already, or
        ``method.params`` is not a dataclass whose every field has a default.
    """
    if not isinstance(method, Method):  # a name or None was an AttributeError
        raise BipedError(f"register takes a biped.optimize.Method (name, summary, params, make, deterministic), "
                         f"got {type(method).__name__} {method!r:.40}")
    if method.name in METHODS:
        raise BipedError(f"an optimizer named {method.name!r} is registered already; choose another name")
    if not dataclasses.is_dataclass(method.params) or any(
        f.default is dataclasses.MISSING for f in dataclasses.fields(method.params)
    ):
        raise BipedError(f"the params of optimizer {method.name!r} must be a dataclass with a default for every field")
    METHODS[method.name] = method
    return method


# The methods, each declared once: name, summary, params dataclass, factory, deterministic (, extra).
register(Method("powell", "the paper's Powell method with parabolic bracketing line searches (deterministic)",
                powell.PowellParams, lambda x0, rng, p, max_evals: powell.Powell(x0, p), True))
register(Method("scipy-powell", "scipy.optimize.minimize(method='Powell'), Brent line searches (deterministic)",
                ScipyPowellParams,
                lambda x0, rng, p, max_evals: ScipyMinimizer("scipy-powell", "Powell", x0, p, max_evals=max_evals),
                True))
register(Method("nelder-mead", "scipy.optimize.minimize(method='Nelder-Mead'); initial_step: simplex edge "
                "(None: SciPy's 5% of x0)", NelderMeadParams,
                lambda x0, rng, p, max_evals: ScipyMinimizer("nelder-mead", "Nelder-Mead", x0, p, max_evals=max_evals),
                True))
register(Method("cma", "CMA-ES (pycma, ask/tell); sigma0: initial step size; popsize: None for 4 + 3 ln n; "
                "restarts: IPOP (or with bipop = true, BIPOP) restarts from restart_from ('start' or 'best')",
                CMAParams, lambda x0, rng, p, max_evals: CMA(x0, rng, p), False))
register(Method("random", "random search: x0 + spread * N(0, I) ('gaussian') or x0 + U(-spread, spread) "
                "('uniform'), in batches", RandomSearchParams,
                lambda x0, rng, p, max_evals: RandomSearch(x0, rng, max_evals=max_evals, params=p), False))
register(Method("optuna-gp", "Optuna's GPSampler: Bayesian optimisation with a Gaussian process in the box "
                "x0 +- spread (needs the bo extra: Optuna and PyTorch)", OptunaGPParams,
                lambda x0, rng, p, max_evals: OptunaSampler("gp", x0, rng, p, max_evals=max_evals), False, "bo"))
register(Method("optuna-tpe", "Optuna's multivariate TPESampler in the box x0 +- spread (needs the bo extra: "
                "Optuna)", OptunaTPEParams,
                lambda x0, rng, p, max_evals: OptunaSampler("tpe", x0, rng, p, max_evals=max_evals), False, "bo"))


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
      options: method options, or an instance of ``METHODS[method].params``;
        see that dataclass for the names, units and defaults.

    Raises:
      BipedError: for an unknown method or option, a non-finite ``x0``, a bad
        seed or a bad option value.
    """
    spec = check_method(method)
    max_evals = loop.check_max_evals(max_evals)
    x = powell.check_start_point(x0)
    optimizer = spec.make(x, check_seed(seed), params(spec, options), max_evals)
    optimizer.name = spec.name  # a class may serve several registered methods: results name the one asked for
    return optimizer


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
      options: method options, or an instance of ``METHODS[method].params``;
        see that dataclass for the names, units and defaults.
      callback: called with the run so far after every batch; returning True
        stops the run (as SciPy's ``callback(intermediate_result)``).

    Returns:
      A :class:`~biped.optimize.result.Result` whose ``x`` is the best point
      evaluated and whose ``method`` is ``method``.

    Raises:
      BipedError: for an unknown method or option, ``max_evals < 1``, a
        non-finite ``x0``, a bad seed, or a bad option value.
    """
    for name, value in (("fun", fun), ("fmap", fmap), ("callback", callback)):
        if not callable(value) and not (value is None and name != "fun"):  # were TypeErrors mid-run, {} as "no fmap"
            raise BipedError(f"minimize's {name} must be a function{'' if name == 'fun' else ' or None'}, got "
                             f"{type(value).__name__} {' '.join(repr(value).split())!s:.40}")
    optimizer = make_optimizer(method, x0, max_evals=max_evals, seed=seed, options=options)
    return loop.run(optimizer, fmap or loop.serial(fun), max_evals=max_evals, callback=callback)


# --------------------------------------------------------------------------- input checks


def check_method(method: Any) -> Method:
    """The registered :class:`Method` named ``method``, or a BipedError listing them."""
    if not isinstance(method, str) or method not in METHODS:
        raise BipedError(f"unknown method {method!r}; choose one of: {', '.join(METHODS)}")
    return METHODS[method]


def params(spec: Method, options: Mapping[str, Any] | None) -> Any:
    """``spec``'s params dataclass with ``options`` over its defaults, or a BipedError naming an unknown one."""
    return from_options(spec.params, options, method=spec.name)


def check_seed(seed: Any) -> np.random.Generator:
    """A generator from an integer seed >= 0 (or the generator itself)."""
    if isinstance(seed, np.random.Generator):
        return seed
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise BipedError(f"seed must be an integer >= 0 or a numpy.random.Generator, got {seed!r}")
    return np.random.default_rng(int(seed))


__all__ = ["METHODS", "Generation", "Method", "check_method", "make_optimizer", "minimize", "params", "register"]
