"""The evaluator interface: run ``fn`` over a batch of items, results in order.

An optimiser hands out a batch of candidate parameters (ask), the loop
evaluates them, and the optimiser takes the fitnesses back (tell).  The
evaluation in the middle is the only expensive part (one MuJoCo episode,
about 60-100 ms, per item), and it is the only part that changes between a
laptop, a many-core workstation and a Ray cluster.  So it lives behind one
small interface::

    with make_evaluator("process", evaluate_gains) as evaluator:  # biped.evaluate.make_evaluator
        fitnesses = evaluator.map(candidates)

Every evaluator promises the same thing: ``map(items)[i] == fn(items[i])``,
bit for bit, for a deterministic ``fn``.  Items are never reordered, dropped
or evaluated with different inputs; a retried item (after a worker process
died) is evaluated again from the same input, so it gives the same result.

``fn`` must be a picklable, top-level callable ``fn(item) -> result``: a
module-level function, or an instance of a module-level class, in a module
that worker processes can import.  Lambdas, closures and functions defined in
``python -c`` or a notebook only work with the serial evaluator.
"""

from __future__ import annotations

import abc
import operator
import os
import pickle
from typing import Any, Callable, ClassVar, Sequence

from biped.errors import BipedError


class Evaluator(abc.ABC):
    """Evaluates ``fn`` over batches of items; a context manager.

    Resources (worker processes, a Ray connection) are acquired on ``with``
    entry and released on exit, also when the block ends by an exception or
    Ctrl-C.  :meth:`map` may be called any number of times inside one
    ``with`` block and reuses the same workers.

    Attributes:
      name: the kind, as :func:`make_evaluator` spells it.
      summary: one line for help texts (``biped learn --help``).
      takes_address: whether it connects to a cluster at an ``address``.
    """

    name: ClassVar[str]
    summary: ClassVar[str] = ""
    takes_address: ClassVar[bool] = False

    def __init__(self, fn: Callable[[Any], Any]):
        if not callable(fn):
            raise TypeError(
                f"fn must be callable as fn(item) -> result, got {' '.join(repr(fn).split())!s:.60} "
                f"({type(fn).__name__})"
            )
        self._fn = fn
        self._is_open = False
        self._was_opened = False

    @property
    def fn(self) -> Callable[[Any], Any]:
        """The function evaluated on every item."""
        return self._fn

    @property
    @abc.abstractmethod
    def workers(self) -> int:
        """How many items are evaluated at the same time (>= 1)."""

    @abc.abstractmethod
    def map(self, items: Sequence[Any]) -> list[Any]:
        """Evaluates ``fn`` on every item.

        Args:
          items: the inputs, any sequence (or iterable) of picklable values.

        Returns:
          ``[fn(item) for item in items]``, in input order, each item
          evaluated exactly once (or, after a worker death, re-evaluated from
          the same input).

        Raises:
          Exception: the first exception ``fn`` raised, in input order, as
            its original type.
          RuntimeError: if the evaluator is not open (use ``with``), or the
            workers died and could not be replaced.
        """

    def submit(self, items: Sequence[Any]) -> "Pending | None":
        """Starts evaluating ``items`` in the background, if this engine can; None if it cannot.

        For work that may turn out to be useless (points an optimiser *may*
        ask for next): the caller keeps the handle, never waits for it unless
        it needs the results, and treats an exception from it as "not
        evaluated" (evaluating again with :meth:`map`).  The default: None.
        """
        return None

    def _open(self) -> None:
        """Acquires the workers; called once, on ``with`` entry."""

    def _close(self, *, abort: bool) -> None:
        """Releases the workers; called once, on ``with`` exit.

        Args:
          abort: True when the block ended by an exception (Ctrl-C
            included): stop running work now instead of letting it finish.
        """

    def __enter__(self) -> "Evaluator":
        if self._was_opened:
            raise RuntimeError(
                f"this {type(self).__name__} was already used in a with block; "
                "create a new one for each block"
            )
        self._was_opened = True
        self._open()
        self._is_open = True
        return self

    def __exit__(self, exc_type, exc_value, traceback) -> None:
        if self._is_open:
            self._is_open = False
            self._close(abort=exc_type is not None)

    def _check_open(self) -> None:
        if not self._is_open:
            raise RuntimeError(
                f"{type(self).__name__}.map() needs an open evaluator: "
                f"use `with make_evaluator({self.name!r}, fn) as evaluator:`"
            )

    def __repr__(self) -> str:
        fn_name = getattr(self._fn, "__qualname__", type(self._fn).__qualname__)
        state = "open" if self._is_open else "closed"
        return f"<{type(self).__name__} fn={fn_name} {state}>"


