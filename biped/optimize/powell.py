"""The paper's Powell method, with its parabolic bracketing line search.

This is a reference implementation meant to be read next to section IV.A of
the paper; the paper's sentences are quoted where the code does what they say.
It is an ask/tell optimiser (:class:`Powell`, driven by the one loop,
:func:`biped.optimize.loop.run`), written as a generator that yields the
points it needs, in two parts:

* :meth:`Powell._line_search`, the paper's "Brent's one dimensional
  optimization": bracket a guessed minimum ``x1`` by two points
  ``x0 < x1 < x2`` with ``f(x1)`` below both (a new bracket asks for its two
  points at once), then repeatedly fit a parabola through the three points
  and keep the better of its vertex and ``x1`` (Fig. 3-a; one point a step).
* :meth:`Powell._minimize`, Powell's direction-set method: N line
  minimisations per iteration, then possibly replace one direction by the net
  displacement ``P_N - P_0`` (Fig. 3-b), with the replacement test of Powell
  (1964) as given in Numerical Recipes, the paper's reference [12].

:func:`minimize` is the SciPy-style front: ``minimize(fun, x0, **options)``.
The result is the best point *evaluated*, which can be a probe of a line
search or the extrapolated point ``2 P_N - P_0`` rather than the point the
last line search ended at.

Everything is generic over ``f: R^n -> R``; it works in whatever coordinates it
is given, so scaling the learning variables is the caller's job.

A line search works on the line ``p + t u`` through the start point ``p``
along the unit direction ``u``; ``t = 0`` is the start point, the paper's
``x1``.  All three bracket points and every trial point are values of ``t``.

Every line search and every iteration end is recorded in ``Result.trace``
(:class:`LineSearch`, :class:`Iteration`), which is what Fig. 3 is drawn from
(:mod:`biped.viz.powell_figure`).

Differences from the paper's text, all of them guards for cases the text does
not discuss (each is also marked in the code):

1. The bracket grows by the golden ratio towards the downhill side, at most
   :data:`MAX_EXPANSIONS` times.
2. The vertex ``-b/2a`` is not used when the parabola has no minimum
   (``a <= 0``), when it lies outside the bracket, or when it is within
   ``tol/3`` of ``x0`` or ``x2``: a golden-section point of the larger of the
   two intervals is tried instead.  When the vertex is within ``tol/3`` of
   ``x1`` (evaluating it would teach nothing), the point ``tol/3`` from
   ``x1`` into the larger interval is tried (Brent's minimum step), so the
   bracket closes around a converged ``x1`` in two evaluations instead of a
   dozen golden-section steps.
3. If ``f`` is exactly equal at all three starting points, the line search
   stops at once and stays at ``x1`` (a flat objective shows no downhill side).
4. Ties: a bracket with ``f(x1) <= f(x0)``, ``f(x1) <= f(x2)`` and at least one
   of them strict counts as bracketing.
"""

from __future__ import annotations

import dataclasses
import math
import operator
from typing import Callable, Sequence

import numpy as np

from biped.errors import BipedError, check_count, check_finite_number, check_positive
from biped.optimize.base import Optimizer
from biped.optimize.params import from_options
from biped.optimize.result import BatchObjective, Objective, Result
from biped.settings import setting

GOLDEN_RATIO = (1.0 + math.sqrt(5.0)) / 2.0  # growth of the bracket per expansion step
GOLDEN_SECTION = 2.0 - GOLDEN_RATIO  # 0.382: fraction of an interval taken by a golden-section step
MAX_EXPANSIONS = 30  # expansion steps per line search; the bracket then spans ~2e6 dx
MAX_CONTRACTIONS = 200  # parabola steps per line search; a safety net never met in practice
_TINY = 1e-25  # absolute part of the ftol test, so an objective that reaches exactly 0 also stops

METHOD_NAME = "powell"


# --------------------------------------------------------------------------- trace records


@dataclasses.dataclass(frozen=True)
class Bracket:
    """Three points of a line search, in the line coordinate ``t``.

    Attributes:
      t: ``(x0, x1, x2)``, increasing; ``t = 0`` is the line search's start.
      f: the objective at those points.
      stage: ``"start"`` (``x1 -/+ dx``), ``"expand"`` (still looking for a
        bracket) or ``"contract"`` (a bracket, shrinking towards the minimum).
    """

    t: tuple[float, float, float]
    f: tuple[float, float, float]
    stage: str

    @property
    def width(self) -> float:
        """The outer bracketing range ``x2 - x0``."""
        return self.t[2] - self.t[0]


