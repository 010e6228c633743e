"""The reference evaluator: a plain loop in this process.

It is the oracle the parallel evaluators are tested against, the one to use
under a debugger or a profiler, and the one that accepts any callable
(lambdas included), since nothing is pickled.
"""

from __future__ import annotations

from typing import Any, Callable, Sequence

from biped.errors import BipedError
from biped.evaluate.base import Evaluator, check_workers


class SerialEvaluator(Evaluator):
    """Evaluates items one after another, in the calling process.

    Args:
      fn: any callable ``fn(item) -> result``.
      workers: None or 1; there is only this process.

    Raises:
      BipedError: if ``workers`` is anything but None or 1.
    """

    name = "serial"
    summary = "in this process, one at a time"

    def __init__(self, fn: Callable[[Any], Any], *, workers: int | None = None):
        super().__init__(fn)
        if check_workers(workers, kind=self.name) not in (None, 1):
            raise BipedError(
                f"the serial evaluator runs one item at a time, got workers={workers}; "
                "drop workers or choose the process evaluator"
            )

    @property
    def workers(self) -> int:
        return 1

    def map(self, items: Sequence[Any]) -> list[Any]:
        self._check_open()
        return [self._fn(item) for item in items]
