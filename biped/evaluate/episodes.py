"""Every candidate's episodes spread over the workers, not one candidate per worker.

A robust evaluation is a dozen episodes (the nominal walk and its
perturbations); a CMA-ES population is ten candidates.  Mapping candidates
(:class:`~biped.evaluate.objective.GaitObjective` per item) would leave cores
idle while one worker walks a candidate's twelve episodes.
:class:`SpreadEvaluation` maps *episodes* instead (:class:`EpisodeTask`, run by
:class:`EpisodeRunner` in the workers) in two rounds:

1. every candidate's nominal walk (with every perturbed episode that does
   not depend on it, unless early stop may drop them);
2. every remaining episode of every candidate: the pushes and floor steps at
   a step phase (which restart from the nominal walk's state at that step), and, with early
   stop, the others of the candidates whose nominal walk did not fall.

Each episode's result is a pure function of its task, and the candidate's
record is :meth:`GaitObjective.combine` of its results in plan order, so the
records are bit for bit those of ``objective(vector)``, on any evaluator with
any number of workers.
"""

from __future__ import annotations

import dataclasses
from typing import Any, NamedTuple, Sequence

import numpy as np

from biped.evaluate.base import Evaluator
from biped.evaluate.objective import GaitObjective
from biped.sim.state import SimState
from biped.sim.terrain import Terrain


class EpisodeTask(NamedTuple):
    """One episode of one candidate: an evaluator item."""

    vector: np.ndarray
    index: int  # in the objective's plan
    start: SimState | None = None
    push: tuple[float, float] | None = None
    terrain: Terrain | None = None  # a floor step at a step phase: the ground with its edge placed


@dataclasses.dataclass(frozen=True)
class EpisodeRunner:
    """The evaluators' function for :class:`EpisodeTask` items: one episode each (picklable)."""

    objective: GaitObjective

    def __call__(self, task: EpisodeTask) -> dict[str, Any]:
        return self.objective.episode(task.vector, task.index, task.start, task.push, task.terrain)


class SpreadEvaluation:
    """``map(vectors) -> records`` with every candidate's episodes spread over ``evaluator``'s workers.

    Args:
      evaluator: an open evaluator whose function is ``EpisodeRunner(objective)``.
      objective: the objective (its plan, early stop and combination).
    """

    def __init__(self, evaluator: Evaluator, objective: GaitObjective):
        self.evaluator = evaluator
        self.objective = objective
        self.plan = objective.plan()
        self.workers = evaluator.workers

    def map(self, vectors: Sequence[np.ndarray]) -> list[dict[str, Any]]:
        plan, objective = self.plan, self.objective
        independent = [i for i, e in enumerate(plan) if i > 0 and not e.branches]
        first_round = [0] + ([] if objective.sim.perturbations.early_stop else independent)
        tasks = [EpisodeTask(np.asarray(v, dtype=float), i) for v in vectors for i in first_round]
        done = iter(self.evaluator.map(tasks))
        results = [[None] * len(plan) for _ in vectors]
        for row in results:
            for i in first_round:
                row[i] = next(done)
        second: list[tuple[int, int]] = []  # (candidate, episode index)
        tasks = []
        for c, (vector, row) in enumerate(zip(vectors, results)):
            nominal = row[0]
            if objective.stops_early(nominal):
                continue
            for i, episode in enumerate(plan):
                if row[i] is not None or i == 0:
                    continue
                if episode.branches:
                    point = objective.branch(nominal, episode)
                    if point is None:
                        continue  # the nominal walk has no such step: the episode counts as the nominal one
                    tasks.append(EpisodeTask(np.asarray(vector, dtype=float), i, *point))
                else:
                    tasks.append(EpisodeTask(np.asarray(vector, dtype=float), i))
                second.append((c, i))
        for (c, i), result in zip(second, self.evaluator.map(tasks) if tasks else []):
            results[c][i] = result
        return [objective.combine(row) for row in results]
