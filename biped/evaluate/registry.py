"""The evaluation engines by name: :func:`make_evaluator`.

``serial.py`` is the reference loop, ``process.py`` a local process pool (the
default), ``ray.py`` a Ray instance or cluster; ``base.py`` holds the
interface they share.  Ray itself is imported only when a Ray evaluator
starts.
"""

from __future__ import annotations

from typing import Any, Callable

from biped.errors import BipedError
from biped.evaluate.base import Evaluator, check_workers
from biped.evaluate.process import ProcessEvaluator
from biped.evaluate.ray import RayEvaluator
from biped.evaluate.serial import SerialEvaluator

#: The evaluator kinds :func:`make_evaluator` knows, in order of scale; each class's
#: ``summary`` is its line in the help texts, which iterate this.
ENGINES: dict[str, type[Evaluator]] = {e.name: e for e in (SerialEvaluator, ProcessEvaluator, RayEvaluator)}
EVALUATOR_KINDS = tuple(ENGINES)

#: What a user gets without asking: a local process pool on every core.
DEFAULT_KIND = "process"


def make_evaluator(
    kind: str,
    fn: Callable[[Any], Any],
    *,
    workers: int | None = None,
    address: str | None = None,
) -> Evaluator:
    """Creates the evaluator ``kind`` for ``fn``; enter it with ``with``.

    Args:
      kind: one of :data:`EVALUATOR_KINDS`: "serial" (in this process, one
        item at a time), "process" (a local process pool, the default for
        users) or "ray" (a local Ray instance, or the cluster at
        ``address``).
      fn: a picklable top-level callable ``fn(item) -> result``.
      workers: how many items to evaluate at once.  None: every core for
        "process" and a local "ray"; every CPU of the cluster for "ray" with
        an ``address``.  "serial" accepts only None or 1.
      address: only for "ray": where the cluster's head is, e.g. "auto",
        "127.0.0.1:6379" or "ray://head:10001".

    Returns:
      The evaluator, not yet started.

    Raises:
      BipedError: for an unknown ``kind``, ``workers`` below 1, options the
        kind does not take, or kind "ray" without Ray installed.
    """
    if not isinstance(kind, str) or kind not in EVALUATOR_KINDS:  # an array was NumPy's "truth value ... ambiguous"
        raise BipedError(
            f"unknown evaluator {kind!r}; choose one of {', '.join(EVALUATOR_KINDS)}"
        )
    workers = check_workers(workers, kind=kind)
    engine = ENGINES[kind]
    if engine.takes_address:
        return engine(fn, workers=workers, address=address)
    if address is not None:
        takers = [name for name, e in ENGINES.items() if e.takes_address]
        raise BipedError(
            f"address={address!r} only applies to the {', '.join(takers)} evaluator, not {kind!r}; "
            f"drop the address or choose --executor {takers[0]}"
        )
    return engine(fn, workers=workers)
