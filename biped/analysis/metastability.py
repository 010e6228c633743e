"""Metastability: the mean first-passage time (MFPT) of a walker that falls at a constant hazard.

Nothing here knows about the biped (the tests check these functions on
synthetic walkers and Markov chains whose answer is known);
:mod:`biped.experiments.metastability` applies them to walks on rough ground.

A *metastable* walker (Byl & Tedrake, "Metastable walking machines", 2009)
on stochastic terrain leaves its quasi-stationary distribution around the
limit cycle at a constant probability ``p`` per step, so the step on which it
falls is geometric, ``P(T = t) = (1 - p)^(t-1) p`` for ``t = 1, 2, ...``, and
its mean first-passage time is ``E[T] = 1 / p`` steps (the step that falls
counted, as in the Markov chain's ``(I - Q)^-1 1``).

* :func:`estimate_mfpt` estimates it from N independent walks, each either
  falling after k_i completed steps or still walking (right-censored) after
  n_i: the maximum-likelihood hazard is falls / steps at risk, so the MFPT
  is steps at risk / falls, with the exact (Clopper–Pearson) 95 % interval
  of a binomial proportion on falls over step-trials, inverted; with no fall
  only a one-sided lower bound (``MFPT >= ...``).  The first ``warmup`` steps
  of every walk are not at risk: a fall there is the start's transient, not
  metastability (counted apart as ``start_falls``); by the geometric law's
  memorylessness the steps after the warm-up have the same hazard.
* :func:`mfpt_of_chain` is the exact MFPT of an absorbing Markov chain,
  ``(I - Q)^-1 1``; :func:`quasi_stationary` its quasi-stationary
  distribution and the metastable MFPT ``1 / (1 - lambda)`` from its largest
  eigenvalue; :func:`first_passage_times` samples the chain (the test bed of
  the estimator).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Sequence

import numpy as np
from scipy import stats

from biped.errors import BipedError, check_count, check_finite_number

CONFIDENCE = 0.95  # the interval's coverage
METHOD = "Monte Carlo: geometric MLE (steps at risk / falls), exact Clopper-Pearson interval on falls per step"


@dataclasses.dataclass(frozen=True)
class MFPTEstimate:
    """The mean first-passage time of a walker from its walks, in steps.

    Attributes:
      estimate: steps, the MLE ``steps / falls`` (inf with no fall; NaN with no step at risk).
      low: steps, the interval's lower end (with no fall: the one-sided lower bound).
      high: steps, its upper end (inf with no fall).
      falls: walks that fell after the warm-up.
      steps: step-trials at risk (the steps after the warm-up, the falling step included).
      episodes: walks, the start falls included.
      method: how it was estimated, in words.
      censored: True when at least one walk was still walking at its end (right-censored).
      confidence: the interval's coverage (0.95).
      warmup: steps of each walk not at risk (the start's transient).
      start_falls: walks that fell within the warm-up (not in ``falls`` or ``steps``).
    """

    estimate: float
    low: float
    high: float
    falls: int
    steps: int
    episodes: int
    method: str = METHOD
    censored: bool = False
    confidence: float = CONFIDENCE
    warmup: int = 0
    start_falls: int = 0

    @property
    def lower_bound_only(self) -> bool:
        """True when no walk fell: the data bound the MFPT from below only (``low`` is one-sided)."""
        return self.falls == 0 and self.steps > 0

    @property
    def hazard(self) -> float:
        """The MLE fall probability per step, falls / steps (NaN with no step at risk)."""
        return self.falls / self.steps if self.steps else float("nan")

    def __str__(self) -> str:
        tail = f"{self.episodes} walks, {self.falls} falls, {self.steps} steps at risk"
        if self.warmup:
            tail += f" after the first {self.warmup} of each, {self.start_falls} start falls"
        if self.steps == 0:
            return f"MFPT unknown: no step at risk ({tail})"
        return f"MFPT {self.phrase(tail, '; ')}"

    def phrase(self, counts: str, sep: str = ", ") -> str:
        """The estimate in words, ``counts`` closing its parenthesis after ``sep``: "X steps (95 % interval
        L–H, counts)" or, when no walk fell, ">= L steps (one-sided 95 % bound, counts)".  Both this class's
        ``str`` and the rough-ground result's line (:mod:`biped.experiments.metastability`) are made here."""
        pct = f"{100 * self.confidence:g} %"
        low = format_steps(self.low, math.floor)
        if self.lower_bound_only:
            return f">= {low} steps (one-sided {pct} bound{sep}{counts})"
        return f"{format_steps(self.estimate)} steps ({pct} interval {low}\u2013{format_steps(self.high, math.ceil)}{sep}{counts})"

    def to_dict(self) -> dict:
        """Plain JSON types: the infinite and unknown ends are None."""
        out = dataclasses.asdict(self)
        for key in ("estimate", "low", "high"):
            if not math.isfinite(out[key]):
                out[key] = None
        out["lower_bound_only"] = self.lower_bound_only
        out["summary"] = str(self)
        return out


