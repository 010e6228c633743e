"""Step-to-step control of a return map: input Jacobians by finite differences and the discrete LQR.

Nothing here knows about the biped (the tests check it on systems with a
known answer).  Around a fixed point, a return map with inputs ``u`` held
over one return is, to first order,

    x_{k+1} - x* = A (x_k - x*) + B u_k,

``A`` its Jacobian in the state (:func:`biped.analysis.floquet.floquet`) and
``B`` its Jacobian in the inputs (:func:`input_jacobian`).  The discrete LQR
gain ``K`` of :func:`dlqr` minimises ``sum_k x_k' Q x_k + u_k' R u_k`` for
``u_k = -K (x_k - x*)``; the closed loop's multipliers are the eigenvalues of
``A - B K``.  :mod:`biped.experiments.step_feedback` applies this to the
walk's Poincaré section.
"""

from __future__ import annotations

import dataclasses
from typing import Callable, Sequence

import numpy as np

from biped.analysis.floquet import sorted_eigenvalues
from biped.errors import BipedError


@dataclasses.dataclass(frozen=True)
class Dlqr:
    """A discrete LQR design.

    Attributes:
      gain: (m, n), K of ``u = -K x``.
      cost: (n, n), P, the solution of the discrete algebraic Riccati equation.
      open_loop: (n,) complex, the eigenvalues of A, largest magnitude first.
      closed_loop: (n,) complex, the eigenvalues of A - B K, largest magnitude first.
    """

    gain: np.ndarray
    cost: np.ndarray
    open_loop: np.ndarray
    closed_loop: np.ndarray

    @property
    def max_open_loop(self) -> float:
        return float(np.abs(self.open_loop[0])) if self.open_loop.size else float("nan")

    @property
    def max_closed_loop(self) -> float:
        return float(np.abs(self.closed_loop[0])) if self.closed_loop.size else float("nan")


def _matrix(value, name: str, shape: tuple[int | None, int | None]) -> np.ndarray:
    m = np.asarray(value, dtype=float)
    if m.ndim != 2 or any(want is not None and got != want for got, want in zip(m.shape, shape)):
        want = " x ".join("n" if w is None else str(w) for w in shape)
        raise BipedError(f"{name} must be a {want} matrix, got shape {m.shape}")
    if not np.all(np.isfinite(m)):
        raise BipedError(f"{name} must be finite (it has NaN or inf entries)")
    return m


def dlqr(a, b, q, r) -> Dlqr:
    """The discrete LQR gain of ``x' = A x + B u`` for the cost ``sum x' Q x + u' R u``.

    Args:
      a: (n, n).
      b: (n, m).
      q: (n, n), symmetric positive semi-definite.
      r: (m, m), symmetric positive definite.

    Returns:
      :class:`Dlqr`: ``K = (R + B' P B)^-1 B' P A``, P from
      :func:`scipy.linalg.solve_discrete_are`.

    Raises:
      BipedError: for mismatched shapes, non-finite entries, or a pair (A, B)
        the Riccati equation has no stabilising solution for.
    """
    from scipy import linalg

    a = _matrix(a, "A", (None, None))
    n = a.shape[0]
    if a.shape != (n, n):
        raise BipedError(f"A must be square, got shape {a.shape}")
    b = _matrix(b, "B", (n, None))
    m = b.shape[1]
    q = _matrix(q, "Q", (n, n))
    r = _matrix(r, "R", (m, m))
    if np.any(np.linalg.eigvalsh(0.5 * (r + r.T)) <= 0):
        raise BipedError("R must be positive definite (every input must cost something)")
    try:
        p = linalg.solve_discrete_are(a, b, q, r)
    except (ValueError, np.linalg.LinAlgError) as exc:
        raise BipedError(f"the discrete Riccati equation has no stabilising solution: {exc}") from None
    k = np.linalg.solve(r + b.T @ p @ b, b.T @ p @ a)
    return Dlqr(k, p, sorted_eigenvalues(a), sorted_eigenvalues(a - b @ k))


def input_jacobian(
    response: Callable[[np.ndarray], np.ndarray | None],
    inputs: Sequence[float],
    steps: Sequence[float],
    *,
    points: int = 1,
) -> tuple[np.ndarray, tuple[int, ...]]:
    """The Jacobian of ``response(u)`` in ``u`` at ``inputs`` by finite differences.

    Column ``j`` is the least-squares slope of ``response(u0 + t e_j)``
    against ``t`` over ``t = 0, +-steps[j], ..., +-points * steps[j]`` (the
    central difference for ``points = 1``); samples where the response is
    None (a robot that fell) are left out.

    Args:
      response: ``u -> y``, y of shape (n,), or None.
      inputs: (m,), u0.
      steps: (m,), > 0.
      points: step multiples per side (>= 1).

    Returns:
      ``(jacobian (n, m), failed)``: the columns with fewer than two samples are NaN and listed in ``failed``.

    Raises:
      BipedError: for bad steps or points, or a response that cannot be evaluated at ``inputs``.
    """
    u0 = np.asarray(inputs, dtype=float)
    h = np.asarray(steps, dtype=float)
    if u0.ndim != 1 or h.shape != u0.shape:
        raise BipedError(f"inputs and steps must be 1-D of the same length, got shapes {u0.shape} and {h.shape}")
    if not np.all(np.isfinite(h)) or np.any(h <= 0):
        raise BipedError("every finite-difference step must be finite and > 0")
    if isinstance(points, bool) or not isinstance(points, int) or points < 1:
        raise BipedError(f"points must be an integer >= 1, got {points!r}")
    y0 = response(u0)
    if y0 is None:
        raise BipedError("the response cannot be evaluated at the nominal inputs")
    y0 = np.asarray(y0, dtype=float)
    jac = np.zeros((y0.size, u0.size))
    failed = []
    for j in range(u0.size):
        ts, ys = [0.0], [y0]
        for k in range(1, points + 1):
            for sign in (1.0, -1.0):
                u = u0.copy()
                u[j] += sign * k * h[j]
                y = response(u)
                if y is not None:
                    ts.append(sign * k * h[j])
                    ys.append(np.asarray(y, dtype=float))
        if len(ts) < 2:
            failed.append(j)
            jac[:, j] = np.nan
            continue
        t = np.array(ts)
        design = np.column_stack([t, np.ones_like(t)])
        coef, *_ = np.linalg.lstsq(design, np.array(ys), rcond=None)
        jac[:, j] = coef[0]
    return jac, tuple(failed)
