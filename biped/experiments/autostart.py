"""An automatic start: gains that walk a few steps, found without hand tuning.

The paper tuned its start P0 by hand "so that the robot would not fall for
two steps" (section V): Powell's method only improves a gait that already
walks, because a start that falls at once gives line searches nothing to
climb.  :func:`find_start` replaces the hand tuning by a cheap global search:

1. **Sample.**  Every gain is drawn independently and uniformly from the
   range in :data:`RANGES`: in log space for the gains (they are scale-free
   and their plausible values span one to three decades), in linear space
   for the two angle setpoints (less than a decade, with a natural zero).
   The ranges come from the robot's physics and each variable's duty in
   Table II, not from ``p0`` or ``walker``; the table gives every bound's
   reason.  Sample ``k`` is row ``k`` of ``default_rng(seed).random((n, 13))``
   mapped through the ranges, so the sequence does not depend on the budget
   or the batch size: a larger budget only appends samples.
2. **Evaluate** the samples in batches of ``batch`` (16) through an evaluator
   (serial, a process pool or Ray; the batch size is fixed, not the worker
   count, so the result does not depend on where it runs).
3. **Keep the best** by :func:`rank_key`: first the forward steps up to
   ``min_steps`` (a step counts only while the robot advances at least
   :data:`MIN_STEP_LENGTH` per step, so stepping in place or backwards does not
   count), then the balance time T_b (a start that stays up longer), then
   all forward steps, then the distance.  Ties go to the earlier sample.
4. **Stop** after the first batch in which a sample walks ``min_steps``
   forward steps, and return the best so far; if ``budget`` samples are
   spent first, raise :class:`StartNotFound` (a BipedError) naming the best.

Measured on the default robot (5.5 s episodes, these ranges, 300 samples):
30 % of the samples take 3 or more forward steps and 8 % walk the whole
episode, so the first batch of 16 almost always succeeds, and its best
sample walks the whole episode about three times in four.  The paper
reports the opposite for its ADAMS model ("starting from these [random]
points will not lead to a stable walking"); our controller's load-following
support-ankle bound makes this robot far more forgiving.

Resume.  The search is deterministic by seed, so a resumed ``biped learn
--start auto`` finds the same start.  It is also journaled
(``autostart.sqlite`` in the run folder, the same SQLite journal as the
learning's), so the replay simulates nothing; the journal records the
search's settings and refuses to serve a search with other ones.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from biped.control.gains import NAMES, Gains
from biped.errors import BipedError, check_count
from biped.evaluate.base import Evaluator
from biped.evaluate.registry import make_evaluator
from biped.evaluate.objective import GaitObjective
from biped.experiments.journal import Journal
from biped.experiments.runfolder import RunFolder
from biped.criteria import PAPER_WEIGHTS, FitnessConfig, check_weights
from biped.optimize import loop
from biped.optimize.base import Optimizer
from biped.sim.config import SimConfig
from biped.sim.gait import MIN_STEP_LENGTH, forward_steps

#: The auto start's search journal and report in a ``biped learn`` run folder.
SEARCH_JOURNAL_NAME = "autostart.sqlite"
REPORT_NAME = "autostart.json"

DEFAULT_MIN_STEPS = 3  # steps the start must walk (the paper's P0 walked 2)
DEFAULT_BUDGET = 256  # samples; at the measured 30 % success per sample the chance to fail is ~1e-40
DEFAULT_BATCH = 16  # samples per evaluator call


@dataclasses.dataclass(frozen=True)
class GainRange:
    """Where :func:`find_start` samples one gain.

    Attributes:
      name: the gain (a :data:`biped.control.gains.NAMES` entry).
      low, high: the bounds, in ``unit``.
      log: sample uniformly in log space (True) or linearly (False).
      unit: the gain's unit.
      reason: why these bounds, from the robot's physics and Table II.
    """

    name: str
    low: float
    high: float
    log: bool
    unit: str
    reason: str

    def sample(self, u: np.ndarray) -> np.ndarray:
        """Maps uniform numbers ``u`` in [0, 1) to values in [low, high)."""
        if self.log:
            return np.exp(math.log(self.low) + u * (math.log(self.high) - math.log(self.low)))
        return self.low + u * (self.high - self.low)


# Robot numbers behind the bounds (default RobotSpec, Table I): total mass 13.3 kg;
# hip and ankle motor limits 40 and 20 N m; the support foot tips at 5.9 N m
# (heel) and 12.4 N m (toe); the straight swing leg has 0.45 kg m^2 about the
# hip and a gravity stiffness m g l of 10.3 N m/rad; the torso has 0.26 kg m^2
# about the hip and a gravity stiffness of 5.4 N m/rad; the ankle has 2 N m s/rad
# of damping.  At 0.75 m/s the stance leg turns at about 1.4 rad/s and a step
# lasts about 0.5 s; the integrators reset at every role change, so each one
# integrates for about one step.  The integral gains follow one rule: ki * 0.5 s
# goes from 2.5 % of the lowest to 25 % of the highest proportional gain of the
# same law (from negligible to a quarter of the P term within one step).
RANGES: tuple[GainRange, ...] = (
    GainRange("kp1", 2.0, 100.0, True, "N m/rad",
              "swing ankle: the foot-pitch error closes with time constant 2 N m s/rad / kp1, "
              "from 1 s (slower than a swing) to 20 ms (seven control ticks)"),
    GainRange("ki1", 0.1, 50.0, True, "N m/(rad s)", "the integral rule over kp1's range"),
    GainRange("ka1", 5.0, 200.0, True, "N m/rad",
              "support ankle: at a 0.3 rad lean it asks for 1.5 N m (a quarter of the heel's tipping torque); "
              "at the 0.05 rad 'near vertical' tolerance, 10 N m (the toe's tipping torque)"),
    GainRange("kw1", 1.0, 50.0, True, "N m s/rad",
              "support ankle: at the stance leg's 1.4 rad/s, from 1.4 N m (a quarter of the heel's tipping "
              "torque) to 70 N m (far past the tipping bounds: the leg's motion is locked)"),
    GainRange("kw2", 0.2, 20.0, True, "N m s/rad",
              "swing hip speed loop: time constant 0.45 kg m^2 / kw2 from 2 s (practically off) "
              "to 22 ms (seven control ticks)"),
    GainRange("kp2", 2.0, 200.0, True, "N m/rad",
              "swing hip: from a fifth of the leg's 10.3 N m/rad gravity stiffness (a ballistic swing) "
              "to 40 N m (the hip limit) at 0.2 rad of error, a 0.15 s swing"),
    GainRange("ki2", 0.1, 100.0, True, "N m/(rad s)", "the integral rule over kp2's range"),
    GainRange("theta_sp2", 0.1, 0.7, False, "rad",
              "gait angle: a step of 2 x 0.55 m x sin(theta) from 0.11 m (a shuffle) to 0.71 m "
              "(longer than the leg)"),
    GainRange("omega_sp2", 1.0, 10.0, True, "rad/s",
              "swing speed: the thigh crosses 0.2-1.4 rad in a 0.2-0.6 s swing, "
              "1-7 rad/s on average, a peak up to 10"),
    GainRange("kp3", 8.0, 200.0, True, "N m/rad",
              "support hip: above the torso's 5.4 N m/rad gravity stiffness (1.5 times it, or the torso "
              "topples) up to 40 N m (the hip limit) at 0.2 rad of error"),
    GainRange("ki3", 0.4, 100.0, True, "N m/(rad s)", "the integral rule over kp3's range"),
    GainRange("theta_sp3", 0.0, 0.3, False, "rad",
              "torso lean: from upright to 17 deg forward, where the torso's centre of mass sits "
              "3 cm ahead of the hip (more than a walking human leans)"),
    GainRange("kpo", 3.0, 100.0, True, "N m/rad",
              "push-off: the new support leg leans back 0.2-0.4 rad at heel strike; from 1 N m at 0.3 rad "
              "to the 20 N m ankle limit at 0.2 rad"),
)  # fmt: skip
assert tuple(r.name for r in RANGES) == NAMES  # Table II order, one range per gain


def sample_gains(rng: np.random.Generator, n: int, ranges: Sequence[GainRange] = RANGES) -> np.ndarray:
    """``n`` gains vectors drawn from ``ranges``, shape (n, 13), Table II order.

    Row ``k`` depends only on the generator's state and ``k``, so ``n`` draws
    in batches give the same rows as one draw of ``n``.
    """
    u = rng.random((int(n), len(ranges)))
    return np.column_stack([r.sample(u[:, j]) for j, r in enumerate(ranges)])


def rank_key(summary: Mapping[str, Any], min_steps: int) -> tuple[float, ...]:
    """The search's criterion (larger is better); see the module docstring."""
    steps = forward_steps(summary)
    return (min(steps, min_steps), float(summary["balance_time_s"]), steps, float(summary["distance_m"]))


