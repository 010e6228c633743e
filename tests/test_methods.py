"""Tests of the one optimiser front (biped/optimize/methods.py), over every registered method."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.optimize

from _objectives import Recorder
from biped.errors import BipedError
from biped.optimize import METHODS, Result, minimize, powell

X0 = np.array([1.0, -0.5, 0.8, 1.2])
#: The base install's methods, whose contract the budget-hungry tests below check at full budgets; the
#: optional ones (Optuna's samplers, ``extra="bo"``: a GP fit per ask) are checked the same way, at budgets
#: their cost allows, in tests/test_optuna.py.
BASE = [name for name, spec in METHODS.items() if spec.extra is None]


def sphere(v):
    return float(np.sum((np.asarray(v) - 0.3) ** 2))


def rosenbrock(v):
    return float(scipy.optimize.rosen(v))


def same_history(a: Result, b: Result) -> bool:
    return len(a.history) == len(b.history) and all(
        np.array_equal(xa, xb) and fa == fb for (xa, fa), (xb, fb) in zip(a.history, b.history)
    )


@pytest.mark.parametrize("method", sorted(BASE))
def test_every_method_improves_on_the_start_within_its_budget(method):
    fun = Recorder(sphere)
    result = minimize(fun, X0, method=method, max_evals=200, seed=1)
    assert isinstance(result, Result) and result.method == method
    assert result.fun < sphere(X0)
    assert result.nfev == len(result.history) == len(fun.points) <= 200
    np.testing.assert_array_equal(result.history[0][0], X0)  # x0 is always the first evaluation
    assert result.fun == min(f for _, f in result.history)
    assert sphere(result.x) == result.fun


@pytest.mark.parametrize("method", sorted(BASE))
def test_max_evals_is_respected_exactly(method):
    fun = Recorder(rosenbrock)
    result = minimize(fun, X0, method=method, max_evals=37, seed=0)
    assert result.nfev == len(fun.points) == 37
    assert len(set(fun.points)) == 37  # memoised: nothing computed twice
    if method != "random":  # random search has no convergence test: its budget is its stop
        assert not result.success
        assert "37" in result.message


@pytest.mark.parametrize("method", sorted(BASE))
def test_same_seed_gives_the_same_history(method):
    a = minimize(rosenbrock, X0, method=method, max_evals=120, seed=7)
    b = minimize(rosenbrock, X0, method=method, max_evals=120, seed=7)
    assert same_history(a, b)
    assert a.nit == b.nit and a.message == b.message


@pytest.mark.parametrize("method", ["cma", "random"])
def test_random_methods_depend_on_the_seed_only(method):
    a = minimize(rosenbrock, X0, method=method, max_evals=60, seed=1)
    b = minimize(rosenbrock, X0, method=method, max_evals=60, seed=2)
    c = minimize(rosenbrock, X0, method=method, max_evals=60, seed=np.random.default_rng(1))
    assert not same_history(a, b)
    assert same_history(a, c)


@pytest.mark.parametrize("method", ["cma", "random"])
def test_global_numpy_random_state_is_untouched(method):
    np.random.seed(123)
    before = np.random.get_state()[1].copy()
    minimize(sphere, X0, method=method, max_evals=50, seed=0)
    np.testing.assert_array_equal(np.random.get_state()[1], before)


@pytest.mark.parametrize("method", sorted(BASE))
def test_fmap_gives_identical_results(method):
    fun = Recorder(rosenbrock)
    with_fmap = minimize(fun, X0, method=method, max_evals=90, seed=3, fmap=fun.fmap)
    without = minimize(rosenbrock, X0, method=method, max_evals=90, seed=3)
    assert same_history(with_fmap, without)
    assert sum(fun.batches) == with_fmap.nfev


def test_cma_hands_whole_populations_to_fmap():
    fun = Recorder(sphere)
    result = minimize(fun, X0, method="cma", max_evals=50, seed=0, fmap=fun.fmap, options={"popsize": 6})
    # x0 alone, then generations of 6, the last one cut to the budget.
    assert fun.batches == [1, 6, 6, 6, 6, 6, 6, 6, 6, 1]
    assert result.nfev == 50 and result.nit == 8
    assert [g.nfev for g in result.trace] == [1 + 6 * k for k in range(1, 9)]


def test_random_search_hands_whole_batches_to_fmap_and_samples_around_x0():
    fun = Recorder(sphere)
    result = minimize(
        fun, X0, method="random", max_evals=30, seed=0, fmap=fun.fmap,
        options={"batch": 8, "distribution": "uniform", "spread": 0.25},
    )
    assert fun.batches == [1, 8, 8, 8, 5]
    assert result.success and result.nit == 4
    offsets = np.array([x for x, _ in result.history[1:]]) - X0
    assert np.all(np.abs(offsets) <= 0.25)


def test_the_front_runs_the_papers_powell_unchanged():
    front = minimize(rosenbrock, X0, method="powell", max_evals=5000, options={"order": [3, 2, 1, 0]})
    direct = powell.minimize(rosenbrock, X0, order=[3, 2, 1, 0], max_evals=5000)
    assert same_history(front, direct)
    assert front.success == direct.success and front.nit == direct.nit
    assert any(isinstance(r, powell.Iteration) for r in front.trace)


def test_scipy_powell_matches_scipy_itself_when_the_budget_is_ample():
    ours = minimize(rosenbrock, X0, method="scipy-powell", max_evals=100_000)
    theirs = scipy.optimize.minimize(rosenbrock, X0, method="Powell")
    assert ours.success
    assert ours.fun == pytest.approx(theirs.fun, abs=1e-12)
    assert ours.nfev <= theirs.nfev  # SciPy counts repeated points too


def test_nan_counts_as_infinity():
    def fun(v):
        return float("nan") if v[0] > 1.05 else sphere(v)

    for method in BASE:
        result = minimize(fun, X0, method=method, max_evals=80, seed=0)
        values = [f for _, f in result.history]
        assert not any(np.isnan(values)), method
        assert np.isfinite(result.fun), method


@pytest.mark.parametrize(
    "kwargs, words",
    [
        (dict(method="bfgs"), "powell, scipy-powell, nelder-mead, cma, random"),
        (dict(method="bfgs"), "'bfgs'"),
        (dict(max_evals=0), "max_evals"),
        (dict(max_evals=-3), "-3"),
        (dict(max_evals=2.5), "2.5"),
        (dict(x0=[1.0, float("nan")]), "nan"),
        (dict(options={"sigma": 0.3}, method="cma"), "valid options: sigma0, popsize"),
        (dict(options={"sigma0": -1.0}, method="cma"), "sigma0"),
        (dict(options={"popsize": 1}, method="cma"), "popsize"),
        (dict(options={"distribution": "cauchy"}, method="random"), "gaussian, uniform"),
        (dict(options={"d": 2.0}, method="powell"), "d must be in (0, 1)"),
        (dict(options={"d": True}, method="powell"), "option 'd' of method 'powell' must be a number, got True"),
        (dict(options={"d": "0.1"}, method="powell"), "option 'd' of method 'powell' must be a number, got '0.1'"),
        (dict(options={"initial_step": 0.0}, method="nelder-mead"), "initial_step"),
        (dict(seed=-1), "seed"),
        (dict(options=[("d", 0.1)]), "mapping"),
    ],
)
def test_bad_inputs_raise_biped_error_naming_the_value(kwargs, words):
    args = dict(x0=X0, method="random", max_evals=10) | kwargs
    with pytest.raises(BipedError) as raised:
        minimize(sphere, args.pop("x0"), **args)
    message = str(raised.value)
    assert words in message and "\n" not in message


def test_registry_documents_every_method():
    assert list(METHODS) == ["powell", "scipy-powell", "nelder-mead", "cma", "random", "optuna-gp", "optuna-tpe"]
    assert BASE == ["powell", "scipy-powell", "nelder-mead", "cma", "random"]
    for name, spec in METHODS.items():
        assert spec.name == name and spec.summary and isinstance(dict(spec.options), dict)


@pytest.mark.parametrize("bipop", [False, True])
def test_cma_restarts_grow_the_population_and_are_reproducible(bipop):
    def rastrigin(v):
        v = np.asarray(v)
        return float(10 * v.size + np.sum(v * v - 10 * np.cos(2 * np.pi * v)))

    options = {"sigma0": 0.5, "popsize": 6, "restarts": 3, "bipop": bipop}
    a = minimize(rastrigin, X0, method="cma", max_evals=3000, seed=5, options=options)
    b = minimize(rastrigin, X0, method="cma", max_evals=3000, seed=5, options=options)
    assert same_history(a, b)
    sizes = [g.nfev - prev.nfev for prev, g in zip(a.trace, a.trace[1:])]
    # the budget ends the third strategy: IPOP doubled twice, BIPOP doubled once and went back to small
    assert populations(a) == ([6, 12, 24] if not bipop else [6, 12, 6])
    single = minimize(rastrigin, X0, method="cma", max_evals=3000, seed=5, options={"sigma0": 0.5, "popsize": 6})
    assert a.nfev > single.nfev and a.fun <= single.fun
    assert a.nfev == 3000 and a.message.startswith("max_evals=3000")
    first_large = sizes.index(12)
    assert (min(sizes[first_large:]) < 12) == bipop  # BIPOP goes back to small populations, IPOP never


def populations(result: Result) -> list[int]:
    """The population sizes of ``result``'s generations, one entry per run of equal sizes."""
    sizes = np.diff([1] + [g.nfev for g in result.trace])  # the first evaluation is x0 alone
    return [int(s) for i, s in enumerate(sizes) if i == 0 or s != sizes[i - 1]]


