"""GaitObjective: gains in, fitness out; the function every evaluator maps.

One evaluation is one episode (or the nominal one plus perturbed ones):
:func:`biped.simulate` with the configured robot, controller and episode
(recording only what the fitness needs), then :func:`biped.fitness`.  The objective is a frozen, picklable value, so a
process pool or a Ray cluster can run it anywhere and get bit-identical
results.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any, Sequence

import numpy as np

from biped.control.gains import Gains
from biped.criteria import PAPER_WEIGHTS, Fitness, FitnessConfig, check_weights, fitness
from biped.sim.config import SimConfig
from biped.sim.simulate import simulate


@dataclasses.dataclass(frozen=True)
class GaitObjective:
    """Scores a gains vector (Table II order) by its simulated episodes.

    One episode as the paper, or, with ``sim.perturbations``, the nominal
    episode plus each perturbed one; their criteria are combined as the
    perturbations say (mean, or the worst episode's).  Every episode is
    simulated ``fitness.extra_horizon`` seconds longer than it is scored.

    Attributes:
      sim: what to simulate.
      fitness: the fitness normalisers and gait terms.
      weights: W = (w_l, w_b, w_e, w_c).
    """

    sim: SimConfig = dataclasses.field(default_factory=SimConfig)
    fitness: FitnessConfig = dataclasses.field(default_factory=FitnessConfig)
    weights: tuple[float, float, float, float] = PAPER_WEIGHTS

    def __post_init__(self):
        object.__setattr__(self, "weights", check_weights(self.weights))

    def __call__(self, vector: Sequence[float] | np.ndarray) -> dict[str, Any]:
        """Evaluates one gains vector.

        Returns:
          ``{"fitness": {F_l, F_b, F_e, F_c, F_f, F_p, F_t}, "summary": {...}, "wall_s": float}``;
          the summary is the nominal episode's, with ``episodes`` (label,
          F_t, fell, balance time of each) when there are perturbed ones.
        """
        start = time.perf_counter()
        gains = Gains.from_vector(vector)
        scores, summaries = [], []
        for label, kwargs in self.sim.episodes(extra=self.fitness.extra_horizon):
            traj = simulate(gains, record="fitness", **kwargs)
            scores.append(fitness(traj, weights=self.weights, config=self.fitness))
            summaries.append((label, traj.summary))
        summary = dict(summaries[0][1])
        if len(scores) == 1:
            combined = scores[0]
        else:
            if self.sim.perturbations.combine == "min":
                combined = min(scores, key=lambda f: f.F_t)
            else:
                combined = Fitness(*(float(np.mean(values)) for values in zip(*scores)))
            summary["episodes"] = [
                {"label": label, "F_t": f.F_t, "fell": s["fell"], "balance_time_s": s["balance_time_s"]}
                for (label, s), f in zip(summaries, scores)
            ]
        return {"fitness": combined.to_dict(), "summary": summary, "wall_s": time.perf_counter() - start}
