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


COMBINE_RULES = ("mean", "min", "cvar")
#: What the rule combines: every criterion, or the balance F_b alone (the rest from the nominal walk).
COMBINED = ("all", "balance")


@dataclasses.dataclass(frozen=True)
class Perturbations:
    """Extra, perturbed episodes that every evaluation also simulates.

    Each entry adds one episode that differs from the nominal one in one
    thing:

    * ``pushes``: a push on the torso ``[time s, impulse N s]`` at a clock time;
    * ``push_phases`` x ``push_impulses``: a push at a *phase of a step*: the
      nominal walk's support exchange ``push_step`` (0-based) starts the
      episode (its restartable state), which is pushed at ``t_k + phase T_k``
      (``T_k`` the nominal walk's period of that step, so the push lands in
      the phase meant whatever the gait's speed) and walks on for
      ``push_horizon`` s, scored over that time;
    * every other perturbed episode walks ``perturbed_duration`` s (default:
      as long as the nominal one) from the initial condition;
    * ``slopes`` (degrees), ``start_speeds`` (m/s, the initial condition's
      speed), ``mass_scales`` (every link's mass and inertia), ``frictions``
      (the ground's sliding coefficient).

    The evaluation's fitness combines the nominal and perturbed episodes'
    criteria (``combine``): their ``"mean"``; the worst episode's by F_t
    (``"min"``); or the mean of the worst ``cvar_alpha`` fraction of episodes
    by F_t, at least one (``"cvar"``, conditional value at risk).  With
    ``combined = "balance"`` the rule combines the episodes' balance F_b
    alone (min and cvar by F_b) and every other criterion is the nominal
    walk's: the perturbations then ask "does it stay up", and how well it
    walks (power, speed, cost of transport, foot flat) is judged on the
    unperturbed walk, where a fall's short, costly steps do not count.  With
    ``early_stop``, a candidate whose nominal walk falls is not given its
    perturbed episodes: every one of them scores as a fall at its start
    (biped.criteria.fall_at_start), which changes no result of a candidate
    that does not fall and keeps falling from sparing a candidate its harder
    episodes.  A push at a phase that the nominal walk does not reach (fewer
    than ``push_step + 2`` exchanges) scores so too.  Empty by default: one episode, as the paper.
    """

    pushes: tuple[tuple[float, float], ...] = ()
    push_phases: tuple[float, ...] = ()  # fractions of the step, in [0, 1)
    push_impulses: tuple[float, ...] = ()  # N s, + forward
    push_step: int = 4  # the support exchange the phases count from (0-based)
    push_horizon: float = 6.0  # s, how long a phase-pushed episode walks on after the exchange
    perturbed_duration: float | None = None  # s, the other perturbed episodes' length (None: the nominal's)
    slopes: tuple[float, ...] = ()  # degrees
    start_speeds: tuple[float, ...] = ()  # m/s
    mass_scales: tuple[float, ...] = ()  # -
    frictions: tuple[float, ...] = ()  # sliding coefficient
    combine: str = "mean"  # mean | min | cvar
    cvar_alpha: float = 0.25  # the worst fraction "cvar" averages
    combined: str = "all"  # all | balance: what the rule combines
    early_stop: bool = False

    def __post_init__(self):
        lists = ("pushes", "push_phases", "push_impulses", "slopes", "start_speeds", "mass_scales", "frictions")
        for name in lists:
            value = getattr(self, name)
            if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple)):
                raise BipedError(f"perturbations.{name} must be a list, got {value!r}")
        pushes = []
        for push in self.pushes:
            if isinstance(push, (str, bytes)) or not hasattr(push, "__len__") or len(push) != 2:
                raise BipedError(f"perturbations.pushes entries must be [time_s, impulse_Ns], got {push!r}")
            pushes.append(tuple(check_finite_number(v, "perturbations.pushes value") for v in push))
        object.__setattr__(self, "pushes", tuple(pushes))
        for name in lists[1:]:
            object.__setattr__(self, name, tuple(check_finite_number(v, f"perturbations.{name} value") for v in getattr(self, name)))
        for impulse in self.push_impulses + tuple(p[1] for p in self.pushes):
            limits.check_push_impulse(impulse, "perturbations push impulse")
        if any(not 0.0 <= p < 1.0 for p in self.push_phases):
            raise BipedError(f"perturbations.push_phases are fractions of a step in [0, 1), got {list(self.push_phases)}")
        if bool(self.push_phases) != bool(self.push_impulses):
            raise BipedError("perturbations.push_phases and push_impulses go together (every phase gets every impulse); "
                             "give both or neither")  # fmt: skip
        if isinstance(self.push_step, bool) or not isinstance(self.push_step, int) or self.push_step < 0:
            raise BipedError(f"perturbations.push_step must be an integer >= 0 (a support exchange), got {self.push_step!r}")
        object.__setattr__(self, "push_horizon", limits.check_duration(self.push_horizon, "perturbations.push_horizon"))
        if self.perturbed_duration is not None:
            object.__setattr__(self, "perturbed_duration",
                               limits.check_duration(self.perturbed_duration, "perturbations.perturbed_duration"))  # fmt: skip
        if any(v <= 0 for v in self.mass_scales):
            raise BipedError(f"perturbations.mass_scales must be > 0, got {list(self.mass_scales)}")
        if any(v <= 0 for v in self.start_speeds):
            raise BipedError(f"perturbations.start_speeds must be > 0 m/s, got {list(self.start_speeds)}")
        if any(v <= 0 for v in self.frictions):
            raise BipedError(f"perturbations.frictions must be > 0, got {list(self.frictions)}")
        if any(abs(v) >= 30 for v in self.slopes):
            raise BipedError(f"perturbations.slopes must be within +-30 degrees, got {list(self.slopes)}")
        if self.combine not in COMBINE_RULES:
            raise BipedError(f"perturbations.combine must be one of {', '.join(COMBINE_RULES)}, got {self.combine!r}")
        if self.combined not in COMBINED:
            raise BipedError(f"perturbations.combined must be one of {', '.join(COMBINED)} (what the rule combines), "
                             f"got {self.combined!r}")  # fmt: skip
        alpha = check_finite_number(self.cvar_alpha, "perturbations.cvar_alpha")
        if not 0.0 < alpha <= 1.0:
            raise BipedError(f"perturbations.cvar_alpha must be in (0, 1] (the worst fraction averaged), got {alpha}")
        object.__setattr__(self, "cvar_alpha", alpha)
        if not isinstance(self.early_stop, bool):
            raise BipedError(f"perturbations.early_stop must be true or false, got {self.early_stop!r}")

    def __len__(self) -> int:
        return (len(self.pushes) + len(self.push_phases) * len(self.push_impulses) + len(self.slopes)
                + len(self.start_speeds) + len(self.mass_scales) + len(self.frictions))  # fmt: skip

    def to_dict(self) -> dict[str, Any]:
        return {
            "pushes": [list(p) for p in self.pushes],
            "push_phases": list(self.push_phases),
            "push_impulses": list(self.push_impulses),
            "push_step": self.push_step,
            "push_horizon": self.push_horizon,
            "perturbed_duration": self.perturbed_duration,
            "slopes": list(self.slopes),
            "start_speeds": list(self.start_speeds),
            "mass_scales": list(self.mass_scales),
            "frictions": list(self.frictions),
            "combine": self.combine,
            "cvar_alpha": self.cvar_alpha,
            "combined": self.combined,
            "early_stop": self.early_stop,
        }