@pytest.mark.parametrize(
    "options, sizes, restarts",
    [
        ({"popsize": 6, "restarts": 0}, [6], ""),
        ({"popsize": 6, "restarts": 1}, [6, 12], " after 1 restart"),
        ({"popsize": 6, "restarts": 3}, [6, 12, 24, 48], " after 3 restarts"),  # IPOP: doubled each time
        ({"restarts": 2}, [8, 16, 32], " after 2 restarts"),  # pycma's 4 + int(3 ln 4) = 8, doubled
        # BIPOP: a large restart first; then small ones (popsize0 (12 / 12)^(u^2) = 6) while they spent less
        ({"popsize": 6, "restarts": 3, "bipop": True}, [6, 12, 6], " after 3 restarts"),
    ],
)
def test_cma_restarts_exactly_as_many_times_as_asked(options, sizes, restarts):
    """With budget to spare, CMA-ES runs restarts + 1 strategies, each stopping by its own tests."""
    result = minimize(sphere, X0, method="cma", max_evals=50_000, seed=5, options={"sigma0": 0.5, **options})
    assert populations(result) == sizes
    assert result.success and result.nfev < 50_000
    assert result.message.startswith(f"CMA-ES stopped{restarts}: ")


@pytest.mark.parametrize("restart_from", ["start", "best"])
def test_a_cma_restart_is_centred_on_x0_or_on_the_best_point(restart_from):
    seen = []

    def recorded(v):
        seen.append(np.array(v, dtype=float))
        return sphere(v)

    options = {"sigma0": 0.5, "popsize": 6, "restarts": 1, "restart_from": restart_from}
    result = minimize(recorded, X0, method="cma", max_evals=50_000, seed=5, options=options)
    sizes = np.diff([1] + [g.nfev for g in result.trace])
    first_restarted = int(np.flatnonzero(sizes == 12)[0])  # the restart's first generation: 12 points
    begin = 1 + int(sizes[:first_restarted].sum())
    centre = np.mean(seen[begin : begin + 12], axis=0)
    minimum = np.full(4, 0.3)  # where the first strategy converged: the best point so far
    target, other = (X0, minimum) if restart_from == "start" else (minimum, X0)
    assert np.linalg.norm(centre - target) < 0.5 < np.linalg.norm(centre - other)  # |X0 - minimum| = 1.48


