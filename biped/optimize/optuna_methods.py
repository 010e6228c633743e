"""Optuna's samplers as ask/tell optimisers: the Gaussian-process sampler and TPE.

Optuna already speaks ask/tell (``study.ask`` / ``study.tell``), so
:class:`OptunaSampler` forwards to a study of its own, in memory: each of our
asks is ``batch`` of Optuna's trials, each tell closes them with their values.
The search space is a box around the start, ``x0 - spread .. x0 + spread`` in
every coordinate (the learning layer's coordinates: one unit is 25 % of each
start value, so the default ``spread = 2`` lets every gain move by half its
start value); ``x0`` itself is the first trial (``study.enqueue_trial``), so it
is the run's first evaluation as for every method.

* ``"optuna-gp"``: :class:`optuna.samplers.GPSampler`, Bayesian optimisation
  (a Matern-5/2 Gaussian process, log expected improvement maximised by
  L-BFGS-B).  It needs PyTorch (the CPU build is enough).  Fitting the model
  grows with the number of points told (its cost per ask is measured on
  :doc:`/results/optuna`).
* ``"optuna-tpe"``: :class:`optuna.samplers.TPESampler`, multivariate
  tree-structured Parzen estimators; no PyTorch, and far cheaper per ask.

Both are optional: ``pip install -e ".[bo]"`` installs Optuna and PyTorch's CPU
build; without them, choosing the method is a one-line error naming that
command.  Determinism: the sampler's seed is drawn from the run's
``numpy.random.Generator``, Optuna's own random states come from it alone, and
PyTorch runs on one thread inside the GP (Optuna's own setting), so the same
seed gives the same points, bit for bit, and a run resumed from its journal
replays the same asks.  Optuna's log lines and warnings (a ``+inf`` clipped
for the GP fit, experimental features) are silenced: progress is biped's own.
"""

from __future__ import annotations

import contextlib
import dataclasses
import importlib
import logging
import warnings
from typing import Any, Iterator

import numpy as np

from biped.errors import BipedError, check_count
from biped.optimize.base import Generation, Optimizer
from biped.optimize.population import _check_step
from biped.settings import setting

#: The command that installs what the Optuna methods need (pyproject's ``bo`` extra).
INSTALL = 'pip install -e ".[bo]"'
#: A sampler that proposes only points evaluated before this many asks in a row has
#: settled: the run stops there (the loop would serve them from memory for ever).
MAX_REPEATED_ASKS = 25  # asks


@dataclasses.dataclass(frozen=True)
class OptunaParams:
    """The options of an Optuna sampler run, each declared once.

    Raises:
      BipedError: for ``spread <= 0`` or above the step limit, ``n_startup_trials < 1`` or ``batch < 1``.
    """

    spread: float = setting(
        2.0, unit="units of x", doc="Half-width of the search box around x0: every coordinate is searched in "
        "x0 - spread .. x0 + spread (in biped learn, 2 units is 50 % of each start value).")
    n_startup_trials: int = setting(
        10, unit="evaluations", doc="Evaluations, x0 included, before the sampler models the objective; "
        "the others are drawn uniformly in the box (Optuna's default).")
    batch: int = setting(
        1, unit="", doc="Points per ask, evaluated at once; the sampler treats those still running as "
        "pending (Optuna's GP: their posterior mean; TPE: constant liar). 1 is sequential.")

    def __post_init__(self):
        object.__setattr__(self, "spread", _check_step(self.spread, "spread"))
        object.__setattr__(self, "n_startup_trials", check_count(self.n_startup_trials, "n_startup_trials"))
        object.__setattr__(self, "batch", check_count(self.batch, "batch"))


@dataclasses.dataclass(frozen=True)
class OptunaGPParams(OptunaParams):
    """The options of ``optuna-gp`` (:class:`optuna.samplers.GPSampler`)."""


@dataclasses.dataclass(frozen=True)
class OptunaTPEParams(OptunaParams):
    """The options of ``optuna-tpe`` (:class:`optuna.samplers.TPESampler`, multivariate)."""


