"""Return maps of any system: Jacobians by finite differences, Floquet multipliers, convergence.

Nothing here knows about the biped or MuJoCo (the tests check these functions
on systems with a known answer); :mod:`biped.experiments.cycle` applies them
to the walk's Poincaré section (:mod:`biped.sim.section`).

* :func:`floquet`: the Jacobian of any map ``P: R^n -> R^n`` by central
  differences (or a least-squares line over several multiples of the step)
  and its eigenvalues, largest magnitude first, with standard errors and
  :func:`multiplier_interval` for the uncertainty of the largest;
* :func:`principal_floquet`: the same along the principal directions of a
  cloud of points around the fixed point (the directions the map's orbit
  actually moves in);
* :func:`convergence`: the distance of each section point to the fixed
  point in a scaled norm, and the step from which it stays within a tolerance.
"""

from __future__ import annotations

import dataclasses
from typing import Callable, Sequence

import numpy as np

from biped.errors import BipedError, check_finite_number


@dataclasses.dataclass(frozen=True)
class FloquetResult:
    """The linearisation of a return map at a point.

    Attributes:
      jacobian: (n, n), d P_i / d x_j in the map's own coordinates.
      multipliers: (n,) complex eigenvalues of ``jacobian``, largest magnitude first.
      residual: (n, n), the RMS misfit of each entry's line fit, in output
        units (0 where the fit has no spare samples, as a central difference).
      stderr: (n, n), each slope's standard error (0 where it has none).
      failed: indices of columns with no usable sample (NaN, and so are the multipliers).
      evaluations: how many times the map was called.
    """

    jacobian: np.ndarray
    multipliers: np.ndarray
    residual: np.ndarray
    stderr: np.ndarray
    failed: tuple[int, ...]
    evaluations: int

    @property
    def max_multiplier(self) -> float:
        """The largest |lambda| (NaN if a column failed or there is none)."""
        return float(np.abs(self.multipliers[0])) if self.multipliers.size else float("nan")


def sorted_eigenvalues(matrix: np.ndarray) -> np.ndarray:
    """The eigenvalues of ``matrix`` (n, n), largest magnitude first (all NaN if an entry is)."""
    matrix = np.asarray(matrix, dtype=float)
    if matrix.size == 0:
        return np.zeros(0, dtype=complex)
    if not np.all(np.isfinite(matrix)):
        return np.full(matrix.shape[0], np.nan, dtype=complex)
    values = np.linalg.eigvals(matrix).astype(complex)
    return values[np.lexsort((-values.imag, -values.real, -np.round(np.abs(values), 12)))]