@dataclasses.dataclass(frozen=True)
class ParabolaStep:
    """One contraction step: the parabola through a bracket and the point tried.

    Attributes:
      bracket: the three points the parabola was fitted to.
      coefficients: ``(a, b, c)`` of ``g(t) = a t^2 + b t + c``.
      vertex: ``-b / 2a``, or None when ``a <= 0`` (no minimum).
      trial: the ``t`` evaluated: the vertex, or the guard's replacement.
      f_trial: the objective there.
      rule: ``"parabola"`` (the vertex), ``"golden"`` (vertex unusable: a
        golden-section point of the larger interval) or ``"probe"`` (vertex on
        top of ``x1``: the point ``tol/3`` away into the larger interval).
    """

    bracket: Bracket
    coefficients: tuple[float, float, float]
    vertex: float | None
    trial: float
    f_trial: float
    rule: str


@dataclasses.dataclass(frozen=True)
class LineSearch:
    """One line minimisation along ``start + t * direction``.

    Attributes:
      iteration: the Powell iteration it belongs to, from 1.
      index: which direction of the set, 0..n-1, or -1 for the extra search
        along the new direction ``P_N - P_0``.
      start: the start point ``p``, shape (n,).
      direction: the unit direction ``u``, shape (n,).
      f_start: the objective at ``p``.
      dx: the initial deviation, ``max(d * |p . u|, min_step)``.
      tol: the threshold on the outer bracketing range ``x2 - x0``.
      brackets: every bracket in order, from the start bracket through the
        expansion to the final one.
      steps: every parabola step, in order.
      t_min: where the search ended, in ``t``.
      x_min: the point there, shape (n,).
      f_min: the objective there.
      message: why it ended (``"bracket below tol"``, ``"flat"``, ...).
      nfev: new evaluations this search cost.
    """

    iteration: int
    index: int
    start: np.ndarray
    direction: np.ndarray
    f_start: float
    dx: float
    tol: float
    brackets: tuple[Bracket, ...]
    steps: tuple[ParabolaStep, ...]
    t_min: float
    x_min: np.ndarray
    f_min: float
    message: str
    nfev: int

    def point(self, t: float | np.ndarray) -> np.ndarray:
        """The point(s) ``start + t * direction``; shape (n,), or (len(t), n) for an array ``t``."""
        t = np.asarray(t, dtype=float)
        return self.start + t[..., None] * self.direction if t.ndim else self.start + float(t) * self.direction


@dataclasses.dataclass(frozen=True)
class Iteration:
    """The end of one Powell iteration ``P_0 -> P_N``.

    Attributes:
      iteration: its number, from 1.
      p0: ``P_0``, the point it started from, shape (n,).
      pn: ``P_N``, the point after the N line minimisations, shape (n,).
      f0: ``f(P_0)``.
      fn: ``f(P_N)``.
      fe: ``f(2 P_N - P_0)``, or None when the iteration converged (the
        extrapolated point is then not evaluated).
      biggest: the index of the direction with the largest decrease.
      biggest_decrease: that decrease, ``Delta``.
      replaced: the index of the direction dropped for ``P_N - P_0``, or None.
      directions: the direction set after this iteration, shape (n, n), one
        unit direction per row, in the order they will be searched.
      x_end: the point the next iteration starts from (``P_N``, or the minimum
        along the new direction after a replacement), shape (n,).
      f_end: the objective there.
    """

    iteration: int
    p0: np.ndarray
    pn: np.ndarray
    f0: float
    fn: float
    fe: float | None
    biggest: int
    biggest_decrease: float
    replaced: int | None
    directions: np.ndarray
    x_end: np.ndarray
    f_end: float


# --------------------------------------------------------------------------- Powell


