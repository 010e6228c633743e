"""Tests of the paper's Powell method (biped/optimize/powell.py)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.optimize

from biped.errors import BipedError
from biped.optimize import powell
from biped.optimize.result import Result, best_so_far


def fig3(v):
    """The paper's Fig. 3-b function, minimum 0 at (0, 0)."""
    return v[0] ** 2 + v[1] ** 2 + (v[0] - v[1]) ** 2


def rosenbrock(v):
    return float(scipy.optimize.rosen(v))


class Counting:
    """An objective that remembers every point it was called with."""

    def __init__(self, fun):
        self.fun = fun
        self.calls: list[np.ndarray] = []

    def __call__(self, x):
        self.calls.append(np.array(x, dtype=float))
        return self.fun(x)


def line_searches(result):
    return [r for r in result.trace if isinstance(r, powell.LineSearch)]


def iterations(result):
    return [r for r in result.trace if isinstance(r, powell.Iteration)]


@pytest.mark.parametrize("x0", [(-2.0, 1.5), (2.0, 1.0), (1.0, 2.0)])
def test_fig3_function_reaches_the_minimum_in_about_scipys_evaluations(x0):
    ours = powell.minimize(fig3, x0)
    theirs = scipy.optimize.minimize(fig3, x0, method="Powell")
    assert ours.success, ours.message
    np.testing.assert_allclose(ours.x, [0.0, 0.0], atol=1e-6)
    assert ours.fun < 1e-12
    assert ours.nfev <= 2 * theirs.nfev


@pytest.mark.parametrize("x0", [[-1.2, 1.0], [-1.2, 1.0, -1.2, 1.0, -1.2]], ids=["2-D", "5-D"])
def test_rosenbrock_reaches_the_minimum_like_scipy(x0):
    ours = powell.minimize(rosenbrock, x0)
    theirs = scipy.optimize.minimize(rosenbrock, x0, method="Powell")
    assert ours.success, ours.message
    assert ours.fun < 1e-6
    assert theirs.fun < 1e-6  # the comparison is fair: both get there
    assert ours.nfev <= 2 * theirs.nfev
    np.testing.assert_allclose(ours.x, np.ones(len(x0)), atol=1e-3)


def test_tighter_xtol_gets_closer_on_rosenbrock():
    loose = powell.minimize(rosenbrock, [-1.2, 1.0, -1.2, 1.0, -1.2])
    tight = powell.minimize(rosenbrock, [-1.2, 1.0, -1.2, 1.0, -1.2], xtol=1e-7)
    assert tight.fun < 1e-10
    assert tight.fun <= loose.fun


def test_order_is_honoured_by_the_first_line_search():
    fun = Counting(lambda v: float(np.sum((np.asarray(v) - [1.0, 2.0, 3.0]) ** 2)))
    x0 = np.array([0.5, 0.5, 0.5])
    result = powell.minimize(fun, x0, order=[2, 0, 1])
    first = line_searches(result)[0]
    np.testing.assert_array_equal(first.direction, [0.0, 0.0, 1.0])
    # Every point of the first line search differs from x0 in coordinate 2 only.
    for x, _ in result.history[1 : 1 + first.nfev]:
        np.testing.assert_array_equal(x[[0, 1]], x0[[0, 1]])
    assert first.x_min[2] == pytest.approx(3.0, abs=1e-6)
    second = line_searches(result)[1]
    np.testing.assert_array_equal(second.direction, [1.0, 0.0, 0.0])


def test_direction_replacement_happens_on_fig3_from_the_third_line_search():
    result = powell.minimize(fig3, (2.0, 1.0))
    first = iterations(result)[0]
    assert first.fe is not None and first.fe < first.f0
    assert first.replaced == 0  # the horizontal unit vector is dropped
    third = line_searches(result)[2]
    assert third.index == -1
    net = (first.pn - first.p0) / np.linalg.norm(first.pn - first.p0)
    np.testing.assert_allclose(third.direction, net)
    np.testing.assert_allclose(first.directions, [[0.0, 1.0], net])


def test_direction_replacement_on_fig3_after_a_zigzag():
    result = powell.minimize(fig3, (-2.0, 1.5))
    replaced = [it.replaced for it in iterations(result)]
    assert replaced[0] is None  # the replacement test fails in the first iteration
    assert replaced[1] == 0


