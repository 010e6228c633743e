"""SciPy's Powell and Nelder-Mead as ask/tell optimisers.

``scipy.optimize.minimize`` calls its objective; it has no ask/tell.  So
:class:`ScipyMinimizer` runs it in a thread of its own whose objective hands
each point to the caller (an ask) and waits for its value (a tell), the way
nevergrad wraps such "recast" optimisers.  The thread and the caller take
strict turns, so a run is exactly SciPy's own, point for point and
deterministically; the thread only holds SciPy's call stack between two
evaluations.  When the run ends early (a budget, a callback, an exception,
Ctrl-C), :meth:`ScipyMinimizer.close` unwinds SciPy's call and joins the
thread.
"""

from __future__ import annotations

import queue
import threading
from typing import Any, Mapping

import numpy as np

from biped.optimize.base import Optimizer
from biped.errors import check_positive

_STOP = object()  # sent instead of a value: unwind SciPy's call


class _Abandoned(Exception):
    """Raised inside SciPy's objective when the run was abandoned."""


class ScipyMinimizer(Optimizer):
    """``scipy.optimize.minimize(method=scipy_method)`` driven by ask/tell, one point per ask.

    Args:
      name: this method's name in the registry ("scipy-powell", "nelder-mead").
      scipy_method: SciPy's name for it ("Powell", "Nelder-Mead").
      x0: the start point, shape (n,).
      options: SciPy options (``None`` values are left out); ``initial_step``
        (Nelder-Mead) makes the initial simplex ``x0`` and ``x0 + step e_i``.
      max_evals: the loop's budget; SciPy's own ``maxfev`` is set well above it
        (SciPy counts repeated points, which the loop serves from memory) so the
        loop's budget is the one that stops the run.
    """

    def __init__(self, name: str, scipy_method: str, x0: np.ndarray, options: Mapping[str, Any], *, max_evals: int):
        super().__init__()
        self.name = name
        x0 = np.array(x0, dtype=float)
        scipy_options = {key: value for key, value in options.items() if value is not None and key != "initial_step"}
        scipy_options["maxfev"] = 10 * int(max_evals) + 1000
        if options.get("initial_step") is not None:
            step = check_positive(options["initial_step"], "initial_step")
            scipy_options["initial_simplex"] = np.vstack([x0, x0 + step * np.eye(x0.size)])
        self._asks: queue.Queue = queue.Queue(maxsize=1)  # SciPy -> caller: ("point", x) or ("done", result)
        self._values: queue.Queue = queue.Queue(maxsize=1)  # caller -> SciPy: a value, or _STOP
        self._thread = threading.Thread(
            target=self._run, args=(scipy_method, x0, scipy_options), name=f"biped-{name}", daemon=True
        )
        self._thread.start()
        self._pending: np.ndarray | None = None
        self._receive()

    # --- the SciPy side (its own thread) ------------------------------------------------

    def _objective(self, x: np.ndarray) -> float:
        self._asks.put(("point", np.array(x, dtype=float)))
        value = self._values.get()
        if value is _STOP:
            raise _Abandoned
        return value

    def _run(self, scipy_method: str, x0: np.ndarray, options: dict[str, Any]) -> None:
        import scipy.optimize

        def count_iteration(intermediate_result: Any) -> None:
            self.nit += 1  # safe: SciPy and the caller take strict turns

        try:
            res = scipy.optimize.minimize(self._objective, x0, method=scipy_method, options=options, callback=count_iteration)
        except _Abandoned:
            return
        except BaseException as exc:  # handed to the caller, raised there
            self._asks.put(("error", exc))
            return
        self._asks.put(("done", (bool(res.success), str(res.message), int(getattr(res, "nit", self.nit)))))

    # --- the caller's side ------------------------------------------------------------

    def _receive(self) -> None:
        kind, payload = self._asks.get()
        if kind == "point":
            self._pending = payload
        elif kind == "done":
            self._pending = None
            self.success, self.message, self.nit = payload
        else:
            self._pending = None
            if isinstance(payload, (TypeError, ValueError)):  # SciPy refusing an option's value
                from biped.errors import BipedError

                raise BipedError(f"SciPy's {self.name} refused its options ({payload}); check [learn.options]") from None
            raise payload

    def ask(self) -> list[np.ndarray]:
        if self._pending is None:
            raise RuntimeError(f"the {self.name} run has ended; nothing more to ask")
        return [self._pending]

    def tell(self, points, values, records=None) -> None:
        self._count_new(points)
        self._values.put(float(values[0]))
        self._receive()

    def stop(self) -> bool:
        return self._pending is None

    def close(self) -> None:
        if self._thread.is_alive():
            if self._pending is not None:  # SciPy waits for a value: make it unwind
                self._values.put(_STOP)
            self._thread.join()