@dataclasses.dataclass(frozen=True)
class PowellParams:
    """The constants of the paper's Powell method, each declared once (as purecma's ``CMAESParameters``).

    Lengths are in the optimiser's coordinates (the units of ``x``); the
    learning layer scales its variables so that one unit is a quarter of each
    start value.

    Raises:
      BipedError: for ``d`` outside (0, 1), an ``order`` that is not a list of
        integers, a non-positive ``min_step``/``xtol``, a negative ``ftol``,
        or ``maxiter`` below 1.  (Whether ``order`` is a permutation of
        ``range(n)`` is checked by :class:`Powell`, which knows ``n``.)
    """

    order: tuple[int, ...] | None = setting(
        None, unit="", doc="The sequence in which the unit directions are searched, a permutation of range(n); "
        "None: the natural order. The paper searches kp1 first.")
    d: float = setting(
        0.1, unit="-", doc="The relative initial deviation of a line search, dx = d |x1| with x1 the start's "
        "coordinate along the direction; the paper's d < 1.")
    min_step: float = setting(
        1e-3, unit="units of x", doc="The smallest initial deviation dx, used where d |x1| is smaller "
        "(a coordinate that is 0).")
    xtol: float = setting(
        1e-4, unit="-", doc="A line search stops when its outer bracket x2 - x0 is below xtol (|x1| + 1).")
    ftol: float = setting(
        1e-6, unit="-", doc="The run stops when an iteration lowers f by less than ftol (|f0| + |fN|) / 2 "
        "(plus 1e-25, so that 0 is reachable): the paper's threshold on successive iterations.")
    maxiter: int | None = setting(
        None, unit="", doc="The most Powell iterations (N line searches each); None: 1000 n.")

    def __post_init__(self):
        if self.order is not None:
            if isinstance(self.order, (str, bytes)):
                raise BipedError(f"order must be a permutation of the variable indices (integers), got {self.order!r}")
            try:
                order = tuple(operator.index(i) for i in self.order)
            except TypeError:
                raise BipedError(f"order must be a permutation of the variable indices (integers), got {self.order!r}") from None
            object.__setattr__(self, "order", order)
        d = check_finite_number(self.d, "d")
        if not 0.0 < d < 1.0:
            raise BipedError(f"d must be in (0, 1) (the paper's dx = d*x1 with d < 1), got {d!r}; try the default, d={PowellParams.d}")
        object.__setattr__(self, "d", d)
        object.__setattr__(self, "min_step", check_positive(self.min_step, "min_step"))
        object.__setattr__(self, "xtol", check_positive(self.xtol, "xtol"))
        ftol = check_finite_number(self.ftol, "ftol")
        if ftol < 0:
            raise BipedError(f"ftol must be >= 0, got {ftol!r}; try the default, ftol={PowellParams.ftol:g}")
        object.__setattr__(self, "ftol", ftol)
        if self.maxiter is not None:
            object.__setattr__(self, "maxiter", check_count(self.maxiter, "maxiter"))