#: The most local worker processes per core this process may use.  A
#: simulation keeps a core busy, so more workers than cores add no speed,
#: only memory (a worker holds about 190 MB, measured with `ps` on a running
#: `biped learn`); twice the cores leaves room for workers waiting on I/O.
MAX_WORKERS_PER_CORE = 2


def max_local_workers() -> int:
    """The most worker processes a local evaluator starts: MAX_WORKERS_PER_CORE x the cores."""
    return MAX_WORKERS_PER_CORE * cpu_count()


def check_local_workers(workers: int | None, *, kind: str) -> None:
    """Raises BipedError if ``workers`` local processes are more than :func:`max_local_workers`."""
    if workers is not None and workers > max_local_workers():
        raise BipedError(
            f"workers for the {kind} evaluator must be at most {max_local_workers()} "
            f"({MAX_WORKERS_PER_CORE} per core on this machine's {cpu_count()}), got {workers}; "
            "more only fill memory (a Ray cluster takes more: --executor ray --address HEAD:6379)"
        )


def check_workers(workers: Any, *, kind: str) -> int | None:
    """Returns ``workers`` as an int >= 1 (or None), or raises BipedError.

    Args:
      workers: how many items to evaluate at once, as the user gave it; None
        lets the evaluator choose.
      kind: the evaluator kind, for the message.

    Raises:
      BipedError: if ``workers`` is not a whole number >= 1.  (Local
        evaluators also bound it from above: :func:`check_local_workers`.)
    """
    if workers is None:
        return None
    # True is an int to Python but not a count to a user; 2.5 and "2" are out.
    # An array has __index__ too, but only one of size 1 converts (a (2, 3) array was NumPy's TypeError).
    if isinstance(workers, bool) or not hasattr(type(workers), "__index__") or getattr(workers, "ndim", 0):
        raise BipedError(
            f"workers for the {kind} evaluator must be a whole number, got "
            f"{' '.join(repr(workers).split())!s:.40}; give e.g. 4, or leave it unset to use every core"
        )
    workers = operator.index(workers)  # a numpy integer becomes an int
    if workers < 1:
        raise BipedError(
            f"workers for the {kind} evaluator must be at least 1, got {workers}; "
            "give 1 or more, or leave it unset to use every core"
        )
    return workers


def check_picklable(fn: Callable[[Any], Any], *, kind: str) -> None:
    """Fails early, in the caller, if ``fn`` cannot reach a worker process.

    Raises:
      TypeError: if pickling ``fn`` fails (a lambda, a closure, a bound
        method of an unpicklable object).
    """
    try:
        pickle.dumps(fn)
    except Exception as err:  # pickle raises several types
        raise TypeError(
            f"the {kind} evaluator sends fn to worker processes, but {fn!r} "
            f"cannot be pickled ({err}); make it a module-level function or "
            "an instance of a module-level class"
        ) from err


def cpu_count() -> int:
    """The number of cores this process may use (at least 1)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # not Linux
        return max(1, os.cpu_count() or 1)


class Pending(abc.ABC):
    """Results being computed in the background (from :meth:`Evaluator.submit`)."""

    @abc.abstractmethod
    def done(self) -> bool:
        """True once :meth:`result` would not wait."""

    @abc.abstractmethod
    def result(self) -> list[Any]:
        """The results, in input order (waits for them); raises what the evaluation raised."""