def format_steps(x: float, rounding=round) -> str:
    """A step count for reading: whole steps from 100 on, three significant digits below, "inf" for
    no bound; ``rounding`` is math.floor for a lower end and math.ceil for an upper one, so the
    printed interval holds the computed one."""
    if math.isinf(x):
        return "inf"
    if x >= 100:
        return str(int(rounding(x)))
    scale = 10.0 ** (2 - math.floor(math.log10(x))) if x > 0 else 1.0
    return f"{rounding(x * scale) / scale:.3g}"


def hazard_interval(falls: int, steps: int, *, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """The exact (Clopper–Pearson) interval of a per-step fall probability, ``falls`` of ``steps``.

    With no fall the interval is one-sided, ``[0, 1 - (1 - confidence)^(1/steps)]``
    (the "rule of three" ``3 / steps`` for 95 % and many steps); otherwise
    two-sided, each tail ``(1 - confidence) / 2``.

    Args:
      falls: >= 0 walks that fell.
      steps: >= falls step-trials (> 0).
      confidence: in (0, 1).

    Returns:
      (low, high), probabilities per step.
    """
    falls, steps = check_count(falls, "falls", minimum=0), check_count(steps, "steps", minimum=1)
    confidence = _check_confidence(confidence)
    if falls > steps:
        raise BipedError(f"falls ({falls}) cannot exceed the steps at risk ({steps}); each fall ends a step")
    alpha = 1.0 - confidence
    if falls == 0:
        return 0.0, float(1.0 - alpha ** (1.0 / steps))
    low = float(stats.beta.ppf(alpha / 2, falls, steps - falls + 1))
    high = 1.0 if falls == steps else float(stats.beta.ppf(1 - alpha / 2, falls + 1, steps - falls))
    return low, high


def clopper_pearson(successes: int, trials: int, *, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """The exact two-sided (Clopper–Pearson) interval of a binomial proportion, ``successes`` of ``trials``.

    Each tail holds at most ``(1 - confidence) / 2``: the ends are the Beta
    quantiles ``B(a/2; k, n-k+1)`` and ``B(1-a/2; k+1, n-k)``, 0 for ``k = 0``
    and 1 for ``k = n`` (where the other end is then ``(a/2)^(1/n)`` from it).
    Unlike :func:`hazard_interval` it stays two-sided at ``k = 0``: it is the
    interval of a survival fraction, where no side is special.

    Args:
      successes: >= 0, at most ``trials``.
      trials: > 0.
      confidence: in (0, 1).

    Returns:
      (low, high), proportions.
    """
    k, n = check_count(successes, "successes", minimum=0), check_count(trials, "trials", minimum=1)
    confidence = _check_confidence(confidence)
    if k > n:
        raise BipedError(f"successes ({k}) cannot exceed the trials ({n})")
    alpha = 1.0 - confidence
    low = 0.0 if k == 0 else float(stats.beta.ppf(alpha / 2, k, n - k + 1))
    high = 1.0 if k == n else float(stats.beta.ppf(1 - alpha / 2, k + 1, n - k))
    return low, high


def mfpt_from_counts(
    falls: int, steps: int, episodes: int, *, censored: bool, confidence: float = CONFIDENCE, warmup: int = 0,
    start_falls: int = 0, method: str = METHOD,
) -> MFPTEstimate:  # fmt: skip
    """The MFPT from counts: ``falls`` in ``steps`` step-trials at risk over ``episodes`` walks.

    The MFPT is ``1 / p``: the estimate ``steps / falls``, and the interval
    :func:`hazard_interval` inverted.  With ``steps == 0`` every end is NaN.
    """
    falls, steps = check_count(falls, "falls", minimum=0), check_count(steps, "steps", minimum=0)
    episodes = check_count(episodes, "episodes", minimum=0)
    confidence = _check_confidence(confidence)
    if steps == 0:
        nan = float("nan")
        return MFPTEstimate(nan, nan, nan, falls, 0, episodes, method, bool(censored), confidence, warmup, start_falls)
    p_low, p_high = hazard_interval(falls, steps, confidence=confidence)
    estimate = steps / falls if falls else math.inf
    high = 1.0 / p_low if p_low > 0 else math.inf
    return MFPTEstimate(
        float(estimate), float(1.0 / p_high), float(high), falls, steps, episodes, method, bool(censored),
        confidence, int(warmup), int(start_falls),
    )  # fmt: skip


def estimate_mfpt(
    steps: Sequence[int] | np.ndarray,
    fell: Sequence[bool] | np.ndarray,
    *,
    warmup: int = 0,
    confidence: float = CONFIDENCE,
    method: str = METHOD,
) -> MFPTEstimate:
    """The MFPT from independent walks (see the module doc).

    Walk i completed ``steps[i]`` steps (support exchanges) and then fell
    (``fell[i]``) or was stopped still walking (right-censored).  With
    ``warmup = K``: a walk that fell having completed fewer than K steps is a
    start fall (excluded); one that fell after k >= K contributes k - K + 1
    step-trials (the falling one included) and a fall; a censored walk
    contributes max(n - K, 0) step-trials.

    Args:
      steps: (N,) completed steps of each walk, integers >= 0.
      fell: (N,) whether each ended in a fall.
      warmup: K >= 0, the steps of each walk not at risk.
      confidence: the interval's coverage, in (0, 1).
      method: how the walks were obtained, for the result.

    Returns:
      :class:`MFPTEstimate`.

    Raises:
      BipedError: for steps that are not integers >= 0, a length mismatch, no walk, a bad warm-up.
    """
    trials, falls, start = _at_risk(steps, fell, warmup)
    return mfpt_from_counts(
        int(falls.sum()), int(trials.sum()), int(trials.size), censored=bool(np.any(~(falls | start))),
        confidence=confidence, warmup=warmup, start_falls=int(start.sum()), method=method,
    )  # fmt: skip


def _at_risk(steps, fell, warmup) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(trials, falls, start): each walk's step-trials at risk, whether it fell at its last one, and
    whether it was a start fall (see :func:`estimate_mfpt`); checks the walks."""
    k = np.asarray(steps)
    f = np.asarray(fell)
    if k.ndim != 1 or f.shape != k.shape:
        raise BipedError(f"steps and fell must be two lists of one length, got shapes {k.shape} and {f.shape}")
    if k.size == 0:
        raise BipedError("no walks to estimate the MFPT from; give at least one")
    if not np.issubdtype(k.dtype, np.integer) or np.any(k < 0):
        raise BipedError(f"steps must be integers >= 0, got {k.tolist()[:5]}...")
    if f.dtype != bool:
        raise BipedError(f"fell must be booleans, got dtype {f.dtype}")
    warmup = check_count(warmup, "warmup", minimum=0)
    k = k.astype(np.int64)
    start = f & (k < warmup)
    trials = np.where(f, k - warmup + 1, k - warmup)
    return np.where(start, 0, np.maximum(trials, 0)), f & ~start, start


@dataclasses.dataclass(frozen=True)
class HazardTest:
    """Is the hazard constant?  The falls of the early and the late step-trials compared.

    Attributes:
      split: the at-risk step that ends the early part (about half the step-trials on each side).
      early_falls, early_steps: falls and step-trials at risk in steps 1 .. split (after the warm-up).
      late_falls, late_steps: the same after it.
      p_value: two-sided, of the early falls given all falls (1.0 with no fall).
    """

    split: int
    early_falls: int
    early_steps: int
    late_falls: int
    late_steps: int
    p_value: float

    def __str__(self) -> str:
        rate = lambda f, n: f"{f}/{n}" if n else "-"  # noqa: E731
        return (f"constant hazard: falls per step {rate(self.early_falls, self.early_steps)} in steps 1-{self.split} "
                f"at risk, {rate(self.late_falls, self.late_steps)} after; p = {self.p_value:.2g}")  # fmt: skip


def constant_hazard_test(
    steps: Sequence[int] | np.ndarray, fell: Sequence[bool] | np.ndarray, *, warmup: int = 0
) -> HazardTest:
    """Tests the geometric model's one assumption: the same hazard early and late in a walk.

    The step-trials at risk are split at the step ``c`` where about half of
    them lie on each side (counted over every walk), and the falls in steps
    ``1 .. c`` are compared with the falls after.  Under a constant hazard,
    given the F falls, the early ones are binomial with F trials and the early
    share of the step-trials as probability (exact in the Poisson limit of a
    small hazard); the p-value is that binomial test's, two-sided.  A small p
    says the hazard changes along the walk (a start transient not yet over, or
    a gait that drifts), so the MFPT depends on the walks' length.

    Args:
      steps, fell, warmup: as :func:`estimate_mfpt` takes them.

    Returns:
      :class:`HazardTest`.
    """
    trials, falls, _ = _at_risk(steps, fell, warmup)
    total = int(trials.sum())
    if total == 0:
        return HazardTest(0, 0, 0, 0, 0, 1.0)
    exposure = np.cumsum(np.bincount(trials, minlength=int(trials.max()) + 1)[::-1])[::-1][1:]  # walks at risk at step j
    split = int(np.searchsorted(np.cumsum(exposure), total / 2) + 1)
    early_steps = int(np.minimum(trials, split).sum())
    early_falls = int(np.sum(falls & (trials <= split)))
    n_falls = int(falls.sum())
    p = 1.0 if n_falls == 0 else float(stats.binomtest(early_falls, n_falls, early_steps / total).pvalue)
    return HazardTest(split, early_falls, early_steps, n_falls - early_falls, total - early_steps, p)


def _check_confidence(confidence) -> float:
    confidence = check_finite_number(confidence, "confidence")
    if not 0.0 < confidence < 1.0:
        raise BipedError(f"confidence must lie in (0, 1), got {confidence!r}; 0.95 is a 95 % interval")
    return confidence


# --- absorbing Markov chains: the case whose answer is known --------------------------------


def _check_substochastic(q) -> np.ndarray:
    q = np.asarray(q, dtype=float)
    if q.ndim != 2 or q.shape[0] != q.shape[1] or q.size == 0:
        raise BipedError(f"Q must be a square (n, n) matrix, got shape {q.shape}")
    rows = q.sum(axis=1)
    if not np.all(np.isfinite(q)) or np.any(q < 0) or np.any(rows > 1 + 1e-12):
        raise BipedError("Q must hold probabilities >= 0 whose rows sum to <= 1 (the rest is the fall)")
    return q


def mfpt_of_chain(q) -> np.ndarray:
    """The exact MFPT from each transient state of an absorbing chain: ``(I - Q)^-1 1``.

    Args:
      q: (n, n) transitions among the n transient states (row i to column j);
        row i's missing mass ``1 - sum_j Q_ij`` is the fall from state i.

    Returns:
      (n,) the expected steps to absorption from each state, the absorbing step included.

    Raises:
      BipedError: if Q is not substochastic or absorption is not certain (I - Q singular).
    """
    q = _check_substochastic(q)
    a = np.eye(q.shape[0]) - q
    if np.linalg.cond(a) > 1e14:
        raise BipedError("I - Q is singular: some states never fall, so their MFPT is infinite")
    return np.linalg.solve(a, np.ones(q.shape[0]))


def quasi_stationary(q) -> tuple[float, np.ndarray]:
    """The largest eigenvalue of Q and its left eigenvector as a distribution (the quasi-stationary one).

    A walker that has not fallen for long is distributed as that vector,
    whatever its start, and then falls with probability ``1 - lambda`` per
    step: its MFPT is ``1 / (1 - lambda)`` (Byl & Tedrake's metastable MFPT).

    Returns:
      (lambda, (n,) distribution summing to 1).
    """
    q = _check_substochastic(q)
    values, vectors = np.linalg.eig(q.T)
    i = int(np.argmax(values.real))
    v = np.abs(vectors[:, i].real)
    return float(values[i].real), v / v.sum()


def first_passage_times(
    q, start: int | np.ndarray, *, episodes: int, horizon: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Samples ``episodes`` walks of the chain Q from ``start`` for at most ``horizon`` steps.

    Args:
      q: (n, n) substochastic transitions (:func:`mfpt_of_chain`).
      start: a state, or (n,) a distribution to draw each start from.
      episodes: how many walks.
      horizon: steps after which a walk is stopped (right-censored).
      rng: the randomness.

    Returns:
      Two (episodes,) arrays, the completed steps of each walk (a fall's own step
      not counted, as :func:`estimate_mfpt` takes them) and whether it fell.
    """
    q = _check_substochastic(q)
    episodes, horizon = check_count(episodes, "episodes"), check_count(horizon, "horizon")
    n = q.shape[0]
    full = np.hstack([q, 1.0 - q.sum(axis=1, keepdims=True)])  # column n: the fall
    cumulative = np.cumsum(full, axis=1)
    cumulative[:, -1] = 1.0
    if np.ndim(start) == 0:
        state = np.full(episodes, int(start))
    else:
        state = rng.choice(n, size=episodes, p=np.asarray(start, dtype=float))
    steps = np.zeros(episodes, dtype=np.int64)
    fell = np.zeros(episodes, dtype=bool)
    alive = np.ones(episodes, dtype=bool)
    for _ in range(horizon):
        idx = np.flatnonzero(alive)
        if not idx.size:
            break
        u = rng.random(idx.size)
        nxt = (u[:, None] > cumulative[state[idx]]).sum(axis=1)
        falls = nxt == n
        fell[idx[falls]] = True
        alive[idx[falls]] = False
        ok = idx[~falls]
        state[ok] = nxt[~falls]
        steps[ok] += 1
    return steps, fell