def test_replacement_rule_is_numerical_recipes():
    # Largest decrease Delta = 4.5, f0 = 6, fN = 0.375, fE = 1.5: replace.
    assert powell._replacement_pays(6.0, 0.375, 1.5, 4.5)
    # f_E < f_0, but barely, and the curvature along P_N - P_0 is large: keep the set.
    assert not powell._replacement_pays(10.0, 1.0, 9.0, 5.0)


def test_no_point_is_evaluated_twice():
    fun = Counting(rosenbrock)
    result = powell.minimize(fun, [-1.2, 1.0])
    keys = [x.tobytes() for x in fun.calls]
    assert len(keys) == len(set(keys)) == result.nfev == len(result.history)


def test_fmap_gives_identical_results_and_gets_batches():
    batches: list[int] = []

    def fmap(points):
        batches.append(len(points))
        return [rosenbrock(p) for p in points]

    serial = powell.minimize(rosenbrock, [-1.2, 1.0, 0.5])
    batched = powell.minimize(rosenbrock, [-1.2, 1.0, 0.5], fmap=fmap)
    assert batched.nfev == serial.nfev and batched.nit == serial.nit
    np.testing.assert_array_equal(batched.x, serial.x)
    assert [f for _, f in batched.history] == [f for _, f in serial.history]
    for (xa, _), (xb, _) in zip(batched.history, serial.history):
        np.testing.assert_array_equal(xa, xb)
    assert sum(batches) == batched.nfev
    assert max(batches) == 2  # x0 and x2 of every new bracket together
    assert batches.count(2) >= len(line_searches(batched)) - 1


def test_maxfev_is_respected():
    fun = Counting(rosenbrock)
    result = powell.minimize(fun, [-1.2, 1.0], max_evals=17)
    assert result.nfev == len(fun.calls) == 17
    assert not result.success
    assert "max_evals=17" in result.message
    assert result.fun == min(f for _, f in result.history)


def test_maxiter_is_respected():
    result = powell.minimize(rosenbrock, [-1.2, 1.0], maxiter=2)
    assert result.nit == 2 and not result.success and "maxiter=2" in result.message


def test_callback_sees_every_batch_and_can_stop():
    seen: list[Result] = []

    def callback(intermediate):
        seen.append(intermediate)
        return len(seen) == 12

    full = powell.minimize(rosenbrock, [-1.2, 1.0])
    result = powell.minimize(rosenbrock, [-1.2, 1.0], callback=callback)
    assert len(seen) == 12
    assert not result.success and "callback" in result.message
    nfevs = [s.nfev for s in seen]
    assert nfevs == sorted(set(nfevs)) and nfevs[0] == 1  # one batch each: x0 first
    assert result.nfev == nfevs[-1]
    assert all(s.fun == min(f for _, f in full.history[: s.nfev]) for s in seen)  # the best so far
    assert isinstance(seen[-1].trace[-1], powell.LineSearch)  # line searches are in the trace as they end


def test_line_search_on_a_parabola_hits_the_vertex_with_the_first_fit():
    result = powell.minimize(lambda v: (v[0] - 0.7) ** 2 + 1.0, [2.0])
    first = line_searches(result)[0]
    assert first.steps[0].rule == "parabola"
    assert first.steps[0].trial + 2.0 == pytest.approx(0.7, abs=1e-12)
    assert result.x[0] == pytest.approx(0.7, abs=1e-12)
    # Every contraction bracket keeps the paper's conditions.
    for bracket in first.brackets:
        if bracket.stage == "contract":
            assert bracket.t[0] < bracket.t[1] < bracket.t[2]
            assert bracket.f[1] <= min(bracket.f[0], bracket.f[2])
    assert first.brackets[-1].width <= first.tol


def test_fit_parabola_matches_numpy_polyfit():
    t, f = (-0.3, 0.1, 0.9), (2.0, 0.5, 1.7)
    np.testing.assert_allclose(powell.fit_parabola(t, f), np.polyfit(t, f, 2), rtol=1e-12)


def test_dx_is_d_times_the_coordinate_and_min_step_where_it_is_zero():
    result = powell.minimize(lambda v: (v[0] - 1.0) ** 2 + (v[1] - 1.0) ** 2, [3.0, 0.0], d=0.2, min_step=0.05)
    first, second = line_searches(result)[:2]
    assert first.dx == pytest.approx(0.6)
    assert second.dx == pytest.approx(0.05)
    np.testing.assert_allclose(first.brackets[0].t, [-0.6, 0.0, 0.6])