@dataclasses.dataclass(frozen=True)
class StartReport:
    """What :func:`find_start` did.

    Attributes:
      seed, min_steps, budget, batch: the search's settings.
      found: a sample walked ``min_steps`` forward steps.
      evaluations: samples evaluated (journaled ones included).
      simulated: of which this call simulated.
      index: the best sample's index in the sequence (0-based).
      gains: the best sample.
      fitness: its criteria and F_t (eqs. 6-16).
      summary: its walk summary.
    """

    seed: int
    min_steps: int
    budget: int
    batch: int
    found: bool
    evaluations: int
    simulated: int
    index: int
    gains: Gains
    fitness: dict[str, float]
    summary: dict[str, Any]

    def describe(self) -> str:
        """One line, e.g. ``found after 16 samples (seed 0): sample 5 walks 7 steps, the whole 5.5 s``."""
        s = self.summary
        how = f"the whole {s['duration_s']:g} s" if not s["fell"] else f"falls at {s['balance_time_s']:.2f} s"
        what = f"sample {self.index} walks {forward_steps(s)} forward steps ({s['distance_m']:.2f} m), {how}"
        if self.found:
            return f"found after {self.evaluations} samples (seed {self.seed}): {what}"
        return f"none of {self.evaluations} samples walks {self.min_steps} steps (seed {self.seed}); best: {what}"

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["gains"] = self.gains.to_dict()
        d["forward_steps"] = forward_steps(self.summary)
        return d