@dataclasses.dataclass(frozen=True)
class Episode:
    """One episode of an evaluation.

    Attributes:
      label: what it is, for summaries ("nominal", "slope +2 deg" ...).
      kwargs: :func:`biped.simulate` keyword arguments.
      phase, impulse: for a push at a phase of a step (the episode then starts
        from the nominal walk's state at support exchange ``push_step`` and is
        pushed ``phase`` of that step's period later); None otherwise.
    """

    label: str
    kwargs: dict[str, Any]
    phase: float | None = None
    impulse: float | None = None

    @property
    def branches(self) -> bool:
        """True if it starts from the nominal walk's state (a push at a step phase)."""
        return self.phase is not None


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

    def episodes(self, *, extra: float = 0.0) -> list["Episode"]:
        """The nominal and every perturbed episode (:class:`Episode`), each ``extra`` s longer than it is scored.

        The order is fixed (the nominal one first, then clock pushes, slopes,
        mass scales, start speeds, frictions, and the pushes at step phases,
        phase by phase), so a combination over them is reproducible.
        """
        p = self.perturbations
        nominal = self.simulate_kwargs()
        nominal["duration"] += extra
        out = [Episode("nominal", nominal)]
        out += [Episode(f"push {t:g} s {j:+g} N s", {**nominal, "push": (t, j)}) for t, j in p.pushes]
        if p.perturbed_duration is not None:  # the rest, from the initial condition, may be shorter
            nominal = {**nominal, "duration": p.perturbed_duration + extra}
        out += [Episode(f"slope {d:+g} deg", {**nominal, "slope_deg": d}) for d in p.slopes]
        out += [Episode(f"mass x{f:g}", {**nominal, "spec": scaled_masses(self.robot, f)}) for f in p.mass_scales]
        out += [Episode(f"start {v:g} m/s", {**nominal, "initial": dataclasses.replace(self.initial, speed=v)})
                for v in p.start_speeds]  # fmt: skip
        out += [Episode(f"friction {mu:g}", {**nominal, "spec": dataclasses.replace(self.robot, friction=mu)})
                for mu in p.frictions]  # fmt: skip
        branch = {**nominal, "duration": p.push_horizon + extra, "push": None}
        out += [Episode(f"push {j:+g} N s at phase {phase:g} of step {p.push_step}", branch, phase=phase, impulse=j)
                for phase in p.push_phases for j in p.push_impulses]  # fmt: skip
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