def test_flat_objective_stays_put():
    result = powell.minimize(lambda v: 1.0, [0.3, -0.2])
    assert result.success
    np.testing.assert_array_equal(result.x, [0.3, -0.2])
    assert all(s.message.startswith("flat") for s in line_searches(result))
    assert result.nfev == 5  # x0 and x0 -/+ dx along each direction


def test_unbounded_line_search_expansion_is_capped():
    result = powell.minimize(lambda v: -v[0], [1.0], max_evals=200)
    first = line_searches(result)[0]
    assert first.message.startswith("no bracket")
    assert len(first.brackets) == powell.MAX_EXPANSIONS + 1
    assert result.nfev <= 200 and not result.success


def test_nan_counts_as_infinity():
    def fun(v):
        return float(v[0] ** 2) if abs(v[0]) < 2.5 else float("nan")

    result = powell.minimize(fun, [2.0], d=0.5)
    assert result.x[0] == pytest.approx(0.0, abs=1e-6)
    assert all(not np.isnan(f) for _, f in result.history)


def test_history_starts_at_x0_and_best_so_far_is_monotone():
    result = powell.minimize(rosenbrock, [-1.2, 1.0])
    np.testing.assert_array_equal(result.history[0][0], [-1.2, 1.0])
    best = result.best_so_far()
    assert best.shape == (result.nfev,)
    assert np.all(np.diff(best) <= 0) and best[-1] == result.fun
    np.testing.assert_array_equal(best_so_far([3.0, 1.0, 2.0, 0.5]), [3.0, 1.0, 1.0, 0.5])


@pytest.mark.parametrize(
    "kwargs, words",
    [
        (dict(x0=[1.0, float("nan")]), "x0"),
        (dict(x0=[1.0, float("inf")]), "inf"),
        (dict(x0=[]), "x0"),
        (dict(d=1.0), "d must be in (0, 1)"),
        (dict(d=0.0), "got 0.0"),
        (dict(order=[0, 0]), "[0, 0]"),
        (dict(order=[0, 2]), "permutation"),
        (dict(order=[0]), "permutation"),
        (dict(max_evals=0), "max_evals"),
        (dict(maxiter=0), "maxiter"),
        (dict(min_step=-1.0), "min_step"),
        (dict(xtol=0.0), "xtol"),
        (dict(dx=0.1), "unknown option 'dx' for method 'powell'; valid options: order, d, min_step, xtol, ftol, maxiter"),
        (dict(ftol=-1.0), "ftol must be >= 0"),
    ],
)
def test_bad_inputs_raise_biped_error_naming_the_value(kwargs, words):
    args = dict(x0=[1.0, 2.0]) | kwargs
    with pytest.raises(BipedError) as raised:
        powell.minimize(fig3, args.pop("x0"), **args)
    message = str(raised.value)
    assert words in message and "\n" not in message


def test_evaluating_ahead_with_idle_workers_changes_nothing_but_the_rounds():
    from biped.optimize import loop

    rounds = {}

    def counted(key):
        def evaluate(points):
            rounds[key] = rounds.get(key, 0) + 1
            return [rosenbrock(p) for p in points]

        return evaluate

    x0 = [-1.2, 1.0, 0.5]
    plain = loop.run(powell.Powell(x0), counted(1), max_evals=3000)
    ahead = loop.run(powell.Powell(x0), counted(2), max_evals=3000, workers=2)
    assert [(x.tobytes(), f) for x, f in plain.history] == [(x.tobytes(), f) for x, f in ahead.history]
    assert plain.message == ahead.message and plain.nit == ahead.nit
    assert ahead.ahead[1] > 0 and rounds[2] < rounds[1]  # some guesses were right, so fewer rounds


# --- the trace's own arithmetic and the stopping rule (pinned after a mutation sample) ---------


def _rough(v):
    """Rosenbrock with a ripple: brackets whose parabola opens downwards happen."""
    return rosenbrock(v) + 0.01 * float(np.sin(40.0 * np.asarray(v)).sum())