class StartNotFound(BipedError):
    """No sample walked ``min_steps`` steps within the budget; ``report`` holds the best."""

    def __init__(self, report: StartReport):
        s = report.summary
        ending = f"falls at {s['balance_time_s']:.2f} s" if s["fell"] else "stays up"
        super().__init__(
            f"the automatic start found no gains walking {report.min_steps} steps in {report.budget} samples "
            f"(seed {report.seed}); the best walks {forward_steps(s)} forward steps and {ending}; "
            "try another --seed or a start gain set"
        )
        self.report = report




def search_identity(
    *,
    seed: int,
    budget: int,
    min_steps: int,
    batch: int,
    sim: SimConfig,
    fitness_config: FitnessConfig,
    weights: Sequence[float],
    ranges: Sequence[GainRange] = RANGES,
) -> dict[str, Any]:
    """Every setting that decides a search's samples and their records (the journal's ``search`` meta)."""
    return json.loads(json.dumps({
        "seed": seed, "budget": budget, "min_steps": min_steps, "batch": batch,
        "min_step_length": MIN_STEP_LENGTH,
        "ranges": [[r.name, r.low, r.high, r.log] for r in ranges],
        "sim": sim.to_dict(), "fitness": fitness_config.to_dict(), "weights": list(weights),
    }))  # fmt: skip


