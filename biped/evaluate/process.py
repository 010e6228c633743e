"""A local process pool: one worker process per core, started once per ``with``.

Workers are forked from a forkserver, started on entry and reused; items travel in
chunks of bounded work and come back in input order; an exception from ``fn`` reaches
the caller with its type; a dead worker's chunks are re-run once on a fresh pool;
workers ignore SIGINT; and a "lifeline" pipe makes every worker exit when the opening
process dies by any signal.  Why each of these: ``docs/explanation/engines.md``.
"""

from __future__ import annotations

import concurrent.futures
import math
import multiprocessing
import multiprocessing.connection
import os
import signal
import threading
import time
from concurrent.futures.process import BrokenProcessPool
from typing import Any, Callable, Sequence

from biped import _signals
from biped.errors import BipedError
from biped.evaluate.base import Evaluator, Pending, check_local_workers, check_picklable, check_workers, cpu_count

#: At least this many chunks per worker in one map, for load balance.
CHUNKS_PER_WORKER = 4

#: At most about this much work in one chunk (s); an IPC round trip is ~0.1 ms.
TARGET_CHUNK_SECONDS = 0.01

#: See the module docstring for why not "fork".
START_METHOD = (
    "forkserver" if "forkserver" in multiprocessing.get_all_start_methods() else "spawn"
)

_WORKER_START_TIMEOUT = 120.0  # s; a worker importing fn's module takes < 1 s

#: The exit code of a worker that found the process owning its pool gone.
ORPHAN_EXIT_CODE = 70  # EX_SOFTWARE of sysexits.h: not a signal, not fn's doing

# In a worker process: the fn this worker evaluates, set by _init_worker.
_worker_fn: Callable[[Any], Any] | None = None


def _watch_lifeline(lifeline: multiprocessing.connection.Connection) -> None:
    """Worker thread: exits the worker once the pool's owner has died.

    The owner never writes to the lifeline, so the read returns only at
    end-of-file, when the last write end (the owner's) is closed: by the
    kernel when the owner dies, or by the owner when it closes the pool
    after its workers have already exited.
    """
    try:
        lifeline.recv_bytes()
    except (EOFError, OSError):
        pass
    os._exit(ORPHAN_EXIT_CODE)  # no clean-up: nobody is left to report to


def _init_worker(
    fn: Callable[[Any], Any],
    barrier: multiprocessing.synchronize.Barrier,
    lifeline: multiprocessing.connection.Connection,
) -> None:
    """Pool initializer: runs once in each worker process."""
    global _worker_fn
    # Ctrl-C is the parent's to handle; it terminates the workers.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_watch_lifeline, args=(lifeline,), name="biped-lifeline", daemon=True).start()
    _worker_fn = fn
    # Hold every worker here until all have started, so that the parent's
    # start-up tasks land one per worker and entry waits for all of them.
    barrier.wait(_WORKER_START_TIMEOUT)


def _start_forkserver() -> None:
    """Starts multiprocessing's forkserver (if it is not running) with Ctrl-C ignored in it.

    A Ctrl-C in a terminal goes to the whole process group; one that came
    while the forkserver's fresh interpreter started printed "Fatal Python
    error: init_import_site" and a KeyboardInterrupt traceback under the
    command's one line.  An ignored signal stays ignored across fork and exec
    (a blocked one does not: multiprocessing's spawn resets the mask), so
    SIGINT is ignored here while the forkserver is spawned (a few
    milliseconds; a Ctrl-C to this process then is lost, and a second one
    works) and the forkserver, and the workers it forks, ignore it from
    birth; the pool's owner handles Ctrl-C and stops them.
    """
    from multiprocessing import forkserver

    if threading.current_thread() is not threading.main_thread():
        forkserver.ensure_running()
        return
    # Blocked too: on Linux a blocked signal is kept pending even while ignored, so a Ctrl-C
    # that this thread takes arrives once the handler is back (one another thread takes is lost).
    mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT}) if hasattr(signal, "pthread_sigmask") else None
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        forkserver.ensure_running()
    finally:
        signal.signal(signal.SIGINT, previous)
        if mask is not None:
            signal.pthread_sigmask(signal.SIG_SETMASK, mask)