@pytest.mark.parametrize("ftol", [powell.PowellParams().ftol, 0.1])  # 0.1: it stops on a decrease, not on none
def test_the_run_stops_at_the_first_iteration_whose_decrease_is_within_ftol(ftol):
    """Section V: 'until the difference of function value between two successive iterations is less than a threshold'."""
    result = powell.minimize(rosenbrock, [-1.2, 1.0], ftol=ftol)

    def within(it):
        return it.fn >= it.f0 or 2.0 * (it.f0 - it.fn) <= ftol * (abs(it.f0) + abs(it.fn)) + powell._TINY

    its = iterations(result)
    assert len(its) >= 2 and within(its[-1]) and not any(within(it) for it in its[:-1])
    assert result.message.startswith("converged: the last iteration lowered f by")


def test_every_line_search_ends_at_its_own_point_and_each_parabola_step_tries_its_vertex():
    result = powell.minimize(_rough, [-1.2, 1.0, 0.5])
    searches = line_searches(result)
    for ls in searches:
        np.testing.assert_array_equal(ls.point(ls.t_min), ls.start + ls.t_min * ls.direction)
        np.testing.assert_allclose(ls.point(ls.t_min), ls.x_min, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(ls.point(np.array([0.0, ls.t_min])), [ls.start, ls.point(ls.t_min)])
    steps = [step for ls in searches for step in ls.steps]
    assert {step.rule for step in steps} >= {"parabola", "probe"}
    for step in steps:
        a, b, _ = step.coefficients
        assert a > 0 and step.vertex == -b / (2.0 * a)  # a bracket (x1 below both ends) opens upwards
        bracket = step.bracket.t
        assert bracket[0] < step.trial < bracket[2]
        if step.rule == "parabola":
            assert step.trial == step.vertex


def _asks_with_their_speculation(fun, x0):
    """Drives Powell by ask/tell as biped.optimize.loop does; each asked batch with what speculate(4) said,
    while the batch before it was being evaluated, and the kind of its first point read from the trace."""
    opt = powell.Powell(np.array(x0, dtype=float))
    asks, guess = [], []
    while not opt.stop():
        points = opt.ask()
        if guess:
            asks.append((points, any(np.array_equal(points[0], g) for g in guess)))
        guess = opt.speculate(4)
        opt.tell(points, [fun(p) for p in points])
    kind = {}
    for record in opt.trace:
        if isinstance(record, powell.LineSearch):
            for bracket in record.brackets:
                for t in bracket.t:
                    kind.setdefault(record.point(t).tobytes(), bracket.stage)
            for step in record.steps:
                kind[record.point(step.trial).tobytes()] = step.rule
        elif record.fe is not None:
            kind.setdefault((2.0 * record.pn - record.p0).tobytes(), "extrapolated")
    return [(kind.get(points[0].tobytes(), "?"), len(points), hit) for points, hit in asks]


@pytest.mark.parametrize("fun, x0", [(fig3, (-2.0, 1.5)), (rosenbrock, [-1.2, 1.0, -1.2]), (_rough, [-1.2, 1.0, 0.5])],
                         ids=["fig3", "rosenbrock-3D", "rippled"])  # fmt: skip
def test_speculate_names_every_point_that_does_not_depend_on_the_pending_value_and_never_a_vertex(fun, x0):
    """speculate's contract (its docstring): the probe, the expansion, the next line search's start and
    2 P_N - P_0 are guessed; a parabola vertex depends on the value and is never guessed."""
    asks = _asks_with_their_speculation(fun, x0)
    kinds = {k for k, _, _ in asks}
    assert {"parabola", "probe", "start"} <= kinds and "?" not in kinds
    for kind, size, hit in asks:
        if kind in ("probe", "expand", "extrapolated", "golden"):
            assert hit, kind
        if kind == "parabola":
            assert not hit
    starts = [hit for kind, size, hit in asks if kind == "start"]
    assert all(size == 2 for kind, size, _ in asks if kind == "start")  # x1 - dx and x1 + dx together
    # a line search's start is guessed when the bracket before it closes either way (measured: 3 of 4, 56 of 63 and
    # 51 of 60 here); one that opens after a parabola vertex is not
    assert sum(starts) >= 0.75 * len(starts)


def test_each_expansion_grows_the_bracket_by_the_golden_ratio_downhill_either_way():
    """Numerical Recipes' mnbrak: x2' = x2 + phi (x2 - x1), phi = (1 + sqrt 5) / 2; a golden-section step is 2 - phi."""
    phi = (1 + 5**0.5) / 2
    assert powell.GOLDEN_RATIO == pytest.approx(phi, rel=1e-15) and powell.GOLDEN_SECTION == pytest.approx(2 - phi, rel=1e-15)
    for sign in (1.0, -1.0):  # f = -x: downhill forward; f = x: downhill backward
        result = powell.minimize(lambda v: -sign * v[0], [1.0], max_evals=40)
        expand = [b for b in line_searches(result)[0].brackets if b.stage == "expand"]
        assert len(expand) >= 5
        for b in expand:
            t0, t1, t2 = b.t
            inner, outer = (t1 - t0, t2 - t1) if sign > 0 else (t2 - t1, t1 - t0)
            assert outer == pytest.approx(phi * inner, rel=1e-12)


def test_ties_for_the_biggest_decrease_go_to_the_first_direction_and_maxiter_defaults_to_1000_n():
    """At the minimum every line search lowers f by 0: the biggest decrease is the first direction's (NR's strict >)."""
    result = powell.minimize(lambda v: v[0] ** 2 + v[1] ** 2 + v[2] ** 2, [0.0, 0.0, 0.0], min_step=0.1)
    (first,) = iterations(result)
    assert (first.biggest, first.biggest_decrease) == (0, 0.0)
    assert powell.Powell([0.0, 0.0, 0.0])._maxiter == 3000  # PowellParams.maxiter None: 1000 n, as its doc says


def test_a_start_bracket_equal_on_two_points_only_is_not_flat_and_expands_downhill():
    """f(x1 - dx) < f(x1) = f(x1 + dx) (a step down to the left) and f(x1 - dx) = f(x1 + dx) < f(x1) (a peak):
    neither is flat (only all three equal is), so the search expands to the plateau at -1."""
    for fun, side in ((lambda v: max(min(v[0], 0.0), -1.0), -1.0), (lambda v: max(-abs(v[0]), -1.0), 1.0)):
        result = powell.minimize(fun, [0.0])
        first = line_searches(result)[0]
        assert first.brackets[1].stage == "expand" and not first.message.startswith("flat")
        assert result.fun == -1.0 and side * result.x[0] >= 1.0


def test_a_vertex_that_is_not_finite_takes_a_golden_section_step_of_the_larger_interval_and_it_is_guessed():
    """f infinite left of 0.3 (so an infinite parabola): from 1.0 the search takes golden-section points
    t1 + 0.382 (t2 - t1) or t1 - 0.382 (t1 - t0), on both sides; speculate guessed each one that followed a
    parabola step's trial (its contract), i.e. all but the first, which follows the expansion's last point."""

    def fun(v):
        return (v[0] - 0.37) ** 2 if v[0] > 0.3 else float("inf")

    result = powell.minimize(fun, [1.0])
    golden = [s for ls in line_searches(result) for s in ls.steps if s.rule == "golden"]
    sides = []
    for step in golden:
        t0, t1, t2 = step.bracket.t
        right = t2 - t1 > t1 - t0
        sides.append(right)
        expected = t1 + powell.GOLDEN_SECTION * (t2 - t1) if right else t1 - powell.GOLDEN_SECTION * (t1 - t0)
        assert step.trial == pytest.approx(expected, rel=1e-12, abs=1e-15) and t0 < step.trial < t2
    assert len(golden) == 3 and set(sides[1:]) == {True, False} and result.x[0] == pytest.approx(0.37, abs=1e-6)
    asks = _asks_with_their_speculation(fun, [1.0])
    assert [hit for kind, _, hit in asks if kind == "golden"] == [False, True, True]


def test_a_start_bracket_tied_on_one_side_is_a_bracket_either_side():
    """f(x1) below one end and equal to the other is a bracket (the paper's conditions, ties allowed on one
    side): the search contracts at once, with no expansion, for f = max(-x, 0) and f = max(x, 0) from 0."""
    for fun in (lambda v: max(-v[0], 0.0), lambda v: max(v[0], 0.0)):
        first = line_searches(powell.minimize(fun, [0.0]))[0]
        assert [b.stage for b in first.brackets[:2]] == ["start", "contract"]
        assert first.message.startswith("bracket below tol") and first.f_min == 0.0


def test_a_start_point_of_an_integer_beyond_the_float_range_is_one_line():
    # np.array(10**400, dtype=float) raised OverflowError (hostile api3, s14: make_optimizer and minimize's x0)
    with pytest.raises(BipedError, match="x0 must be a 1-D array of numbers"):
        powell.check_start_point(10**400)
    with pytest.raises(BipedError, match="x0 must be a 1-D array of numbers"):
        powell.check_start_point([1.0, 10**400])
