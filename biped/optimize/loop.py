"""The one optimisation loop: ask, evaluate, journal, budget, callback, tell.

Every method of :mod:`biped.optimize` is an ask/tell
:class:`~biped.optimize.base.Optimizer`; :func:`run` drives any of them the
same way, so parallel evaluation, journaling, budgets, progress and stopping
are written once::

    while not optimizer.stop():
        points = optimizer.ask()
        values = ledger.evaluate(points)      # memoised, budgeted, journaled
        optimizer.tell(points, values)
        if callback(intermediate result): stop

What the loop guarantees, for every method:

* **One budget**, ``max_evals``: the number of *distinct* points evaluated
  (points are memoised by their exact bytes, ``-0.0`` read as ``0.0``; a
  point asked for again is served from memory, not counted).  A batch that
  would overrun it is cut to the points that still fit, those are evaluated
  and recorded, and the run ends with ``success=False`` without telling the
  optimiser that batch.  A batch that is all memoised never overruns.
* **Failed evaluations are the worst**: a value that is NaN is recorded and
  told as ``+inf``.
* **The result** is the best point evaluated (the first on ties), from the
  whole history, including a budget-cut last batch.
* **A store** (the run's journal) is asked first for every new point; what it
  holds is used without evaluating (and still counts), what it lacks is
  evaluated and added to it in evaluation order, so a resumed run replays a
  deterministic method to the same points.
* **Evaluating ahead.**  When the evaluator has more workers than a batch has
  new points, the loop fills the idle workers with the points the optimiser
  says it may ask for next (:meth:`~biped.optimize.base.Optimizer.speculate`).
  Those results wait in memory: only when a later batch asks for one is it
  counted, added to the store and told.  The run's points, values, store and
  result are exactly those of a run without evaluating ahead; only its wall
  time differs.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Callable, Protocol, Sequence

import numpy as np

from biped.optimize.base import Optimizer, point_key
from biped.optimize.result import Result


class Store(Protocol):
    """Where evaluations are kept across runs (a journal): records by item."""

    def lookup(self, item: Any) -> Any | None:
        """The record of ``item``, or None."""

    def add(self, item: Any, record: Any) -> None:
        """Keeps ``record`` for ``item`` (committed at once)."""


BatchEvaluate = Callable[[list[Any]], Sequence[Any]]
"""``evaluate(items) -> records``, one record per item, in order (an evaluator's ``map``)."""

Callback = Callable[[Result], "bool | None"]

Submit = Callable[[list[Any]], Any]
"""``submit(items) -> pending``: starts a batch in the background (an evaluator's ``submit``);
the pending result has ``done()`` and ``result()``; None means "cannot", and the loop then
evaluates the batch with the rest of the call."""
"""Called after every tell with the run so far; returning True stops the run."""


def check_max_evals(max_evals: Any) -> int:
    """``max_evals`` as an int >= 1, or a BipedError naming it."""
    from biped.errors import BipedError

    if isinstance(max_evals, bool) or not isinstance(max_evals, (int, np.integer)) or max_evals < 1:
        raise BipedError(f"max_evals must be an integer >= 1, got {max_evals!r}")
    return int(max_evals)


def as_value(value: Any) -> float:
    """An objective value as a float, NaN read as ``+inf`` (the worst possible)."""
    value = float(value)
    return math.inf if math.isnan(value) else value


def _frozen(x: Any) -> np.ndarray:
    # "+ 0.0" maps -0.0 to 0.0, so the two spellings of zero are one point.
    p = np.array(x, dtype=float).reshape(-1) + 0.0
    p.flags.writeable = False
    return p


@dataclasses.dataclass
class Ledger:
    """Every distinct point of one run: memoised, counted, budgeted, in evaluation order.

    Args:
      evaluate: ``evaluate(items) -> records``.
      max_evals: the most distinct points.
      to_item: optimiser point -> what the evaluator and the store take.
      value: record -> objective value (minimised).
      store: optional journal.
    """

    evaluate: BatchEvaluate
    max_evals: int
    to_item: Callable[[np.ndarray], Any]
    value: Callable[[Any], float]
    store: Store | None = None
    history: list[tuple[np.ndarray, float]] = dataclasses.field(default_factory=list)
    records: list[Any] = dataclasses.field(default_factory=list)
    simulated: int = 0  # points of the run this process evaluated (the rest came from the store)
    ahead_evaluated: int = 0  # points evaluated ahead of being asked for ...
    ahead_used: int = 0  # ... and of those, the ones later asked for (counted in simulated)
    batch_sizes: list[int] = dataclasses.field(default_factory=list)  # items per evaluate() call
    _index: dict[bytes, int] = dataclasses.field(default_factory=dict)
    _ahead: dict[bytes, Any] = dataclasses.field(default_factory=dict)  # evaluated ahead, done
    _running: dict[bytes, tuple[Any, int]] = dataclasses.field(default_factory=dict)  # ahead, in the background
    _best: int = -1

    @property
    def nfev(self) -> int:
        return len(self.history)

    @property
    def remaining(self) -> int:
        return self.max_evals - self.nfev

    def new_points(self, points: Sequence[np.ndarray]) -> list[tuple[bytes, np.ndarray]]:
        """The distinct points of ``points`` not yet in the run, in order, with their keys."""
        new: dict[bytes, np.ndarray] = {}
        for p in points:
            p = _frozen(p)
            key = p.tobytes()
            if key not in self._index and key not in new:
                new[key] = p
        return list(new.items())

    def run_batch(
        self,
        points: Sequence[np.ndarray],
        *,
        speculate: Callable[[int], Sequence[np.ndarray]] | None = None,
        submit: Submit | None = None,
        workers: int = 1,
    ) -> tuple[list[float], list[Any], bool]:
        """Values and records of ``points``, and False if the budget cut the batch (then no values).

        Args:
          points: the optimiser's batch.
          speculate: ``speculate(n)``, up to n points to evaluate ahead (see the module docstring).
          submit: starts items in the background (an evaluator's ``submit``), or None.
          workers: how many items the evaluation runs at once.
        """
        todo = self.new_points(points)
        complete = len(todo) <= self.remaining
        todo = todo[: max(0, self.remaining)]
        records: dict[bytes, Any] = {}
        new_records: set[bytes] = set()  # evaluated (now or ahead), so the store lacks them
        fresh: list[tuple[bytes, np.ndarray]] = []
        waiting: list[tuple[bytes, np.ndarray]] = []  # being evaluated ahead, in the background
        for key, p in todo:
            if key in self._ahead:
                records[key] = self._ahead.pop(key)
                new_records.add(key)
                self.ahead_used += 1
            elif key in self._running:
                waiting.append((key, p))
            else:
                known = self.store.lookup(self.to_item(p)) if self.store is not None else None
                if known is not None:
                    records[key] = known
                else:
                    fresh.append((key, p))
        # While this batch waits, idle workers evaluate what may be asked next.
        idle = workers - len(fresh) - sum(1 for pending, _ in self._running.values() if not pending.done())
        extra = []
        if idle > 0 and speculate is not None and (fresh or waiting):
            extra = self._ahead_points(speculate(idle), {key for key, _ in fresh})[:idle]
        in_call = []  # evaluated in the same call as the batch, when the engine cannot start them alone
        for key, p in extra:
            pending = submit([self.to_item(p)]) if submit is not None else None
            if pending is None:
                in_call.append((key, p))
            else:
                self._running[key] = (pending, 0)
        self.ahead_evaluated += len(extra)
        batch = fresh + in_call
        if batch:
            results = self._evaluate(batch)
            for (key, _), record in zip(fresh, results):
                records[key] = record
                new_records.add(key)
            for (key, _), record in zip(in_call, results[len(fresh):]):
                self._ahead[key] = record
        for key, p in waiting:
            pending, index = self._running.pop(key)
            try:
                records[key] = pending.result()[index]
            except Exception:  # the background evaluation failed (a worker died): evaluate it now
                records[key] = self._evaluate([(key, p)])[0]
            new_records.add(key)
            self.ahead_used += 1
        self.simulated += len(new_records)
        for key, p in todo:  # the run's evaluation order: the batch's new points, in order
            if self.store is not None and key in new_records:
                self.store.add(self.to_item(p), records[key])
            self._record(key, p, records[key])
        if not complete:
            return [], [], False
        rows = [self._index[point_key(p)] for p in points]
        return [self.history[k][1] for k in rows], [self.records[k] for k in rows], True

    def _evaluate(self, batch: list[tuple[bytes, np.ndarray]]) -> list[Any]:
        items = [self.to_item(p) for _, p in batch]
        self.batch_sizes.append(len(items))
        results = list(self.evaluate(items))
        if len(results) != len(items):
            from biped.errors import BipedError

            raise BipedError(f"the evaluator returned {len(results)} results for {len(items)} points; it must return one per point")
        return results

    def _ahead_points(self, ahead: Sequence[np.ndarray], planned: set[bytes]) -> list[tuple[bytes, np.ndarray]]:
        """The points of ``ahead`` worth evaluating now: not planned, not known, not in the store."""
        out = []
        for p in ahead:
            p = _frozen(p)
            key = p.tobytes()
            if key in planned or key in self._index or key in self._ahead or key in self._running:
                continue
            if self.store is not None and self.store.lookup(self.to_item(p)) is not None:
                continue
            planned.add(key)
            out.append((key, p))
        return out

    def _record(self, key: bytes, p: np.ndarray, record: Any) -> None:
        value = as_value(self.value(record))
        self._index[key] = len(self.history)
        self.history.append((p, value))
        self.records.append(record)
        if self._best < 0 or value < self.history[self._best][1]:
            self._best = len(self.history) - 1

    def result(self, optimizer: Optimizer, *, success: bool, message: str) -> Result:
        """The run so far as a :class:`Result` (the best point evaluated, the first on ties)."""
        if self._best < 0:
            raise RuntimeError("no evaluation yet")
        x, fun = self.history[self._best]
        return Result(
            x=x.copy(),
            fun=float(fun),
            nfev=self.nfev,
            nit=int(optimizer.nit),
            success=bool(success),
            message=message,
            history=self.history,
            trace=optimizer.trace,
            method=optimizer.name,
            record=self.records[self._best],
            evaluated=self.simulated,
            ahead=(self.ahead_evaluated, self.ahead_used),
        )


def run(
    optimizer: Optimizer,
    evaluate: BatchEvaluate,
    *,
    max_evals: int,
    to_item: Callable[[np.ndarray], Any] | None = None,
    value: Callable[[Any], float] | None = None,
    store: Store | None = None,
    callback: Callback | None = None,
    workers: int = 1,
    submit: Submit | None = None,
) -> Result:
    """Runs ``optimizer`` to its end, its budget, or the callback's stop.

    Args:
      optimizer: any ask/tell :class:`~biped.optimize.base.Optimizer`.
      evaluate: ``evaluate(items) -> records`` for a batch (an evaluator's
        ``map``; a plain list comprehension for a serial run).
      max_evals: the most distinct points evaluated (>= 1).
      to_item: maps an optimiser point to the item ``evaluate`` and ``store``
        take (default: the point itself).
      value: maps a record to the value told to the optimiser (minimised;
        default: the record as a float).
      store: a journal to look points up in and add evaluations to.
      callback: called after every tell with the run so far (a
        :class:`Result`; ``record`` is the best point's record); returning
        True stops the run.
      workers: how many items ``evaluate`` runs at once; with more workers
        than a batch has new points, the idle ones evaluate ahead.
      submit: starts points ahead in the background (an evaluator's
        ``submit``), so a batch never waits for a guess; without it, guesses
        are evaluated in the same call as the batch.

    Returns:
      The :class:`Result`: the best point evaluated and its record, every
      evaluation in ``history``, and the method's ``trace``.
    """
    max_evals = check_max_evals(max_evals)
    ledger = Ledger(
        evaluate=evaluate,
        max_evals=max_evals,
        to_item=to_item or (lambda x: x),
        value=value or float,
        store=store,
    )
    success, message = False, "running"
    try:
        while True:
            if optimizer.stop():
                success, message = optimizer.success, optimizer.message
                break
            points = optimizer.ask()
            values, records, complete = ledger.run_batch(points, speculate=optimizer.speculate, submit=submit,
                                                         workers=workers)  # fmt: skip
            if not complete:
                success, message = False, optimizer.budget_message(max_evals)
                break
            optimizer.tell(points, values, records)
            if callback is not None and callback(ledger.result(optimizer, success=False, message="running")):
                success, message = False, "stopped by the callback"
                break
    finally:
        optimizer.close()
    out = ledger.result(optimizer, success=success, message=message)
    return dataclasses.replace(out, history=list(out.history), trace=list(out.trace))


def serial(fun: Callable[[np.ndarray], float]) -> BatchEvaluate:
    """A batch evaluation that calls ``fun`` on each point in turn, in this process."""

    def evaluate(points: list[Any]) -> list[float]:
        return [fun(np.array(p, dtype=float)) for p in points]

    return evaluate


class MemoryStore:
    """A :class:`Store` in memory, keyed by the item's bytes (for runs without a journal)."""

    def __init__(self) -> None:
        self._records: dict[bytes, Any] = {}

    def lookup(self, item: Any) -> Any | None:
        return self._records.get(point_key(item))

    def add(self, item: Any, record: Any) -> None:
        self._records.setdefault(point_key(item), record)
