"""Every optimiser behind one front: ``minimize(fun, x0, method=..., max_evals=...)``.

The registry :data:`METHODS` holds

* ``"powell"``: the paper's Powell method (:mod:`biped.optimize.powell`);
* ``"scipy-powell"``: ``scipy.optimize.minimize(method="Powell")`` (Brent line searches);
* ``"nelder-mead"``: ``scipy.optimize.minimize(method="Nelder-Mead")``;
* ``"cma"``: CMA-ES from pycma, driven by ask/tell;
* ``"random"``: random search around ``x0``, the baseline.

What holds for every method:

* ``max_evals`` counts *distinct* objective evaluations (points are memoised by
  their exact bytes) and is never exceeded; a method that would go on past it
  is stopped there and returns its best point with ``success=False``.
* The first evaluation is always ``x0``, so every ``Result.history`` (and
  learning curve) starts from the same point.
* The same ``seed`` gives the same history.  Randomness comes only from
  ``numpy.random.default_rng(seed)``; the global NumPy state is not touched.
* Objective values that are NaN count as ``+inf`` (worst possible).
* ``fmap(list_of_x) -> list_of_f``, when given, evaluates every point (CMA-ES
  and random search hand it whole populations; the Powell methods hand it what
  is independent); results do not depend on whether it is given.
* The methods work in the coordinates they are given.  Step sizes (``sigma0``,
  ``spread``, Powell's ``min_step``) are absolute in those coordinates, so the
  caller should scale the variables to comparable ranges, about 1 (the
  learning layer maps the gains to such scaled coordinates).
"""

from __future__ import annotations

import dataclasses
import operator
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from biped.errors import BipedError, check_finite_number
from biped.optimize import powell
from biped.optimize.result import BatchObjective, BudgetExhausted, Evaluations, Objective, Result


@dataclasses.dataclass
class _Progress:
    """What a running method has done so far, kept here so a budget stop can report it."""

    nit: int = 0
    trace: list[Any] = dataclasses.field(default_factory=list)


Runner = Callable[[Evaluations, np.ndarray, np.random.Generator, dict[str, Any], _Progress], tuple[bool, str]]


@dataclasses.dataclass(frozen=True)
class Method:
    """One registered optimiser.

    Attributes:
      name: its key in :data:`METHODS`.
      summary: one line for help texts.
      options: every option it accepts, with its default.
      run: ``run(evals, x0, rng, options, progress) -> (success, message)``;
        evaluates only through ``evals`` and records ``nit``/``trace`` in
        ``progress`` as it goes.
    """

    name: str
    summary: str
    options: Mapping[str, Any]
    run: Runner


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