def floquet(
    return_map: Callable[[np.ndarray], np.ndarray | None],
    point: Sequence[float],
    steps: Sequence[float],
    *,
    points: int = 1,
    retries: int = 0,
    shrink: float = 4.0,
    columns: Sequence[int] | None = None,
) -> FloquetResult:
    """The Jacobian of ``return_map`` at ``point`` by finite differences, and its eigenvalues.

    Column ``j`` is the slope of ``return_map(point + t e_j)`` against ``t``:
    with ``points = 1`` the central difference over ``t = +-steps[j]``; with
    ``points = m`` the least-squares line through ``t = 0`` and
    ``t = +-k steps[j]``, ``k = 1..m`` (the same for a linear map; for a map
    that is smooth only piecewise, the slope over the whole range).

    The map may return None where it cannot be evaluated (a robot that fell,
    a step off the smooth piece the caller wants).  A column with such a
    sample is evaluated again with its step divided by ``shrink``, up to
    ``retries`` times; then the samples it has are fitted (a central
    difference with one side missing becomes one-sided), and a column with
    none is marked failed.

    Args:
      return_map: ``P(x) -> x'``, arrays of shape (n,), or None.
      point: (n,), where to linearise (typically the fixed point).
      steps: (n,), each coordinate's step, > 0, in its own units.
      points: step multiples per side (>= 1).
      retries: how many times to shrink the step of a column with a missing sample.
      shrink: the factor a retried step is divided by (> 1).
      columns: differentiate only along these coordinates (default all); the
        others' columns are 0.

    Returns:
      :class:`FloquetResult`.

    Raises:
      BipedError: for mismatched shapes, non-positive steps, points < 1, or a
        map that cannot be evaluated at ``point``.
    """
    x0 = np.asarray(point, dtype=float)
    h = np.asarray(steps, dtype=float)
    if x0.ndim != 1 or h.shape != x0.shape:
        raise BipedError(f"point and steps must be 1-D of the same length, got shapes {x0.shape} and {h.shape}")
    if not np.all(np.isfinite(h)) or np.any(h <= 0):
        raise BipedError("every finite-difference step must be finite and > 0")
    if isinstance(points, bool) or not isinstance(points, int) or points < 1:
        raise BipedError(f"points must be an integer >= 1, got {points!r}")
    if not shrink > 1:
        raise BipedError(f"shrink must be > 1, got {shrink}")
    n = x0.size
    calls = 0

    def evaluate(x):
        nonlocal calls
        calls += 1
        y = return_map(x)
        return None if y is None else np.asarray(y, dtype=float)

    y0 = evaluate(x0)
    if y0 is None or y0.shape != x0.shape:
        raise BipedError(
            f"the return map must give an array of shape {x0.shape} at the linearisation point, got "
            f"{None if y0 is None else y0.shape}"
        )
    todo = range(n) if columns is None else sorted({int(j) for j in columns})
    jac = np.zeros((n, n))
    residual = np.zeros((n, n))
    stderr = np.zeros((n, n))
    failed = []
    for j in todo:
        step = h[j]
        for _attempt in range(retries + 1):
            ts, ys = [0.0], [y0]
            for k in range(1, points + 1):
                for sign in (1.0, -1.0):
                    x = x0.copy()
                    x[j] += sign * k * step
                    y = evaluate(x)
                    if y is not None:
                        ts.append(sign * k * step)
                        ys.append(y)
            if len(ts) == 2 * points + 1:
                break
            step /= shrink
        if len(ts) < 2:
            failed.append(j)
            jac[:, j] = np.nan
            continue
        t, y = np.array(ts), np.array(ys)
        if points == 1 and len(ts) == 3:  # the central difference, exactly
            jac[:, j] = (y[1] - y[2]) / (t[1] - t[2])
            continue
        design = np.column_stack([t, np.ones_like(t)])
        coef, *_ = np.linalg.lstsq(design, y, rcond=None)
        jac[:, j] = coef[0]
        if len(ts) > 2:
            misfit = y - design @ coef
            residual[:, j] = np.sqrt(np.mean(misfit**2, axis=0))
            stderr[:, j] = np.sqrt(np.sum(misfit**2, axis=0) / (len(ts) - 2) / np.sum((t - t.mean()) ** 2))
    return FloquetResult(jac, sorted_eigenvalues(jac), residual, stderr, tuple(failed), calls)


def multiplier_interval(
    result: FloquetResult, *, seed: int = 0, draws: int = 400, level: float = 0.68
) -> tuple[float, float] | None:
    """The central ``level`` range of max |lambda| over Jacobians redrawn within their standard errors.

    Each draw adds independent normal errors (each entry's ``stderr``) to
    the Jacobian.  Returns ``(low, high)``, or None for a Jacobian with NaNs.
    """
    jac = result.jacobian
    if jac.size == 0 or not np.all(np.isfinite(jac)):
        return None
    rng = np.random.default_rng(seed)
    largest = [np.abs(np.linalg.eigvals(jac + result.stderr * rng.standard_normal(jac.shape))).max() for _ in range(draws)]
    tail = 50 * (1 - level)
    low, high = np.percentile(largest, [tail, 100 - tail])
    return float(low), float(high)


@dataclasses.dataclass(frozen=True)
class PrincipalFloquet:
    """:func:`floquet` along the principal directions of a cloud of points.

    Attributes:
      result: the linearisation of the reduced map ``z -> V^T (P(c + V z) - c)``.
      directions: (n, r), the orthonormal directions V, largest spread first.
      spreads: (r,), the cloud's standard deviation along each.
      pinned: how many directions spread less than ``min_spread`` and were left out.
    """

    result: FloquetResult
    directions: np.ndarray
    spreads: np.ndarray
    pinned: int

    def mode(self, index: int = 0) -> np.ndarray:
        """(n,) the eigenvector of multiplier ``index`` in the full coordinates (real part),
        scaled so that its largest component is +1."""
        values, vectors = np.linalg.eig(self.result.jacobian)
        order = np.lexsort((-values.imag, -values.real, -np.round(np.abs(values), 12)))
        v = self.directions @ np.real(vectors[:, order[index]])
        return v / v[np.argmax(np.abs(v))]


