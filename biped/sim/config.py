"""SimConfig: everything that defines one episode apart from the gains.

It bundles the robot, the controller's constants, the initial condition and
the episode (duration, slope, push), so one picklable value says what an
evaluation simulates.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from biped.control.config import ControllerConfig
from biped.errors import BipedError, check_finite_number
from biped.robot.spec import RobotSpec
from biped.sim.initial import InitialCondition


@dataclasses.dataclass(frozen=True)
class EpisodeConfig:
    """What one evaluation simulates."""

    duration: float = 5.5  # s, the paper's T_e
    slope_deg: float = 0.0  # degrees, positive uphill
    push: tuple[float, float] | None = None  # (time s, impulse N s) on the torso

    def __post_init__(self):
        duration = check_finite_number(self.duration, "episode.duration")
        if duration <= 0:
            raise BipedError(f"episode.duration must be > 0 s, got {duration}")
        object.__setattr__(self, "duration", duration)
        object.__setattr__(self, "slope_deg", check_finite_number(self.slope_deg, "episode.slope_deg"))
        if self.push is not None:
            if isinstance(self.push, (str, bytes)) or len(self.push) != 2:
                raise BipedError(f"episode.push must be [time_s, impulse_Ns], got {self.push!r}")
            push = (check_finite_number(self.push[0], "episode.push time"), check_finite_number(self.push[1], "episode.push impulse"))
            object.__setattr__(self, "push", push)

    def to_dict(self) -> dict[str, Any]:
        return {"duration": self.duration, "slope_deg": self.slope_deg, "push": list(self.push) if self.push else None}


@dataclasses.dataclass(frozen=True)
class SimConfig:
    """Everything that defines one episode apart from the gains."""

    robot: RobotSpec = dataclasses.field(default_factory=RobotSpec)
    controller: ControllerConfig = dataclasses.field(default_factory=ControllerConfig)
    initial: InitialCondition = dataclasses.field(default_factory=InitialCondition)
    episode: EpisodeConfig = dataclasses.field(default_factory=EpisodeConfig)

    def simulate_kwargs(self) -> dict[str, Any]:
        """Keyword arguments for :func:`biped.simulate`."""
        return dict(
            duration=self.episode.duration,
            spec=self.robot,
            push=self.episode.push,
            slope_deg=self.episode.slope_deg,
            controller=self.controller,
            initial=self.initial,
        )

    def to_dict(self) -> dict[str, Any]:
        return {
            "robot": self.robot.to_dict(),
            "controller": self.controller.to_dict(),
            "initial": dataclasses.asdict(self.initial),
            "episode": self.episode.to_dict(),
        }