def find_start(
    *,
    seed: int,
    sim: SimConfig | None = None,
    fitness_config: FitnessConfig | None = None,
    weights: Sequence[float] = PAPER_WEIGHTS,
    budget: int = DEFAULT_BUDGET,
    min_steps: int = DEFAULT_MIN_STEPS,
    batch: int = DEFAULT_BATCH,
    ranges: Sequence[GainRange] = RANGES,
    executor: str = "process",
    workers: int | None = None,
    address: str | None = None,
    evaluator: Evaluator | None = None,
    journal: Journal | None = None,
    progress: Callable[[int, StartReport], None] | None = None,
) -> tuple[Gains, StartReport]:
    """Finds gains that walk at least ``min_steps`` forward steps, by random search.

    Args:
      seed: the sample sequence's seed (integer >= 0).
      sim: what each sample simulates (default ``SimConfig()``, the 5.5 s episode).
      fitness_config, weights: how each sample's fitness is computed (only
        recorded; the criterion is :func:`rank_key`).
      budget: the most samples to evaluate.
      min_steps: forward steps the start must walk.
      batch: samples per evaluator call (fixed, so the result does not depend
        on the executor).
      ranges: one :class:`GainRange` per gain, Table II order.
      executor, workers, address: the evaluator to create (see
        :func:`biped.evaluate.base.make_evaluator`) unless ``evaluator`` is given.
      evaluator: an open evaluator whose ``fn`` maps a gains vector to a
        :class:`~biped.evaluate.objective.GaitObjective` record.
      journal: where the samples are journaled and looked up (resume); its
        ``search`` meta must match this search's settings.
      progress: called after every batch as ``progress(evaluated, best_report)``.

    Returns:
      ``(gains, report)``.

    Raises:
      StartNotFound: (a BipedError) if ``budget`` samples are spent first.
      BipedError: for bad settings, or a journal of another search.
    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise BipedError(f"the automatic start's seed must be an integer >= 0, got {seed!r}")
    seed = int(seed)
    budget = check_count(budget, "the automatic start's budget")
    min_steps = check_count(min_steps, "the automatic start's min_steps")
    batch = check_count(batch, "the automatic start's batch")
    if tuple(r.name for r in ranges) != NAMES:
        raise BipedError(f"the automatic start needs one range per gain, in the order {' '.join(NAMES)}")
    sim = sim or SimConfig()
    fitness_config = fitness_config or FitnessConfig()
    weights = check_weights(weights)
    if journal is not None:
        identity = search_identity(seed=seed, budget=budget, min_steps=min_steps, batch=batch, sim=sim,
                                   fitness_config=fitness_config, weights=weights, ranges=ranges)
        stored = journal.get_meta("search")
        if stored is None:
            journal.set_meta("search", identity)
        elif stored != identity:
            raise BipedError(
                f"{journal.path} journals an automatic-start search with other settings; remove it or use another folder"
            )

    search = StartSearch(np.random.default_rng(seed), budget=budget, batch=batch, min_steps=min_steps, ranges=ranges)

    def report_progress(result) -> None:
        if progress is not None:
            progress(search.evaluated, search.report(seed, simulated=result.evaluated))

    def run(ev: Evaluator):
        return loop.run(search, ev.map, max_evals=budget, value=_negative_fitness,
                        store=journal if journal is not None else loop.MemoryStore(),
                        callback=report_progress, workers=1)  # fmt: skip

    if evaluator is not None:
        result = run(evaluator)
    else:
        objective = GaitObjective(sim=sim, fitness=fitness_config, weights=weights)
        with make_evaluator(executor, objective, workers=workers, address=address) as ev:
            result = run(ev)
    report = search.report(seed, simulated=result.evaluated)
    if not report.found:
        raise StartNotFound(report)
    return report.gains, report


def _negative_fitness(record: Mapping[str, Any]) -> float:
    return -record["fitness"]["F_t"]


class StartSearch(Optimizer):
    """The search of :func:`find_start` as an ask/tell optimiser: batches of samples, kept by :func:`rank_key`.

    It ranks by the walk summaries (the records the loop tells it), not by the
    fitness, and stops after the first batch in which a sample walks
    ``min_steps`` forward steps, or once ``budget`` samples are spent.
    """

    name = "auto-start"

    def __init__(self, rng: np.random.Generator, *, budget: int, batch: int, min_steps: int, ranges: Sequence[GainRange]):
        super().__init__()
        self._rng, self._budget, self._batch, self._min_steps, self._ranges = rng, budget, batch, min_steps, ranges
        self.evaluated = 0
        self._best: dict[str, Any] = {}

    @property
    def found(self) -> bool:
        return bool(self._best) and self._best["key"][0] >= self._min_steps

    def ask(self) -> list[np.ndarray]:
        return list(sample_gains(self._rng, min(self._batch, self._budget - self.evaluated), self._ranges))

    def tell(self, points, values, records=None) -> None:
        self._count_new(points)
        for x, record in zip(points, records):
            key = rank_key(record["summary"], self._min_steps)
            if not self._best or key > self._best["key"]:
                self._best = {"key": key, "x": np.array(x), "record": record, "index": self.evaluated}
            self.evaluated += 1
        self.nit += 1

    def stop(self) -> bool:
        if self.found:
            self.success, self.message = True, f"a sample walks {self._min_steps} forward steps"
        elif self.evaluated >= self._budget:
            self.success, self.message = False, f"no sample of {self._budget} walks {self._min_steps} forward steps"
        else:
            return False
        return True

    def report(self, seed: int, *, simulated: int) -> StartReport:
        """What the search found so far."""
        record = self._best["record"]
        return StartReport(
            seed=seed, min_steps=self._min_steps, budget=self._budget, batch=self._batch, found=self.found,
            evaluations=self.evaluated, simulated=simulated, index=self._best["index"],
            gains=Gains.from_vector(self._best["x"]), fitness=dict(record["fitness"]), summary=dict(record["summary"]),
        )  # fmt: skip


def search_start_in(
    folder: str | Path,
    *,
    seed: int,
    sim: SimConfig | None,
    fitness_config: FitnessConfig | None,
    weights: Sequence[float],
    executor: str = "process",
    workers: int | None = None,
    address: str | None = None,
    **search: Any,
) -> tuple[Gains | None, StartReport]:
    """:func:`find_start` journaled in ``folder/autostart.sqlite``, its report in ``folder/autostart.json``.

    Returns:
      ``(gains, report)``; ``(None, report)`` if no start was found.
    """
    from biped.experiments.artifacts import write_json

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    with Journal(folder / SEARCH_JOURNAL_NAME) as journal:
        try:
            gains, report = find_start(
                seed=seed, sim=sim, fitness_config=fitness_config, weights=weights,
                executor=executor, workers=workers, address=address, journal=journal, **search,
            )  # fmt: skip
        except StartNotFound as exc:
            gains, report = None, exc.report
    write_json(folder / REPORT_NAME, report.to_dict())
    return gains, report


def auto_start_in_folder(
    out: str | Path,
    config,
    *,
    sim: SimConfig | None = None,
    fitness_config: FitnessConfig | None = None,
    resume: bool = False,
    **search: Any,
) -> tuple[Gains, StartReport]:
    """The start of ``biped learn --start auto``: :func:`find_start` with the run's seed, journaled in ``out``.

    The search is journaled in ``out/autostart.sqlite`` and reported in
    ``out/autostart.json``; a resumed run replays it from the journal (no
    simulation) and so learns from the same start.

    Args:
      out: the learn run folder.
      config: the run's :class:`biped.experiments.learn.LearnConfig` (its
        seed, weights and executor are used).
      sim, fitness_config: the run's settings.
      resume: the run is being resumed.
      search: more :func:`find_start` keywords (budget, min_steps, batch).

    Raises:
      BipedError: if ``out`` already holds a learning run and ``resume`` is
        False (before any sample is simulated), or the search fails.
    """
    RunFolder(out).check_start(resume=resume)
    gains, report = search_start_in(
        out, seed=config.seed, sim=sim, fitness_config=fitness_config, weights=config.weights,
        executor=config.executor, workers=config.workers, address=config.address, **search,
    )  # fmt: skip
    if gains is None:
        raise StartNotFound(report)
    return gains, report