class Powell(Optimizer):
    """The paper's Powell method as an ask/tell optimiser.

    The algorithm is written as it reads in the paper (:meth:`_minimize`,
    :meth:`_line_search`): a generator that yields the points it needs and is
    sent their values.  A new bracket asks for its two outer points at once
    (they are independent), every other step for one point.

    Args:
      x0: the start point, shape (n,), finite.
      params: the method's constants (:class:`PowellParams`); None for the defaults.

    Raises:
      BipedError: for a non-finite ``x0`` or an ``order`` that is not a
        permutation of ``range(n)``.
    """

    name = METHOD_NAME

    def __init__(self, x0: Sequence[float] | np.ndarray, params: PowellParams | None = None):
        super().__init__()
        x = check_start_point(x0)
        n = x.size
        params = PowellParams() if params is None else params
        self.params = params
        self._order = _check_order(params.order, n)
        self._d, self._min_step, self._xtol, self._ftol = params.d, params.min_step, params.xtol, params.ftol
        self._maxiter = 1000 * n if params.maxiter is None else params.maxiter
        self._future: list[np.ndarray] = []  # what the pending step may lead to (speculate)
        self._steps = self._minimize(x)
        self._pending: list[np.ndarray] | None = next(self._steps)

    # --- ask / tell ---------------------------------------------------------------

    def ask(self) -> list[np.ndarray]:
        if self._pending is None:
            raise RuntimeError("the Powell run has ended; nothing more to ask")
        return list(self._pending)

    def tell(self, points, values, records=None) -> None:
        self._count_new(points)
        try:
            self._pending = self._steps.send([float(v) for v in values])
        except StopIteration as end:
            self._pending = None
            self.success, self.message = end.value

    def stop(self) -> bool:
        return self._pending is None

    def close(self) -> None:
        self._steps.close()

    def speculate(self, n: int) -> list[np.ndarray]:
        """The points the search may ask for after the pending trial point, most likely first.

        While a parabola step's trial point is being evaluated, the next point
        is one of a few that do not depend on its value: the minimum step
        ("probe") or the golden-section point of the bracket either outcome
        leaves, or, when that bracket is closed, the next line search's
        bracket (or the extrapolated point ``2 P_N - P_0``).  The outcome the
        fitted parabola predicts comes first.  (A parabola vertex depends on
        the value, so it is never guessed.)
        """
        return [p.copy() for p in self._future[: max(0, n)]]

    def _starts(self, following: np.ndarray | None, p0: np.ndarray | None):
        """The first points the search asks for after a line search ending at ``x`` (for :meth:`speculate`)."""
        d, min_step = self._d, self._min_step

        def starts(x: np.ndarray) -> list[np.ndarray]:
            if following is None:
                return [] if p0 is None else [2.0 * x - p0]
            dx = max(d * abs(float(x @ following)), min_step)
            return [x - dx * following, x + dx * following]

        return starts

    def budget_message(self, max_evals: int) -> str:
        return f"max_evals={max_evals} evaluations spent before the f change fell below ftol={self._ftol:g}"

    # --- the algorithm --------------------------------------------------------------

    def _minimize(self, x: np.ndarray):
        """Powell's direction-set method; yields points, is sent their values, returns (success, message)."""
        n, ftol = x.size, self._ftol
        # "Powell's method starts with unit vectors of the N dimensional learning
        # variables space as the set of directions."  Row k is searched k-th.
        directions = np.eye(n)[self._order]
        (fx,) = yield [x]
        while True:
            iteration = self.nit + 1
            # "Namely if the starting point is P_0, then we will move from this
            # point to P_1 by minimization along first direction in the set, the
            # same will continue for other optimization along other directions
            # until we get to P_N."
            p0, f0 = x, fx
            biggest, biggest_decrease = 0, 0.0
            for i, u in enumerate(directions):
                following = directions[i + 1] if i + 1 < n else None  # None: the iteration's end comes next
                line = yield from self._line_search(x, u, fx, iteration=iteration, index=i, following=following, p0=p0)
                self.trace.append(line)
                if fx - line.f_min > biggest_decrease:
                    biggest, biggest_decrease = i, fx - line.f_min
                x, fx = line.x_min, line.f_min
            pn, fn = x, fx

            # "The algorithm continues until the difference of function value
            # between two successive iterations is less than a threshold."
            if fn >= f0 or 2.0 * (f0 - fn) <= ftol * (abs(f0) + abs(fn)) + _TINY:
                self.nit = iteration
                self.trace.append(Iteration(iteration, p0, pn, f0, fn, None, biggest, biggest_decrease, None, directions.copy(), x, fx))
                return True, f"converged: the last iteration lowered f by {f0 - fn:.3g}, within the relative tolerance ftol={ftol:g}"

            # "f_E = f(2P_N - P_0) represents the function value if we move along
            # the net optimization direction once again.  If this reduces the
            # function value, i.e. f_E < f_0 [...] then considering some
            # conditions one of the directions in the set is replaced by P_N - P_0."
            (fe,) = yield [2.0 * pn - p0]
            replaced = None
            if fe < f0 and _replacement_pays(f0, fn, fe, biggest_decrease):
                new_direction = (pn - p0) / np.linalg.norm(pn - p0)
                line = yield from self._line_search(x, new_direction, fx, iteration=iteration, index=-1,
                                                    following=directions[0], p0=None)  # fmt: skip
                self.trace.append(line)
                x, fx = line.x_min, line.f_min
                # The direction of largest decrease is dropped; as in Numerical
                # Recipes, the last direction takes its slot and the new one goes last.
                directions[biggest] = directions[-1]
                directions[-1] = new_direction
                replaced = biggest
            self.nit = iteration
            self.trace.append(Iteration(iteration, p0, pn, f0, fn, fe, biggest, biggest_decrease, replaced, directions.copy(), x, fx))
            if self.nit >= self._maxiter:
                return False, f"maxiter={self._maxiter} iterations reached before the f change fell below ftol={ftol:g}"

    def _line_search(
        self,
        p: np.ndarray,
        u: np.ndarray,
        f_p: float,
        *,
        iteration: int,
        index: int,
        following: np.ndarray | None = None,
        p0: np.ndarray | None = None,
    ):
        """Minimises ``f(p + t u)`` over ``t`` by parabolic bracketing (Fig. 3-a).

        Args:
          p: the start point, shape (n,); ``t = 0``, the paper's ``x1``.
          u: a unit direction, shape (n,).
          f_p: ``f(p)``, already known.
          iteration, index: where this search sits, for the trace.
          following, p0: the direction searched next (None when the iteration
            ends next) and the iteration's start; they only feed
            :meth:`speculate`.

        Yields:
          the points it needs (two for a new bracket, one per later step); is
          sent their values.

        Returns:
          the :class:`LineSearch` record; its ``x_min``/``f_min`` is the lowest point.
        """
        d, min_step, xtol = self._d, self._min_step, self._xtol
        nfev_before = self.nfev

        def point(t: float) -> np.ndarray:
            return p + t * u

        # "We will select x1 as the initial point of optimization, and will find x0
        # and x2 around this point by a deviation, dx = d*x1 where d < 1."  For a
        # direction u, x1 is the start's coordinate along u, p.u (the coordinate
        # itself for a unit vector); min_step keeps dx > 0 where that coordinate is 0.
        x1 = float(p @ u)
        dx = max(d * abs(x1), min_step)
        tol = xtol * (abs(x1) + 1.0)
        probe = tol / 3  # the smallest move: one each side of x1 closes the bracket below tol
        f0, f2 = yield [point(-dx), point(dx)]  # independent: one batch
        t, f = (-dx, 0.0, dx), (f0, f_p, f2)
        brackets = [Bracket(t, f, "start")]
        steps: list[ParabolaStep] = []

        # "The points should be selected such that x0 < x1 < x2, f(x1) < f(x0) and
        # f(x1) < f(x2). [...] Searching algorithm continues until the starting
        # conditions are satisfied."  Guard: grow the bracket by the golden ratio
        # towards the downhill side, keeping the lowest point as x1, at most
        # MAX_EXPANSIONS times.
        message = ""
        while not _is_bracket(f):
            if f[0] == f[1] == f[2]:
                message = "flat: f equal at x1 and x1 -/+ dx"
                break
            if len(brackets) > MAX_EXPANSIONS:
                message = f"no bracket after {MAX_EXPANSIONS} expansions"
                break
            if f[2] < f[1] and f[2] <= f[0]:  # downhill to the right
                t_new = t[2] + GOLDEN_RATIO * (t[2] - t[1])
                self._future = [point(t_new + GOLDEN_RATIO * (t_new - t[2]))]  # if it is still downhill
                (f_new,) = yield [point(t_new)]
                t, f = (t[1], t[2], t_new), (f[1], f[2], f_new)
            else:  # downhill to the left
                t_new = t[0] - GOLDEN_RATIO * (t[1] - t[0])
                self._future = [point(t_new - GOLDEN_RATIO * (t[0] - t_new))]
                (f_new,) = yield [point(t_new)]
                t, f = (t_new, t[0], t[1]), (f_new, f[0], f[1])
            self._future = []
            brackets.append(Bracket(t, f, "expand"))

        # "Having the three bracketing points, a quadratic equation in the form
        # g(x) = ax^2 + bx + c is assigned to them. [...] the search method will
        # continue until the outer bracketing range is less than a threshold."
        while not message and t[2] - t[0] > tol:
            if len(steps) >= MAX_CONTRACTIONS:
                message = f"bracket still wider than tol after {MAX_CONTRACTIONS} parabola steps"
                break
            a, b, c = fit_parabola(t, f)
            vertex = -b / (2.0 * a) if a > 0.0 and math.isfinite(a) and math.isfinite(b) else None
            right_is_larger = t[2] - t[1] > t[1] - t[0]
            if vertex is not None and abs(vertex - t[1]) < probe:
                # Guard: the vertex sits on x1 (x1 has converged); step `probe` into
                # the larger interval so that the bracket can close around x1.
                trial, rule = t[1] + (probe if right_is_larger else -probe), "probe"
            elif vertex is None or not (t[0] + probe < vertex < t[2] - probe):
                # Guard: no minimum (a <= 0), or a vertex outside the bracket or on
                # top of x0/x2; take a golden-section point of the larger interval.
                if right_is_larger:
                    trial = t[1] + GOLDEN_SECTION * (t[2] - t[1])
                else:
                    trial = t[1] - GOLDEN_SECTION * (t[1] - t[0])
                rule = "golden"
            else:
                trial, rule = vertex, "parabola"
            self._future = _after_trial(t, tol, probe, point, self._starts(following, p0), trial)
            (f_trial,) = yield [point(trial)]
            self._future = []
            steps.append(ParabolaStep(brackets[-1], (a, b, c), vertex, trial, f_trial, rule))
            # "By comparison of fitness function at the minimum of this equation,
            # f(-b/2a), and at the middle point, f(x1), the point with less function
            # value will be chosen as x1 and the two nearest points around it will be
            # considered as x0 and x2 in the next iteration."
            four = sorted(zip((*t, trial), (*f, f_trial)))
            middle = trial if f_trial < f[1] else t[1]
            k = next(i for i, (ti, _) in enumerate(four) if ti == middle)
            t = tuple(ti for ti, _ in four[k - 1 : k + 2])
            f = tuple(fi for _, fi in four[k - 1 : k + 2])
            brackets.append(Bracket(t, f, "contract"))
        if not message:
            message = "bracket below tol"

        k = min(range(3), key=f.__getitem__)  # x1 except when the expansion was capped
        return LineSearch(
            iteration=iteration,
            index=index,
            start=p,
            direction=np.array(u, dtype=float),
            f_start=f_p,
            dx=dx,
            tol=tol,
            brackets=tuple(brackets),
            steps=tuple(steps),
            t_min=t[k],
            x_min=point(t[k]),
            f_min=f[k],
            message=message,
            nfev=self.nfev - nfev_before,
        )