# --------------------------------------------------------------------------- the registry, iterated


@pytest.mark.parametrize("method", BASE)
def test_every_method_gives_the_same_20_evaluations_through_serial_and_process_executors(method):
    """dm_control style: everything registered runs ask/tell through the evaluators, bit for bit alike."""
    from biped.evaluate.registry import make_evaluator
    from biped.optimize import loop
    from biped.optimize.methods import make_optimizer

    runs = {}
    for kind, workers in (("serial", 1), ("process", 2)):
        with make_evaluator(kind, scipy.optimize.rosen, workers=workers) as evaluator:
            optimizer = make_optimizer(method, X0, max_evals=20, seed=4)
            runs[kind] = loop.run(optimizer, evaluator.map, max_evals=20, workers=evaluator.workers,
                                  submit=evaluator.submit)  # fmt: skip
    serial, process = runs["serial"], runs["process"]
    assert serial.nfev == process.nfev == 20
    assert same_history(serial, process)
    assert (serial.x.tobytes(), serial.fun, serial.nit, serial.message) == (
        process.x.tobytes(), process.fun, process.nit, process.message)  # fmt: skip


@pytest.mark.parametrize("method", list(METHODS))
def test_every_method_declares_its_constants_once_with_unit_and_meaning(method):
    import dataclasses

    from biped.settings import describe

    spec = METHODS[method]
    rows = list(describe(spec.params))
    assert spec.options == {row.name: row.default for row in rows}  # the registry reads the dataclass
    for row in rows:
        assert row.doc.endswith("."), (method, row.name)
        assert isinstance(row.unit, str) and (row.unit or row.default is None or isinstance(row.default, (bool, str, int)))
    params = spec.params()
    with pytest.raises(dataclasses.FrozenInstanceError):
        setattr(params, rows[0].name, rows[0].default)
    # an instance passes through unchanged; options go over the defaults; an unknown one is named
    from biped.optimize.methods import make_optimizer, params as method_params

    assert method_params(spec, params) is params
    assert method_params(spec, None) == params
    with pytest.raises(BipedError, match=f"unknown option 'nope' for method '{method}'; valid options: {rows[0].name}"):
        method_params(spec, {"nope": 1})
    if spec.extra is not None:  # an optional install: built only where it is installed (CI installs every extra)
        from biped.optimize.optuna_methods import INSTALL, REQUIRES

        for module in REQUIRES["gp" if method == "optuna-gp" else "tpe"]:
            pytest.importorskip(module, reason=f"the {spec.extra} extra is not installed ({INSTALL})")
    make_optimizer(method, X0, max_evals=5, options=params).close()