#: What each sampler imports, for the message of a missing install.
REQUIRES = {"gp": ("optuna", "torch"), "tpe": ("optuna",)}


def check_installed(kind: str, method: str) -> None:
    """Raises a one-line BipedError naming :data:`INSTALL` unless the modules ``kind`` needs import."""
    missing = []
    for module in REQUIRES[kind]:
        try:
            importlib.import_module(module)
        except ImportError:
            missing.append(module)
    if missing:
        raise BipedError(f"optimizer {method!r} needs {' and '.join(missing)}, which is not installed; "
                         f"install it with: {INSTALL}")  # fmt: skip


@contextlib.contextmanager
def _quiet() -> Iterator[None]:
    """Optuna's log lines (a study created, each trial finished) and warnings held back, then restored."""
    logger = logging.getLogger("optuna")
    level = logger.level
    logger.setLevel(logging.ERROR)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            yield
    finally:
        logger.setLevel(level)


class OptunaSampler(Optimizer):
    """An Optuna sampler in a box around ``x0``, through ``study.ask`` / ``study.tell``.

    The first ask is ``[x0]`` (an enqueued trial); then each ask is ``batch``
    new trials.  Values are told as given (``+inf`` for a failed evaluation;
    Optuna's GP clips it to the worst finite value).  Its only stopping test:
    :data:`MAX_REPEATED_ASKS` asks in a row that propose nothing new.

    Args:
      kind: ``"gp"`` or ``"tpe"``.
      x0: the start point and the box's centre, shape (n,).
      rng: where the sampler's seed comes from.
      params: the method's constants (:class:`OptunaParams`).
      max_evals: the run's budget (a batch is never larger than what is left).

    Raises:
      BipedError: if Optuna (or, for the GP, PyTorch) is not installed.
    """

    def __init__(self, kind: str, x0: np.ndarray, rng: np.random.Generator, params: OptunaParams, *, max_evals: int):
        super().__init__()
        self.name = f"optuna-{kind}"
        check_installed(kind, self.name)
        import optuna

        self.params = params
        self._x0 = np.array(x0, dtype=float)
        self._names = [f"x{i}" for i in range(self._x0.size)]
        self._space = {
            name: optuna.distributions.FloatDistribution(float(c - params.spread), float(c + params.spread))
            for name, c in zip(self._names, self._x0)
        }
        seed = int(rng.integers(2**31 - 1))
        with _quiet():
            if kind == "gp":
                sampler = optuna.samplers.GPSampler(seed=seed, n_startup_trials=params.n_startup_trials)
            else:
                sampler = optuna.samplers.TPESampler(seed=seed, n_startup_trials=params.n_startup_trials,
                                                     multivariate=True, constant_liar=True)  # fmt: skip
            self._study = optuna.create_study(sampler=sampler, direction="minimize")
            self._study.enqueue_trial(dict(zip(self._names, self._x0.tolist())))
        self._max_evals = int(max_evals)
        self._pending: list[Any] = []  # the trials of the last ask, in order
        self._repeats = 0  # asks in a row that proposed no new point

    def ask(self) -> list[np.ndarray]:
        k = 1 if self.nfev == 0 else max(1, min(self.params.batch, self._max_evals - self.nfev))
        with _quiet():
            self._pending = [self._study.ask(self._space) for _ in range(k)]
        return [np.array([t.params[name] for name in self._names], dtype=float) for t in self._pending]

    def tell(self, points, values, records=None) -> None:
        new = self._count_new(points)
        self._repeats = 0 if new else self._repeats + 1
        with _quiet():
            for trial, value in zip(self._pending, values):
                self._study.tell(trial, float(value))
        first, self._pending = self._pending[0].number == 0, []
        if not first:  # x0 alone is no iteration, as for CMA-ES
            self.nit += 1
            self.trace.append(Generation(self.nit, self.nfev, float(min(values)), self.params.spread))

    def stop(self) -> bool:
        if self._repeats < MAX_REPEATED_ASKS:
            return False
        self.success = True
        self.message = (f"{self.name} proposed only points evaluated before, {MAX_REPEATED_ASKS} asks in a row: "
                        "it has settled")  # fmt: skip
        return True
