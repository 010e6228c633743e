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

import dataclasses
import queue
import threading
from typing import Any

import numpy as np

from biped.errors import check_count, check_finite_number, check_positive
from biped.optimize.base import Optimizer
from biped.settings import setting

_STOP = object()  # sent instead of a value: unwind SciPy's call


def _check_tolerances(params: Any, names: tuple[str, ...]) -> None:
    """Raises BipedError unless the tolerances ``names`` of ``params`` are numbers >= 0 and its maxiter None or >= 1.

    The values are kept as given: SciPy reads them unchanged.
    """
    from biped.errors import BipedError

    for name in names:
        value = check_finite_number(getattr(params, name), name)
        if value < 0:
            raise BipedError(f"{name} must be >= 0, got {value!r}")
    if params.maxiter is not None:
        object.__setattr__(params, "maxiter", check_count(params.maxiter, "maxiter"))


@dataclasses.dataclass(frozen=True)
class ScipyPowellParams:
    """The options of ``scipy.optimize.minimize(method="Powell")``, each declared once (SciPy's defaults).

    Raises:
      BipedError: for a negative tolerance or ``maxiter`` below 1.
    """

    xtol: float = setting(1e-4, unit="-", doc="Relative tolerance of each Brent line search's point.")
    ftol: float = setting(1e-4, unit="-", doc="Relative decrease of f per iteration below which the run stops.")
    maxiter: int | None = setting(None, unit="", doc="The most iterations; None: SciPy's 1000 n.")

    def __post_init__(self):
        _check_tolerances(self, ("xtol", "ftol"))


@dataclasses.dataclass(frozen=True)
class NelderMeadParams:
    """The options of ``scipy.optimize.minimize(method="Nelder-Mead")``, each declared once.

    Raises:
      BipedError: for a negative tolerance, ``initial_step <= 0`` or ``maxiter`` below 1.
    """

    xatol: float = setting(1e-4, unit="units of x", doc="Absolute spread of the simplex's points below which "
                           "(with fatol) the run stops.")  # fmt: skip
    fatol: float = setting(1e-4, unit="units of f", doc="Absolute spread of f over the simplex below which "
                           "(with xatol) the run stops.")  # fmt: skip
    adaptive: bool = setting(False, unit="", doc="Adapt the reflection, expansion and contraction factors to "
                             "the dimension (Gao & Han 2012).")  # fmt: skip
    initial_step: float | None = setting(None, unit="units of x", doc="The initial simplex's edge: x0 and "
                                         "x0 + initial_step e_i; None: SciPy's 5 % of each x0 coordinate.")  # fmt: skip
    maxiter: int | None = setting(None, unit="", doc="The most iterations; None: SciPy's 200 n.")

    def __post_init__(self):
        _check_tolerances(self, ("xatol", "fatol"))
        if self.initial_step is not None:
            object.__setattr__(self, "initial_step", check_positive(self.initial_step, "initial_step"))


class _Abandoned(Exception):
    """Raised inside SciPy's objective when the run was abandoned."""


class ScipyMinimizer(Optimizer):
    """``scipy.optimize.minimize(method=scipy_method)`` driven by ask/tell, one point per ask.

    Args:
      name: this method's name in the registry ("scipy-powell", "nelder-mead").
      scipy_method: SciPy's name for it ("Powell", "Nelder-Mead").
      x0: the start point, shape (n,).
      params: a :class:`ScipyPowellParams` or :class:`NelderMeadParams`; its
        fields are SciPy's options (``None`` values are left out), except
        ``initial_step`` (Nelder-Mead), which makes the initial simplex ``x0``
        and ``x0 + step e_i``.
      max_evals: the loop's budget; SciPy's own ``maxfev`` is set well above it
        (SciPy counts repeated points, which the loop serves from memory) so the
        loop's budget is the one that stops the run.
    """

    def __init__(self, name: str, scipy_method: str, x0: np.ndarray, params: Any, *, max_evals: int):
        super().__init__()
        self.name = name
        self.params = params
        x0 = np.array(x0, dtype=float)
        options = {f.name: getattr(params, f.name) for f in dataclasses.fields(params)}
        scipy_options = {key: value for key, value in options.items() if value is not None and key != "initial_step"}
        scipy_options["maxfev"] = 10 * int(max_evals) + 1000
        if options.get("initial_step") is not None:
            scipy_options["initial_simplex"] = np.vstack([x0, x0 + options["initial_step"] * np.eye(x0.size)])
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