def _worker_ready() -> None:
    """The start-up task: returns once this worker is initialised."""


def _evaluate_chunk(items: list[Any]) -> tuple[list[Any], float]:
    """Evaluates one chunk in a worker, in order; also returns the time (s)."""
    fn = _worker_fn
    started = time.perf_counter()
    results = [fn(item) for item in items]
    return results, time.perf_counter() - started


def chunk_bounds(n_items: int, chunksize: int) -> list[tuple[int, int]]:
    """Splits ``range(n_items)`` into contiguous ``(start, stop)`` chunks.

    Args:
      n_items: how many items the map has.
      chunksize: items per chunk (>= 1); the last chunk may be shorter.

    Returns:
      The chunks, in order, covering every index exactly once.
    """
    return [(start, min(start + chunksize, n_items)) for start in range(0, n_items, chunksize)]


def auto_chunksize(n_items: int, workers: int, seconds_per_item: float | None = None) -> int:
    """Items per chunk for a map of ``n_items`` on ``workers`` workers.

    Args:
      n_items: how many items the map has.
      workers: how many worker processes share them.
      seconds_per_item: the time one item took before, if known (s).

    Returns:
      The largest chunk size that gives every worker at least
      :data:`CHUNKS_PER_WORKER` chunks and, when ``seconds_per_item`` is
      known, keeps a chunk under about :data:`TARGET_CHUNK_SECONDS`; at least 1.
    """
    balanced = max(1, math.ceil(n_items / (CHUNKS_PER_WORKER * workers)))
    if seconds_per_item is None or seconds_per_item <= 0.0:
        return balanced
    return max(1, min(balanced, math.floor(TARGET_CHUNK_SECONDS / seconds_per_item)))


