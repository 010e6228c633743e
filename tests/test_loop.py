"""Tests of the one optimisation loop (biped/optimize/loop.py) and the ask/tell shape (base.py)."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from biped.errors import BipedError
from biped.optimize import loop
from biped.optimize.base import Optimizer
from biped.optimize.methods import METHODS, make_optimizer


def sphere(v):
    return float(np.sum((np.asarray(v) - 0.3) ** 2))


class Scripted(Optimizer):
    """Asks a fixed list of batches, remembers what it was told, and can say what comes next."""

    name = "scripted"

    def __init__(self, batches, *, hint=False):
        super().__init__()
        self.batches = [[np.array(p, dtype=float) for p in b] for b in batches]
        self.told: list[tuple[list, list, list]] = []
        self.hint = hint
        self.closed = 0

    def ask(self):
        return self.batches[len(self.told)]

    def tell(self, points, values, records=None):
        self.told.append((list(points), list(values), list(records)))

    def stop(self):
        if len(self.told) == len(self.batches):
            self.success, self.message = True, "script done"
            return True
        return False

    def speculate(self, n):
        if not self.hint:
            return []
        later = [p for b in self.batches[len(self.told) + 1 :] for p in b]
        return ([np.array([99.0])] + later)[:n]  # a wrong guess first, then the right ones

    def close(self):
        self.closed += 1


class Counter:
    """A batch evaluation that counts its calls and items."""

    def __init__(self, fun=lambda p: float(p[0])):
        self.fun, self.items, self.calls = fun, [], 0

    def __call__(self, items):
        self.calls += 1
        self.items += [np.asarray(i).tobytes() for i in items]
        return [self.fun(np.asarray(i)) for i in items]


def test_every_point_is_evaluated_once_and_told_in_order():
    opt = Scripted([[[1.0]], [[2.0], [1.0], [3.0]], [[-0.0], [0.0]]])
    ev = Counter()
    result = loop.run(opt, ev, max_evals=10)
    assert result.success and result.message == "script done" and opt.closed == 1
    assert ev.calls == 3 and len(ev.items) == 4  # 1.0 once, -0.0 and 0.0 are one point
    assert [v for _, v in result.history] == [1.0, 2.0, 3.0, 0.0]
    assert opt.told[1][1] == [2.0, 1.0, 3.0]  # the memoised 1.0 is told too
    assert result.x[0] == 0.0 and result.fun == 0.0 and result.nfev == 4 == result.evaluated


def test_of_equal_values_the_first_evaluated_stays_the_best():
    opt = Scripted([[[1.0]], [[2.0], [3.0]], [[4.0]]])
    result = loop.run(opt, Counter(lambda p: 5.0), max_evals=10)
    assert result.fun == 5.0 and result.x[0] == 1.0  # a tie never replaces the best: the start stays


def test_a_batch_that_overruns_the_budget_is_cut_and_not_told():
    opt = Scripted([[[5.0]], [[4.0], [0.5], [3.0]], [[1.0]]])
    result = loop.run(opt, Counter(), max_evals=3)
    assert not result.success and "max_evals=3" in result.message
    assert [v for _, v in result.history] == [5.0, 4.0, 0.5]  # the first two of the batch fit
    assert len(opt.told) == 1 and opt.closed == 1
    assert result.fun == 0.5  # the best comes from the whole history, the cut batch included


def test_a_batch_that_fills_the_budget_exactly_and_a_memoised_one_do_not_stop_the_run():
    opt = Scripted([[[5.0]], [[4.0], [3.0]], [[4.0], [5.0]]])
    result = loop.run(opt, Counter(), max_evals=3)
    assert result.success and len(opt.told) == 3 and result.nfev == 3


def test_nan_is_told_and_recorded_as_infinity():
    opt = Scripted([[[1.0]], [[2.0]]])
    result = loop.run(opt, Counter(lambda p: float("nan") if p[0] == 2.0 else p[0]), max_evals=5)
    assert opt.told[1][1] == [np.inf] and result.history[1][1] == np.inf and result.fun == 1.0


def test_a_store_serves_known_points_and_keeps_new_ones_in_order():
    store = loop.MemoryStore()
    store.add(np.array([2.0]), 2.0)
    opt = Scripted([[[1.0]], [[2.0], [3.0]]])
    ev = Counter()
    result = loop.run(opt, ev, max_evals=5, store=store)
    assert result.nfev == 3 and result.evaluated == 2 and len(ev.items) == 2
    assert store.lookup(np.array([3.0])) == 3.0 and store.lookup(np.array([1.0])) == 1.0


def test_to_item_and_value_map_points_records_and_values():
    opt = Scripted([[[1.0]], [[2.0]]])
    seen = []

    def evaluate(items):
        seen.extend(items)
        return [{"score": 10 * float(i[0])} for i in items]

    result = loop.run(opt, evaluate, max_evals=5, to_item=lambda x: x * 100, value=lambda r: -r["score"])
    assert [float(i[0]) for i in seen] == [100.0, 200.0]
    assert result.fun == -2000.0 and result.record == {"score": 2000.0}
    assert opt.told[1][2] == [{"score": 2000.0}]  # the records are told too


def test_evaluating_ahead_changes_nothing_but_the_batches():
    batches = [[[1.0]], [[2.0]], [[3.0], [4.0]], [[5.0]], [[0.5]]]
    plain_store, ahead_store = loop.MemoryStore(), loop.MemoryStore()
    plain_ev, ahead_ev = Counter(), Counter()
    plain = loop.run(Scripted(batches), plain_ev, max_evals=5, store=plain_store)
    ahead = loop.run(Scripted(batches, hint=True), ahead_ev, max_evals=5, store=ahead_store, workers=3)
    assert [(x.tobytes(), v) for x, v in plain.history] == [(x.tobytes(), v) for x, v in ahead.history]
    assert plain.x == ahead.x and plain.nfev == ahead.nfev == 5 and plain.message == ahead.message
    assert ahead_ev.calls < plain_ev.calls  # fewer rounds ...
    assert np.array([99.0]).tobytes() in ahead_ev.items  # ... and wasted work on the point never asked for
    assert ahead.ahead[1] > 0 and ahead.evaluated == 5
    assert ahead_store.lookup(np.array([99.0])) is None  # never journaled
    assert all(ahead_store.lookup(x) == v for x, v in plain.history)


def test_guesses_are_evaluated_ahead_only_when_new_and_only_while_a_batch_waits():
    """The ledger's evaluating ahead step by step: a guess already in the batch, in the run, in the store or
    already evaluated ahead is not evaluated again; a batch with nothing to evaluate (all from memory) waits
    for nothing, so nothing is evaluated ahead; nor is anything with no idle worker."""
    store = loop.MemoryStore()
    store.add(np.array([7.0]), 7.0)
    ev = Counter()
    ledger = loop.Ledger(evaluate=ev, max_evals=20, to_item=lambda x: x, value=float, store=store)
    guesses = lambda *points: (lambda n: [np.array([p]) for p in points])  # noqa: E731 (the n asked for is ignored)
    b = lambda x: x.tobytes()  # noqa: E731
    ledger.run_batch([np.array([1.0])])
    values, _, complete = ledger.run_batch([np.array([2.0])], speculate=guesses(2.0, 1.0, 7.0, 3.0, 3.0, 4.0), workers=4)
    assert complete and values == [2.0]
    assert ev.items == [b(np.array([v])) for v in (1.0, 2.0, 3.0, 4.0)] and ledger.ahead_evaluated == 2
    values, _, _ = ledger.run_batch([np.array([3.0]), np.array([5.0])], speculate=guesses(4.0, 6.0), workers=3)
    assert values == [3.0, 5.0] and ev.items[4:] == [b(np.array([5.0])), b(np.array([6.0]))]  # 4.0 was ahead already
    assert ledger.ahead_used == 1
    values, _, _ = ledger.run_batch([np.array([4.0]), np.array([1.0])], speculate=guesses(8.0), workers=3)
    assert values == [4.0, 1.0] and len(ev.items) == 6  # all from memory: no guess evaluated
    ledger.run_batch([np.array([10.0]), np.array([11.0])], speculate=guesses(9.0, 12.0), workers=1)  # no idle worker
    assert ev.items[6:] == [b(np.array([10.0])), b(np.array([11.0]))] and ledger.ahead_evaluated == 3


def test_a_guess_still_running_in_the_background_keeps_its_worker_busy():
    submitted = []

    class Running:
        def __init__(self, items):
            submitted.extend(float(i[0]) for i in items)
            self.items = list(items)

        def done(self):
            return False

        def result(self):
            return [float(i[0]) for i in self.items]

    ledger = loop.Ledger(evaluate=Counter(), max_evals=20, to_item=lambda x: x, value=float)
    ledger.run_batch([np.array([20.0])], speculate=lambda n: [np.array([21.0]), np.array([22.0])], submit=Running, workers=2)
    assert submitted == [21.0]  # one idle worker: one guess
    ledger.run_batch([np.array([30.0])], speculate=lambda n: [np.array([31.0])], submit=Running, workers=2)
    assert submitted == [21.0]  # one worker on 30, the other still on 21: none idle
    values, _, _ = ledger.run_batch([np.array([21.0])], submit=Running, workers=2)
    assert values == [21.0] and ledger.ahead_used == 1


def test_the_callback_sees_a_running_result_and_history_points_are_read_only():
    seen = []
    result = loop.run(Scripted([[[3.0]], [[2.0]]]), Counter(), max_evals=9,
                      callback=lambda r: seen.append((r.success, r.message)))  # fmt: skip
    assert seen == [(False, "running")] * 2 and result.success and result.message == "script done"
    with pytest.raises(ValueError, match="read-only"):
        result.history[0][0][0] = 5.0  # a memoised point cannot change under its key
    one = loop.run(Scripted([[[3.0]], [[2.0]]]), Counter(), max_evals=1)  # a budget of 1: the start alone
    assert one.nfev == 1 and one.x[0] == 3.0 and not one.success


class Later:
    """A background evaluation that runs only when its result is asked for (or never)."""

    started: list = []

    def __init__(self, items):
        self.items = list(items)
        Later.started += [np.asarray(i).tobytes() for i in self.items]

    def done(self):
        return False

    def result(self):
        if float(self.items[0][0]) == 5.0:
            raise RuntimeError("a worker died")  # the loop evaluates it again itself
        return [float(i[0]) for i in self.items]


def test_points_started_in_the_background_are_used_when_asked_and_redone_if_they_failed():
    batches = [[[1.0]], [[2.0]], [[3.0], [4.0]], [[5.0]], [[0.5]]]
    plain = loop.run(Scripted(batches), Counter(), max_evals=5)
    Later.started = []
    ev = Counter()
    ahead = loop.run(Scripted(batches, hint=True), ev, max_evals=5, workers=3, submit=Later)
    assert [(x.tobytes(), v) for x, v in plain.history] == [(x.tobytes(), v) for x, v in ahead.history]
    assert np.array([2.0]).tobytes() in Later.started and np.array([2.0]).tobytes() not in ev.items  # used, not redone
    assert np.array([5.0]).tobytes() in ev.items  # its background run failed: evaluated in the loop
    assert ahead.ahead[1] >= 1 and ahead.evaluated == 5


def test_the_callback_sees_each_batch_and_can_stop_the_run():
    seen = []
    opt = Scripted([[[3.0]], [[2.0]], [[1.0]]])
    result = loop.run(opt, Counter(), max_evals=9, callback=lambda r: seen.append(r.nfev) or r.nfev == 2)
    assert seen == [1, 2] and not result.success and "callback" in result.message and opt.closed == 1


def test_an_exception_in_the_evaluation_closes_the_optimizer():
    opt = Scripted([[[1.0]], [[2.0]]])

    def evaluate(items):
        if float(items[0][0]) == 2.0:
            raise KeyboardInterrupt
        return [1.0]

    with pytest.raises(KeyboardInterrupt):
        loop.run(opt, evaluate, max_evals=9)
    assert opt.closed == 1


def test_an_evaluator_that_loses_results_is_an_error():
    with pytest.raises(BipedError, match="1 results for 2 points"):
        loop.run(Scripted([[[1.0], [2.0]]]), lambda items: [0.0], max_evals=9)


@pytest.mark.parametrize("method", sorted(METHODS))
def test_every_method_asks_for_its_start_first_and_alone(method):
    opt = make_optimizer(method, [1.0, -0.5, 0.8], max_evals=50, seed=2)
    first = opt.ask()
    opt.close()
    assert len(first) == 1 and np.array_equal(first[0], [1.0, -0.5, 0.8])


@pytest.mark.parametrize("method", ["scipy-powell", "nelder-mead"])
def test_a_scipy_run_stopped_by_the_budget_leaves_no_thread(method):
    before = threading.active_count()
    result = loop.run(make_optimizer(method, [1.0, 2.0], max_evals=7), loop.serial(sphere), max_evals=7)
    assert result.nfev == 7 and not result.success
    assert threading.active_count() == before
    with pytest.raises(KeyboardInterrupt):  # Ctrl-C in the middle of SciPy's run
        loop.run(make_optimizer(method, [1.0, 2.0], max_evals=50), _interrupt_after(4), max_evals=50)
    assert threading.active_count() == before


def _interrupt_after(n):
    calls = {"n": 0}

    def evaluate(items):
        calls["n"] += 1
        if calls["n"] > n:
            raise KeyboardInterrupt
        return [sphere(i) for i in items]

    return evaluate


@pytest.mark.parametrize("bad", [0, -1, 2.5, True, "10"])
def test_bad_budgets_are_one_line_errors(bad):
    with pytest.raises(BipedError, match="max_evals must be an integer >= 1"):
        loop.run(Scripted([[[1.0]]]), Counter(), max_evals=bad)
