"""GaitObjective: gains in, fitness out; the function every evaluator maps.

One evaluation is one episode: :func:`biped.simulate` with the configured
robot, controller and episode (recording only what the fitness needs), then
:func:`biped.fitness`.  The objective is a frozen, picklable value, so a
process pool or a Ray cluster can run it anywhere and get bit-identical
results.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any, Sequence

import numpy as np

from biped.control.gains import Gains
from biped.fitness import PAPER_WEIGHTS, FitnessConfig, check_weights, fitness
from biped.sim.config import SimConfig
from biped.sim.simulate import simulate


@dataclasses.dataclass(frozen=True)
class GaitObjective:
    """Scores a gains vector (Table II order) by one simulated episode.

    Attributes:
      sim: what to simulate.
      fitness: the fitness normalisers.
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
          ``{"fitness": {F_l, F_b, F_e, F_c, F_t}, "summary": {...}, "wall_s": float}``.
        """
        start = time.perf_counter()
        gains = Gains.from_vector(vector)
        traj = simulate(gains, record="fitness", **self.sim.simulate_kwargs())
        score = fitness(traj, weights=self.weights, config=self.fitness)
        return {
            "fitness": score.to_dict(),
            "summary": traj.summary,
            "wall_s": time.perf_counter() - start,
        }