def minimize(
    fun: Objective,
    x0: Sequence[float] | np.ndarray,
    *,
    method: str,
    max_evals: int,
    seed: int | np.random.Generator = 0,
    fmap: BatchObjective | None = None,
    options: Mapping[str, Any] | None = None,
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
      fmap: optional batch evaluator ``fmap(list_of_x) -> list_of_f``.
      options: method options; see ``METHODS[method].options`` for the names
        and defaults.

    Returns:
      A :class:`~biped.optimize.result.Result` whose ``x`` is the best point
      evaluated and whose ``method`` is ``method``.

    Raises:
      BipedError: for an unknown method or option, ``max_evals < 1``, a
        non-finite ``x0``, a bad seed, or a bad option value.
    """
    spec = _check_method(method)
    if isinstance(max_evals, bool) or not isinstance(max_evals, (int, np.integer)) or max_evals < 1:
        raise BipedError(f"max_evals must be an integer >= 1, got {max_evals!r}")
    x = powell.check_start_point(x0)
    opts = _check_options(spec, options)
    rng = _check_seed(seed)
    evals = Evaluations(fun, fmap=fmap, max_evals=int(max_evals))
    progress = _Progress()
    try:
        success, message = spec.run(evals, x, rng, opts, progress)
    except BudgetExhausted:
        success, message = False, f"max_evals={max_evals} distinct evaluations spent before the method converged"
    return evals.result(nit=progress.nit, success=success, message=message, trace=progress.trace, method=spec.name)


# --------------------------------------------------------------------------- the methods


def _run_powell(evals: Evaluations, x0: np.ndarray, rng: np.random.Generator, opts: dict[str, Any], progress: _Progress) -> tuple[bool, str]:
    del rng  # deterministic
    # The inner run keeps its own ledger over ours; both count the same points,
    # so its maxfev stops it exactly at our budget.
    result = powell.minimize(evals, x0, fmap=evals.map, maxfev=evals.max_evals, **opts)
    progress.nit, progress.trace = result.nit, result.trace
    return result.success, result.message


def _run_scipy(scipy_method: str, native_options: tuple[str, ...]) -> Runner:
    def run(evals: Evaluations, x0: np.ndarray, rng: np.random.Generator, opts: dict[str, Any], progress: _Progress) -> tuple[bool, str]:
        import scipy.optimize

        del rng  # deterministic
        scipy_options = {key: opts[key] for key in native_options if opts.get(key) is not None}
        # Repeated points are free (memoised) but SciPy counts them; give it room
        # and let our ledger enforce max_evals.
        scipy_options["maxfev"] = 10 * evals.max_evals + 1000
        if opts.get("initial_step") is not None:
            step = _check_positive(opts["initial_step"], "initial_step")
            scipy_options["initial_simplex"] = np.vstack([x0, x0 + step * np.eye(x0.size)])

        def count_iteration(intermediate_result: Any) -> None:
            progress.nit += 1

        res = scipy.optimize.minimize(evals, x0, method=scipy_method, options=scipy_options, callback=count_iteration)
        progress.nit = int(getattr(res, "nit", progress.nit))
        return bool(res.success), str(res.message)

    return run


def _run_cma(evals: Evaluations, x0: np.ndarray, rng: np.random.Generator, opts: dict[str, Any], progress: _Progress) -> tuple[bool, str]:
    import cma

    sigma0 = _check_positive(opts["sigma0"], "sigma0")
    cma_options: dict[str, Any] = {
        # pycma draws from `randn`; with a custom one and seed=nan it never
        # touches (or reseeds) the global NumPy state.
        "randn": lambda *shape: rng.standard_normal(shape),
        "seed": np.nan,
        "verbose": -9,
        "verb_disp": 0,
        "verb_log": 0,
    }
    if opts["popsize"] is not None:
        cma_options["popsize"] = _check_int(opts["popsize"], "popsize", minimum=2)
    evals(x0)  # the start is every method's first evaluation
    es = cma.CMAEvolutionStrategy(x0, sigma0, cma_options)
    while not es.stop():
        population = es.ask()
        values = evals.map(population)  # the whole population in one fmap call
        es.tell(population, values)
        progress.nit += 1
        progress.trace.append(Generation(progress.nit, evals.nfev, float(min(values)), float(es.sigma)))
    stop = ", ".join(f"{key}={value}" for key, value in es.stop().items())
    return True, f"CMA-ES stopped: {stop}"


_DISTRIBUTIONS = ("gaussian", "uniform")


def _run_random(evals: Evaluations, x0: np.ndarray, rng: np.random.Generator, opts: dict[str, Any], progress: _Progress) -> tuple[bool, str]:
    distribution = opts["distribution"]
    if distribution not in _DISTRIBUTIONS:
        raise BipedError(f"distribution must be one of {', '.join(_DISTRIBUTIONS)}, got {distribution!r}")
    spread = _check_positive(opts["spread"], "spread")
    batch = _check_int(opts["batch"], "batch", minimum=1)
    evals(x0)
    while evals.remaining > 0:
        k = int(min(batch, evals.remaining))
        if distribution == "gaussian":
            offsets = spread * rng.standard_normal((k, x0.size))
        else:
            offsets = rng.uniform(-spread, spread, size=(k, x0.size))
        values = evals.map(list(x0 + offsets))  # the whole batch in one fmap call
        progress.nit += 1
        progress.trace.append(Generation(progress.nit, evals.nfev, float(min(values)), spread))
    return True, f"random search used its budget of {evals.max_evals} evaluations"


METHODS: dict[str, Method] = {
    m.name: m
    for m in (
        Method(
            "powell",
            "the paper's Powell method with parabolic bracketing line searches (deterministic)",
            {"order": None, "d": 0.1, "min_step": 1e-3, "xtol": 1e-4, "ftol": 1e-6, "maxiter": None},
            _run_powell,
        ),
        Method(
            "scipy-powell",
            "scipy.optimize.minimize(method='Powell'), Brent line searches (deterministic)",
            {"xtol": 1e-4, "ftol": 1e-4, "maxiter": None},
            _run_scipy("Powell", ("xtol", "ftol", "maxiter")),
        ),
        Method(
            "nelder-mead",
            "scipy.optimize.minimize(method='Nelder-Mead'); initial_step: simplex edge (None: SciPy's 5% of x0)",
            {"xatol": 1e-4, "fatol": 1e-4, "adaptive": False, "initial_step": None, "maxiter": None},
            _run_scipy("Nelder-Mead", ("xatol", "fatol", "adaptive", "maxiter")),
        ),
        Method(
            "cma",
            "CMA-ES (pycma, ask/tell); sigma0: initial step size; popsize: None for 4 + 3 ln n",
            {"sigma0": 0.2, "popsize": None},
            _run_cma,
        ),
        Method(
            "random",
            "random search: x0 + spread * N(0, I) ('gaussian') or x0 + U(-spread, spread) ('uniform'), in batches",
            {"distribution": "gaussian", "spread": 0.2, "batch": 10},
            _run_random,
        ),
    )
}
"""Every method :func:`minimize` knows, by name."""


# --------------------------------------------------------------------------- input checks


def _check_method(method: Any) -> Method:
    if not isinstance(method, str) or method not in METHODS:
        raise BipedError(f"unknown method {method!r}; choose one of: {', '.join(METHODS)}")
    return METHODS[method]


def _check_options(spec: Method, options: Mapping[str, Any] | None) -> dict[str, Any]:
    if options is None:
        return dict(spec.options)
    if not isinstance(options, Mapping):
        raise BipedError(f"options must be a mapping of option names to values, got {type(options).__name__}")
    unknown = sorted(set(options) - set(spec.options), key=str)
    if unknown:
        raise BipedError(
            f"unknown option {unknown[0]!r} for method {spec.name!r}; valid options: {', '.join(spec.options)}"
        )
    return {**spec.options, **options}


def _check_seed(seed: Any) -> np.random.Generator:
    if isinstance(seed, np.random.Generator):
        return seed
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise BipedError(f"seed must be an integer >= 0 or a numpy.random.Generator, got {seed!r}")
    return np.random.default_rng(int(seed))


def _check_positive(value: Any, name: str) -> float:
    value = check_finite_number(value, name)
    if value <= 0:
        raise BipedError(f"{name} must be > 0, got {value!r}")
    return value


def _check_int(value: Any, name: str, *, minimum: int) -> int:
    try:
        if isinstance(value, bool):
            raise TypeError
        value = operator.index(value)
    except TypeError:
        raise BipedError(f"{name} must be an integer >= {minimum}, got {value!r}") from None
    if value < minimum:
        raise BipedError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return value
