"""GaitTask: what an episode scores, when it ends, and whether it survived, said once.

As dm_control's ``Task`` says reward and termination for an ``Environment``
that owns the loop, :class:`GaitTask` is asked by everyone who needs to know
what an episode *means*:

* the objective (:mod:`biped.evaluate.objective`) and the gains environment
  score episodes with :meth:`GaitTask.score` (the criteria of
  :mod:`biped.criteria`, weighted);
* the torque environment terminates with :meth:`GaitTask.terminated` (the
  paper's Robot Falling, the same test with the same constants the compiled
  controller applies every tick) and the viewer words a fall with
  :func:`biped.control.events.fall_reason`, as :func:`biped.simulate` does;
* the referee (:mod:`biped.experiments.robustness`) asks
  :meth:`GaitTask.survived`: no fall or divergence within the duration and
  still stepping in its last quarter (:data:`biped.sim.gait.SURVIVAL_TAIL`).
"""

from __future__ import annotations

import dataclasses
from typing import Any, Mapping, Sequence

from biped.control.config import ControllerConfig
from biped.control.events import fall_reason, robot_falling
from biped.criteria import PAPER_WEIGHTS, Fitness, FitnessConfig, check_weights, fitness, weighted
from biped.robot.spec import RobotSpec
from biped.sim.gait import SURVIVAL_TAIL
from biped.sim.terrain import Terrain, check_terrain, flight_allowance
from biped.sim.trajectory import Trajectory


@dataclasses.dataclass(frozen=True)
class GaitTask:
    """The meaning of a walking episode.

    Attributes:
      weights: the paper's W = (w_l, w_b, w_e, w_c).
      fitness: the normalisers and the weights of the criteria beyond the paper.
      controller: the controller's constants (its fall test: fall height
        fraction, airborne time, contact threshold).
      robot: the robot (its standing torso height sets the fall height).
      terrain: the ground the episode walks on (:class:`~biped.sim.terrain.Terrain`; None or a
        flat one is the plane): on uneven ground a foot may fall off an edge, so the airborne
        test allows the free-fall time over its tallest edge (:attr:`max_airborne_time`).
    """

    weights: tuple[float, float, float, float] = PAPER_WEIGHTS
    fitness: FitnessConfig = dataclasses.field(default_factory=FitnessConfig)
    controller: ControllerConfig = dataclasses.field(default_factory=ControllerConfig)
    robot: RobotSpec = dataclasses.field(default_factory=RobotSpec)
    terrain: Terrain | None = None

    def __post_init__(self):
        object.__setattr__(self, "weights", check_weights(self.weights))
        object.__setattr__(self, "terrain", check_terrain(self.terrain, "GaitTask.terrain"))

    # --- scoring -----------------------------------------------------------------------
    def score(self, traj: Trajectory) -> Fitness:
        """The episode's criteria and F_t (:func:`biped.criteria.fitness`)."""
        return fitness(traj, weights=self.weights, config=self.fitness)

    def weighted(self) -> dict[str, float]:
        """``{criterion: weight}`` of the criteria that carry weight."""
        return weighted(self.weights, self.fitness)

    # --- termination -------------------------------------------------------------------
    @property
    def fall_height(self) -> float:
        """m, the torso COM height below which the robot is falling."""
        return self.controller.fall_height_fraction * self.robot.standing_torso_com_height

    @property
    def max_airborne_time(self) -> float:
        """s, how long both feet may be off the ground: the controller's ``max_airborne_time``, and on
        uneven ground the free-fall time over its tallest edge (:func:`biped.sim.terrain.flight_allowance`)."""
        return self.controller.max_airborne_time + flight_allowance(self.terrain, self.robot.gravity)

    def terminated(self, com_height: float, airborne_time: float) -> str | None:
        """Robot Falling (section III): why the episode ends now, or None while it goes on.

        Args:
          com_height: m, the torso COM above the ground.
          airborne_time: s, how long both feet have been off the ground.
        """
        limit = self.max_airborne_time
        if not robot_falling(com_height, airborne_time, self.fall_height, limit):
            return None
        return fall_reason(airborne_time, limit)

    # --- the referee -------------------------------------------------------------------
    @staticmethod
    def survived(summary: Mapping[str, Any], exchange_times: Sequence[float], duration: float) -> tuple[bool, int]:
        """Whether a walk of ``duration`` s survived, and its support exchanges in the last quarter.

        Survived: no fall or divergence within the duration, and at least one
        support exchange in its last :data:`~biped.sim.gait.SURVIVAL_TAIL` of
        the duration (a robot that stands still after a push, or shuffles to
        a stop, has not survived).
        """
        late = [t for t in exchange_times if t >= (1 - SURVIVAL_TAIL) * duration]
        return bool(not summary["fell"] and late), len(late)

    def outcome(self, traj: Trajectory, duration: float) -> dict[str, Any]:
        """A referee's verdict on one walk: survived, fell, fall_reason, balance time, steps,
        distance and the support exchanges in the last quarter (``late_steps``)."""
        s = traj.summary
        ok, late = self.survived(s, [st.time for st in traj.exchange_states], duration)
        return {
            "survived": ok,
            "fell": bool(s["fell"]),
            "fall_reason": s["fall_reason"],
            "balance_time_s": float(s["balance_time_s"]),
            "steps": int(s["steps"]),
            "distance_m": float(s["distance_m"]),
            "late_steps": late,
        }