def principal_floquet(
    return_map: Callable[[np.ndarray], np.ndarray | None],
    center: Sequence[float],
    cloud: Sequence[Sequence[float]],
    *,
    min_spread: float,
    step: float = 1.0,
    points: int = 4,
) -> PrincipalFloquet:
    """Linearises ``return_map`` at ``center`` along the directions ``cloud`` spreads in.

    The directions are the principal axes of ``cloud - center`` (k, n) whose
    standard deviation is at least ``min_spread``; along each, the slope is
    fitted over ``+-1..points`` times ``step`` times that deviation.

    Returns:
      :class:`PrincipalFloquet` (with r = 0 directions if the cloud does not spread).
    """
    c = np.asarray(center, dtype=float)
    pts = np.atleast_2d(np.asarray(cloud, dtype=float)) - c
    if pts.shape[1] != c.size:
        raise BipedError(f"cloud points must have {c.size} coordinates, got shape {pts.shape}")
    second = pts.T @ pts / max(1, pts.shape[0] - 1)
    values, vectors = np.linalg.eigh(second)
    order = np.argsort(-values)
    spreads = np.sqrt(np.clip(values[order], 0.0, None))
    keep = spreads >= min_spread
    directions, spreads = vectors[:, order][:, keep], spreads[keep]
    if not keep.any():
        empty = FloquetResult(np.zeros((0, 0)), np.zeros(0, dtype=complex), np.zeros((0, 0)), np.zeros((0, 0)), (), 0)
        return PrincipalFloquet(empty, directions, spreads, int(keep.size))

    def reduced(z):
        y = return_map(c + directions @ z)
        return None if y is None else directions.T @ (np.asarray(y, dtype=float) - c)

    result = floquet(reduced, np.zeros(spreads.size), step * spreads, points=points)
    return PrincipalFloquet(result, directions, spreads, int((~keep).sum()))


@dataclasses.dataclass(frozen=True)
class Convergence:
    """How a sequence of section points approaches a fixed point.

    Attributes:
      distances: (k,), each point's scaled RMS distance to the fixed point.
      tolerance: the distance below which a point counts as on the cycle.
      converged_step: the first index from which every later distance is
        within the tolerance (with at least ``min_tail`` points from there
        on), or None.
    """

    distances: np.ndarray
    tolerance: float
    converged_step: int | None

    @property
    def converged(self) -> bool:
        return self.converged_step is not None


def scaled_distance(points, fixed_point, scale) -> np.ndarray:
    """sqrt(mean_i ((x_i - x*_i) / scale_i)^2) for each row of ``points`` (k, n); shape (k,)."""
    diff = (np.atleast_2d(np.asarray(points, dtype=float)) - np.asarray(fixed_point, dtype=float)) / np.asarray(scale, dtype=float)
    return np.sqrt(np.mean(diff**2, axis=1))


def convergence(points, fixed_point, scale, *, tolerance: float, min_tail: int = 1) -> Convergence:
    """The distance of every point to ``fixed_point`` and the step from which it stays close.

    Args:
      points: (k, n) section points in order.
      fixed_point: (n,).
      scale: (n,), > 0, each coordinate's unit for the distance.
      tolerance: > 0, in the scaled RMS norm (:func:`scaled_distance`).
      min_tail: how many points at least must lie from the converged step on
        (a sequence that dips in at its very end has not shown that it stays).

    Returns:
      :class:`Convergence`.
    """
    tolerance = check_finite_number(tolerance, "tolerance")
    if tolerance <= 0:
        raise BipedError(f"tolerance must be > 0, got {tolerance}")
    scale = np.asarray(scale, dtype=float)
    if np.any(scale <= 0):
        raise BipedError("every scale must be > 0")
    pts = np.asarray(points, dtype=float)
    if pts.size == 0:
        return Convergence(np.zeros(0), tolerance, None)
    d = scaled_distance(pts, fixed_point, scale)
    outside = np.flatnonzero(~(d <= tolerance))  # NaN counts as outside
    first = 0 if outside.size == 0 else int(outside[-1]) + 1
    return Convergence(d, tolerance, first if d.size - first >= max(1, min_tail) else None)