class ProcessEvaluator(Evaluator):
    """Evaluates items in a pool of local worker processes.

    Args:
      fn: a picklable top-level callable ``fn(item) -> result``.
      workers: how many worker processes; None uses every core this
        process may run on.
      chunksize: items sent to a worker at once; None chooses for each map
        (see :func:`auto_chunksize`), from the previous map's time per item.

    Raises:
      BipedError: if ``workers`` or ``chunksize`` is not a whole number >= 1,
        or ``workers`` exceeds :func:`biped.evaluate.base.max_local_workers`.
      TypeError: if ``fn`` is not callable or cannot be pickled.
    """

    name = "process"
    summary = "a pool of local worker processes"

    def __init__(
        self,
        fn: Callable[[Any], Any],
        *,
        workers: int | None = None,
        chunksize: int | None = None,
    ):
        super().__init__(fn)
        check_picklable(fn, kind=self.name)
        workers = check_workers(workers, kind=self.name)
        check_local_workers(workers, kind=self.name)  # 1000 workers would fork until memory runs out
        self._workers = cpu_count() if workers is None else workers
        if chunksize is not None:
            if isinstance(chunksize, bool) or not isinstance(chunksize, int) or chunksize < 1:
                raise BipedError(
                    f"chunksize must be a whole number >= 1, got {chunksize!r}; "
                    "give e.g. 1, or leave it unset to choose automatically"
                )
        self._chunksize = chunksize
        self._seconds_per_item: float | None = None  # measured by the last map
        self._executor: concurrent.futures.ProcessPoolExecutor | None = None
        self._processes: list[multiprocessing.process.BaseProcess] = []
        # The write end of the current pool's lifeline (see the module docstring).
        self._lifeline: multiprocessing.connection.Connection | None = None

    @property
    def workers(self) -> int:
        return self._workers

    @property
    def start_method(self) -> str:
        """The multiprocessing start method of the pool's workers."""
        return START_METHOD

    def _open(self) -> None:
        self._start_pool()

    def _close(self, *, abort: bool) -> None:
        self._stop_pool(abort=abort)

    def _start_pool(self) -> None:
        context = multiprocessing.get_context(START_METHOD)
        if START_METHOD == "forkserver":
            _start_forkserver()
        barrier = context.Barrier(self._workers)
        lifeline_read, self._lifeline = context.Pipe(duplex=False)
        executor = concurrent.futures.ProcessPoolExecutor(
            max_workers=self._workers,
            mp_context=context,
            initializer=_init_worker,
            initargs=(self._fn, barrier, lifeline_read),
        )
        self._executor = executor
        try:
            # Submitting one task per worker before any has started makes the
            # pool create every worker now (non-fork pools grow on demand).
            # A signal now waits until every worker is spawned and listed (biped._signals): stopped
            # half-way, a worker still reading its start-up state found the pool's semaphores
            # removed and printed a traceback; listed, the abort below stops them all first.
            with _signals.hold():
                ready = [executor.submit(_worker_ready) for _ in range(self._workers)]
                # Best effort, for terminating workers on abort and naming the
                # exit signal of a dead one; the attribute is CPython's.
                self._processes = list((getattr(executor, "_processes", None) or {}).values())
            for future in ready:
                future.result()
        except BrokenProcessPool as err:
            self._stop_pool(abort=True)
            raise RuntimeError(
                f"the process evaluator's {self._workers} worker processes failed to "
                f"start with fn={self._fn!r}; fn must be importable by a fresh Python "
                "(a module-level name in an installed module or one on sys.path, and "
                "a main script guarded by `if __name__ == '__main__':`); see the "
                "worker's traceback above"
            ) from err
        except BaseException:
            self._stop_pool(abort=True)
            raise

    def _stop_pool(self, *, abort: bool) -> None:
        executor, self._executor = self._executor, None
        if executor is None:
            self._close_lifeline()
            return
        # Every worker the pool started, also when a signal stopped _start_pool while it
        # was spawning them, before it had listed any.
        self._processes = list((getattr(executor, "_processes", None) or {}).values()) or self._processes
        if abort:
            # Don't wait for running chunks (minutes, maybe): stop them.
            for process in self._processes:
                if process.is_alive():
                    process.terminate()
            # ... and wait until they are gone before the pool's semaphores are: a worker still
            # unpickling its start-up state would find them unlinked and print a traceback.
            for process in self._processes:
                process.join(timeout=5.0)
            # The manager thread sees the dead workers and fails every queued future itself; cancelling
            # them while it does races it (the InvalidStateError of CPython gh-107219 on Python 3.11), so
            # it is waited for first and cancels nothing then.
            manager = getattr(executor, "_executor_manager_thread", None)  # CPython's, best effort
            if manager is not None and self._processes and not any(p.is_alive() for p in self._processes):
                manager.join(timeout=5.0)
        executor.shutdown(wait=True, cancel_futures=True)
        for process in self._processes:
            process.join(timeout=5.0)
            if process.is_alive():
                process.kill()
                process.join()
        self._processes = []
        self._close_lifeline()

    def _close_lifeline(self) -> None:
        """Closes the lifeline's write end (after the workers are gone: a straggler exits)."""
        lifeline, self._lifeline = self._lifeline, None
        if lifeline is not None:
            lifeline.close()

    def _exit_signals(self) -> str:
        """Describes how dead workers ended, e.g. "SIGKILL" (best effort)."""
        names = set()
        for process in self._processes:
            code = process.exitcode
            # The pool itself SIGTERMs the survivors once one has died.
            if code is None or code in (0, -signal.SIGTERM):
                continue
            if code < 0:
                try:
                    names.add(signal.Signals(-code).name)
                except ValueError:
                    names.add(f"signal {-code}")
            else:
                names.add(f"exit code {code}")
        return ", ".join(sorted(names)) or "unknown cause"

    def submit(self, items: Sequence[Any]) -> Pending:
        """Starts every item on the pool, one task each, and returns at once (see :meth:`Evaluator.submit`)."""
        self._check_open()
        if self._executor is None:
            self._start_pool()
        return _Futures([self._executor.submit(_evaluate_chunk, [item]) for item in items])

    def map(self, items: Sequence[Any]) -> list[Any]:
        self._check_open()
        items = list(items)
        if not items:
            return []
        chunksize = self._chunksize or auto_chunksize(
            len(items), self._workers, self._seconds_per_item
        )
        bounds = chunk_bounds(len(items), chunksize)
        results: list[Any] = [None] * len(items)
        pending = list(range(len(bounds)))  # chunks without a result yet
        restarted = False
        while True:
            if self._executor is None:
                self._start_pool()
            try:
                self._evaluate_chunks(items, bounds, pending, results)
                return results
            except BrokenProcessPool as err:
                how = self._exit_signals()
                self._stop_pool(abort=True)
                if restarted:
                    first, last = bounds[pending[0]][0], bounds[pending[-1]][1] - 1
                    raise RuntimeError(
                        f"a worker process of the process evaluator died ({how}) while "
                        f"evaluating items {first}..{last} of {len(items)}, again after "
                        "a restart of the pool; this is a crash inside fn (segfault, "
                        "out of memory, os._exit): run those items with the serial "
                        "evaluator to see it"
                    ) from err
                restarted = True  # the next pass runs on a fresh pool

    def _evaluate_chunks(
        self,
        items: list[Any],
        bounds: list[tuple[int, int]],
        pending: list[int],
        results: list[Any],
    ) -> None:
        """Evaluates the ``pending`` chunks, filling ``results`` in place.

        On return or exception, ``pending`` holds the chunks still without a
        result, so a retry redoes only those.
        """
        executor = self._executor
        futures: dict[int, concurrent.futures.Future] = {}
        done: set[int] = set()
        busy_seconds = 0.0  # summed over the workers
        try:
            for chunk in pending:
                start, stop = bounds[chunk]
                futures[chunk] = executor.submit(_evaluate_chunk, items[start:stop])
            for chunk, future in futures.items():  # in input order
                try:
                    chunk_results, seconds = future.result()
                except BrokenProcessPool:
                    # Keep what finished before the death; retry the rest.
                    for other, other_future in futures.items():
                        if other not in done and _succeeded(other_future):
                            start, stop = bounds[other]
                            results[start:stop] = other_future.result()[0]
                            done.add(other)
                    raise
                except Exception:
                    # fn failed: stop this map, but leave the pool idle and
                    # usable for the next one.
                    for other_future in futures.values():
                        other_future.cancel()
                    concurrent.futures.wait(futures.values())
                    raise
                except BaseException:  # Ctrl-C: no waiting, the exit aborts (and stops every chunk)
                    # Nothing is cancelled here: on Python 3.11 a cancelled future still queued in the pool
                    # makes the pool's manager thread raise InvalidStateError, with a traceback on stderr,
                    # when the abort's terminated workers break the pool (CPython gh-107219, fixed in 3.12).
                    raise
                start, stop = bounds[chunk]
                results[start:stop] = chunk_results
                done.add(chunk)
                busy_seconds += seconds
            evaluated = sum(bounds[chunk][1] - bounds[chunk][0] for chunk in futures)
            self._seconds_per_item = busy_seconds / evaluated
        finally:
            pending[:] = [chunk for chunk in pending if chunk not in done]


def _succeeded(future: concurrent.futures.Future) -> bool:
    return future.done() and not future.cancelled() and future.exception() is None


class _Futures(Pending):
    """One future per item, of :func:`_evaluate_chunk`."""

    def __init__(self, futures: list[concurrent.futures.Future]):
        self._futures = futures

    def done(self) -> bool:
        return all(f.done() for f in self._futures)

    def result(self) -> list[Any]:
        return [r for f in self._futures for r in f.result()[0]]