def minimize(
    fun: Objective,
    x0: Sequence[float] | np.ndarray,
    *,
    max_evals: int | None = None,
    callback: Callable[[Result], bool | None] | None = None,
    fmap: BatchObjective | None = None,
    **options,
) -> Result:
    """Minimises ``fun`` by the paper's Powell method (:class:`Powell` run by :func:`biped.optimize.loop.run`).

    Args:
      fun: the objective, ``fun(x) -> float`` for ``x`` of shape (n,).  NaN
        values are treated as ``+inf``.
      x0: the start point, shape (n,), finite.
      max_evals: the most distinct evaluations (default ``1000 * n``).
      callback: called with the run so far (a :class:`Result`) after every
        batch of evaluations; returning True stops the run.
      fmap: optional batch evaluator ``fmap(list_of_x) -> list_of_f``.  Every
        group of independent points (the two outer points of a new bracket)
        goes to it in one call; the result is identical with and without it.
      **options: fields of :class:`PowellParams` (``order``, ``d``,
        ``min_step``, ``xtol``, ``ftol``, ``maxiter``); an unknown one is an error.

    Returns:
      A :class:`Result`; ``x`` is the best point evaluated, ``trace`` holds a
      :class:`LineSearch` for every line search and an :class:`Iteration` for
      every iteration end, in order.

    Raises:
      BipedError: for bad arguments (see :class:`PowellParams` and
        :class:`Powell`), an unknown option, or ``max_evals`` below 1.
    """
    from biped.optimize import loop

    optimizer = Powell(x0, from_options(PowellParams, options, method=METHOD_NAME))
    max_evals = 1000 * len(optimizer.ask()[0]) if max_evals is None else check_count(max_evals, "max_evals")
    if callback is not None and not callable(callback):
        raise BipedError(f"callback must be callable or None, got {type(callback).__name__}")
    return loop.run(optimizer, fmap or loop.serial(fun), max_evals=max_evals, callback=callback)