def test_a_registered_method_is_known_to_minimize_and_a_name_is_registered_once():
    import dataclasses

    from biped.optimize.methods import Method, register
    from biped.optimize.population import RandomSearch, RandomSearchParams

    @dataclasses.dataclass(frozen=True)
    class NoDefault:
        spread: float

    spec = Method("random-wide", "random search, twice the spread", RandomSearchParams,
                  lambda x0, rng, p, max_evals: RandomSearch(x0, rng, max_evals=max_evals, params=p), False)  # fmt: skip
    try:
        register(spec)
        ours = minimize(sphere, X0, method="random-wide", max_evals=30, seed=2, options={"spread": 0.4})
        theirs = minimize(sphere, X0, method="random", max_evals=30, seed=2, options={"spread": 0.4})
        assert same_history(ours, theirs) and ours.method == "random-wide"
        with pytest.raises(BipedError, match="registered already"):
            register(spec)
    finally:
        METHODS.pop("random-wide", None)
    with pytest.raises(BipedError, match="a default for every field"):
        register(dataclasses.replace(spec, params=NoDefault))
    assert "random-wide" not in METHODS


@pytest.mark.parametrize("kwargs, name", [(dict(fun=None), "fun"), (dict(fun="x"), "fun"), (dict(fmap={}), "fmap"),
                                          (dict(fmap=0), "fmap"), (dict(callback="x"), "callback")])
def test_minimize_of_a_function_that_is_not_one_is_refused_before_the_run(kwargs, name):
    # fun=None was "'NoneType' object is not callable" mid-run; fmap={} was taken as no fmap (hostile api3, s14)
    args = dict(fun=lambda x: float(np.sum(x**2)), x0=np.zeros(2), method="powell", max_evals=5) | kwargs
    with pytest.raises(BipedError, match=f"minimize's {name} must be a function"):
        minimize(**args)


@pytest.mark.parametrize("method", ["powell", None, {}])
def test_register_of_no_method_is_one_line(method):
    # register("powell") was AttributeError: 'str' object has no attribute 'name' (hostile api3, s14)
    from biped.optimize import register

    with pytest.raises(BipedError, match="register takes a biped.optimize.Method"):
        register(method)


@pytest.mark.parametrize("name", [*sorted(BASE), "optuna-tpe", "optuna-gp"])
def test_a_methods_deterministic_flag_says_whether_its_seed_matters(name):
    """What ``biped compare`` reads to run a deterministic method once: seeds 0 and 1 give the same points
    exactly when the flag says so (Optuna's samplers, an optional extra, draw their start-up points from the seed:
    3 evaluations are start-up points only, no model fitted)."""
    if METHODS[name].extra is not None:
        pytest.importorskip("optuna")
        pytest.importorskip("torch")
    budget = 12 if METHODS[name].extra is None else 3
    runs = [minimize(sphere, X0, method=name, max_evals=budget, seed=s) for s in (0, 1)]
    same = [tuple(x) for x, _ in runs[0].history] == [tuple(x) for x, _ in runs[1].history]
    assert same == METHODS[name].deterministic


def test_register_returns_the_method_it_registered(monkeypatch):
    from biped.optimize.methods import Method, register
    from biped.optimize.population import RandomSearch, RandomSearchParams

    monkeypatch.setattr("biped.optimize.methods.METHODS", dict(METHODS))  # the registry as it was, after the test
    spec = Method("random-again", "random search", RandomSearchParams,
                  lambda x0, rng, p, max_evals: RandomSearch(x0, rng, max_evals=max_evals, params=p), False)  # fmt: skip
    assert register(spec) is spec


def test_the_seed_defaults_to_0():
    """minimize and make_optimizer without a seed are seed 0 (a random method's run repeats without one)."""
    from biped.optimize.methods import make_optimizer

    runs = [minimize(sphere, X0, method="random", max_evals=12, **kwargs) for kwargs in ({}, {"seed": 0})]
    assert [tuple(x) for x, _ in runs[0].history] == [tuple(x) for x, _ in runs[1].history]
    asked = []
    for kwargs in ({}, {"seed": 0}):
        search = make_optimizer("random", X0, max_evals=12, **kwargs)
        search.tell(search.ask(), [1.0])
        asked.append(np.array(search.ask()))
    assert np.array_equal(*asked)
