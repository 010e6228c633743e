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
from biped.robot.mjcf import check_model, model_problem
from biped.robot.spec import RobotSpec
from biped.sim import limits
from biped.sim.initial import InitialCondition


@dataclasses.dataclass(frozen=True)
class EpisodeConfig:
    """What one evaluation simulates."""

    duration: float = 5.5  # s, the paper's T_e
    slope_deg: float = 0.0  # degrees, positive uphill
    push: tuple[float, float] | None = None  # (time s, impulse N s) on the torso

    def __post_init__(self):
        # The rest of biped.sim.limits needs the robot and the controller: SimConfig checks it.
        duration = limits.check_duration(self.duration, "episode.duration")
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
class Perturbations:
    """Extra, perturbed episodes that every evaluation also simulates.

    Each entry adds one episode that differs from the nominal one in one
    thing: a push on the torso ``[time s, impulse N s]``, a ground slope
    (degrees), or all link masses (and inertias) scaled by a factor.  The
    evaluation's fitness combines the nominal and perturbed episodes'
    criteria: their mean (``combine = "mean"``), or those of the worst
    episode by F_t (``"min"``).  Empty by default: one episode, as the paper.
    """

    pushes: tuple[tuple[float, float], ...] = ()
    slopes: tuple[float, ...] = ()
    mass_scales: tuple[float, ...] = ()
    combine: str = "mean"

    def __post_init__(self):
        for name in ("pushes", "slopes", "mass_scales"):
            value = getattr(self, name)
            if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple)):
                raise BipedError(f"perturbations.{name} must be a list, got {value!r}")
        pushes = []
        for push in self.pushes:
            if isinstance(push, (str, bytes)) or not hasattr(push, "__len__") or len(push) != 2:
                raise BipedError(f"perturbations.pushes entries must be [time_s, impulse_Ns], got {push!r}")
            pushes.append(tuple(check_finite_number(v, "perturbations.pushes value") for v in push))
        object.__setattr__(self, "pushes", tuple(pushes))
        object.__setattr__(self, "slopes", tuple(check_finite_number(v, "perturbations.slopes value") for v in self.slopes))
        scales = tuple(check_finite_number(v, "perturbations.mass_scales value") for v in self.mass_scales)
        if any(v <= 0 for v in scales):
            raise BipedError(f"perturbations.mass_scales must be > 0, got {list(scales)}")
        object.__setattr__(self, "mass_scales", scales)
        if self.combine not in ("mean", "min"):
            raise BipedError(f"perturbations.combine must be 'mean' or 'min', got {self.combine!r}")

    def __len__(self) -> int:
        return len(self.pushes) + len(self.slopes) + len(self.mass_scales)

    def to_dict(self) -> dict[str, Any]:
        return {
            "pushes": [list(p) for p in self.pushes],
            "slopes": list(self.slopes),
            "mass_scales": list(self.mass_scales),
            "combine": self.combine,
        }


def scaled_masses(spec: RobotSpec, factor: float) -> RobotSpec:
    """``spec`` with every link's mass and inertia times ``factor``."""
    changes = {}
    for link in ("foot", "shank", "thigh", "torso"):
        changes[f"{link}_mass"] = getattr(spec, f"{link}_mass") * factor
        changes[f"{link}_inertia"] = getattr(spec, f"{link}_inertia") * factor
    return dataclasses.replace(spec, **changes)


@dataclasses.dataclass(frozen=True)
class SimConfig:
    """Everything that defines one evaluation's episodes apart from the gains."""

    robot: RobotSpec = dataclasses.field(default_factory=RobotSpec)
    controller: ControllerConfig = dataclasses.field(default_factory=ControllerConfig)
    initial: InitialCondition = dataclasses.field(default_factory=InitialCondition)
    episode: EpisodeConfig = dataclasses.field(default_factory=EpisodeConfig)
    perturbations: Perturbations = dataclasses.field(default_factory=Perturbations)

    def __post_init__(self):
        """Checks now what every episode would otherwise fail on later, in a worker.

        Raises:
          BipedError: for an episode that cannot be simulated
            (biped.sim.limits), a push outside it, or a robot (the nominal one
            or a mass-scaled one) that MuJoCo refuses to compile.
        """
        period, timestep = self.controller.control_period, self.robot.timestep
        limits.check_episode(self.episode.duration, control_period=period, timestep=timestep, name="episode.duration")
        pushes = ([self.episode.push] if self.episode.push else []) + list(self.perturbations.pushes)
        for t, _ in pushes:
            limits.check_push_time(t, duration=self.episode.duration, control_period=period)
        check_model(self.robot)
        for factor in self.perturbations.mass_scales:
            problem = model_problem(scaled_masses(self.robot, factor))
            if problem is not None:
                raise BipedError(
                    f"perturbations.mass_scales {factor:g} makes a robot MuJoCo cannot simulate "
                    f"(MuJoCo: {problem}); give a scale nearer 1"
                )

    def episodes(self, *, extra: float = 0.0) -> list[tuple[str, dict[str, Any]]]:
        """(label, :func:`biped.simulate` keyword arguments) of the nominal and every
        perturbed episode, each ``extra`` seconds longer than ``episode.duration``."""
        nominal = self.simulate_kwargs()
        nominal["duration"] += extra
        out = [("nominal", nominal)]
        out += [(f"push {t:g} s {j:+g} N s", {**nominal, "push": (t, j)}) for t, j in self.perturbations.pushes]
        out += [(f"slope {d:+g} deg", {**nominal, "slope_deg": d}) for d in self.perturbations.slopes]
        out += [
            (f"mass x{f:g}", {**nominal, "spec": scaled_masses(self.robot, f)}) for f in self.perturbations.mass_scales
        ]
        return out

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
            "perturbations": self.perturbations.to_dict(),
        }