def _replacement_pays(f0: float, fn: float, fe: float, biggest_decrease: float) -> bool:
    """The "usual conditions" for replacing a direction (Powell 1964; Numerical Recipes 10.5).

    Replace the direction of largest decrease ``Delta`` by ``P_N - P_0`` only if

        2 (f0 - 2 fN + fE) [(f0 - fN) - Delta]^2 < (f0 - fE)^2 Delta,

    i.e. if the decrease along the net direction is not mostly due to that one
    direction, so the set stays far from linearly dependent.  (``fE < f0`` is
    checked by the caller.)
    """
    lhs = 2.0 * (f0 - 2.0 * fn + fe) * ((f0 - fn) - biggest_decrease) ** 2
    rhs = (f0 - fe) ** 2 * biggest_decrease
    return bool(lhs < rhs)


def _after_trial(t, tol, probe, point, starts, trial) -> list[np.ndarray]:
    """Where the line search may go after evaluating ``trial`` in the bracket ``t``, most likely first.

    For each outcome (the trial no better than ``x1``, then better) the
    bracket's positions are known without the trial's value: if that bracket
    is below ``tol`` the search ends at its middle (``starts`` gives what
    comes next), else the next step is a probe or a golden-section point of
    it, or a parabola vertex, which depends on the value and is not listed.
    "No better" comes first: in the paper's experiment 148 of 161 trial
    points were no better than x1 (the fitness is rough at the scale of a
    closing bracket).
    """
    out: list[np.ndarray] = []
    for better in (False, True):
        four = sorted((*t, trial))
        k = four.index(trial if better else t[1])
        t0, t1, t2 = four[k - 1 : k + 2]
        if t2 - t0 <= tol:
            out += starts(point(t1))
            continue
        right_is_larger = t2 - t1 > t1 - t0
        out.append(point(t1 + (probe if right_is_larger else -probe)))
        out.append(point(t1 + GOLDEN_SECTION * (t2 - t1) if right_is_larger else t1 - GOLDEN_SECTION * (t1 - t0)))
    return out


def _is_bracket(f: tuple[float, float, float]) -> bool:
    """The paper's starting conditions ``f(x1) < f(x0)`` and ``f(x1) < f(x2)``, ties allowed on one side."""
    return f[1] <= f[0] and f[1] <= f[2] and (f[1] < f[0] or f[1] < f[2])


def fit_parabola(t: Sequence[float], f: Sequence[float]) -> tuple[float, float, float]:
    """The parabola ``g(t) = a t^2 + b t + c`` through three points.

    Args:
      t: three distinct abscissae.
      f: the values there.

    Returns:
      ``(a, b, c)``; its minimum, when ``a > 0``, is at ``-b / 2a``.
    """
    (t0, t1, t2), (f0, f1, f2) = t, f
    with np.errstate(all="ignore"):  # inf values give nan coefficients; the caller guards
        slope01 = (f1 - f0) / (t1 - t0)
        slope12 = (f2 - f1) / (t2 - t1)
        a = (slope12 - slope01) / (t2 - t0)
        b = slope01 - a * (t0 + t1)
        c = f0 - (a * t0 + b) * t0
    return float(a), float(b), float(c)


# --------------------------------------------------------------------------- input checks


def check_start_point(x0: Sequence[float] | np.ndarray) -> np.ndarray:
    """``x0`` as a float array of shape (n,), or BipedError naming what is wrong."""
    try:
        x = np.array(x0, dtype=float)
    except (TypeError, ValueError, OverflowError):  # OverflowError: an integer beyond the float range
        raise BipedError(f"x0 must be a 1-D array of numbers, got {x0!r}") from None
    if x.ndim != 1 or x.size == 0:
        raise BipedError(f"x0 must be a non-empty 1-D array, got shape {x.shape}; pass a flat vector")
    bad = np.flatnonzero(~np.isfinite(x))
    if bad.size:
        raise BipedError(f"x0 must be finite, got {x[bad[0]]!r} at index {bad[0]}; give finite start values")
    return x


def _check_order(order: Sequence[int] | None, n: int) -> list[int]:
    if order is None:
        return list(range(n))
    try:
        as_list = [operator.index(i) for i in order]
    except TypeError:
        raise BipedError(f"order must be a permutation of 0..{n - 1} (integers), got {order!r}") from None
    if sorted(as_list) != list(range(n)):
        raise BipedError(f"order must be a permutation of 0..{n - 1} (each index once), got {list(order)!r}")
    return as_list


