"""SimConfig: everything that defines one episode apart from the gains.

It bundles the robot, the controller's constants, the initial condition and
the episode (duration, slope, push), so one picklable value says what an
evaluation simulates.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Mapping

from biped.control.config import ControllerConfig
from biped.control.gains import load_gain_set, settings_under
from biped.errors import BipedError, check_finite_number, dataclass_from_mapping, in_source
from biped.robot.mjcf import check_model, model_problem
from biped.robot.spec import RobotSpec
from biped.settings import setting
from biped.sim import axes, limits
from biped.sim.axes import AXES, Scenario, check_phases, check_push_step, check_seeds
from biped.sim.initial import InitialCondition
from biped.sim.terrain import Terrain


#: The most episodes one evaluation may simulate (the nominal one and every perturbed one): 18 times the
#: 56 of the largest config in this repository (research/upright_g/g2.toml), a minute of walks per
#: evaluation on one core; a million (1000 push impulses at 1000 phases) took a minute only to be listed.
MAX_EPISODES = 1000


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
            if not isinstance(self.push, (list, tuple)) or len(self.push) != 2:  # push = true: not a TypeError
                raise BipedError(f"episode.push must be [time_s, impulse_Ns], got {self.push!r}")
            push = (check_finite_number(self.push[0], "episode.push time"), check_finite_number(self.push[1], "episode.push impulse"))
            object.__setattr__(self, "push", push)

    def to_dict(self) -> dict[str, Any]:
        return {"duration": self.duration, "slope_deg": self.slope_deg, "push": list(self.push) if self.push else None}


COMBINE_RULES = ("mean", "min", "cvar")
#: What the rule combines: every criterion, or the balance F_b alone (the rest from the nominal walk).
COMBINED = ("all", "balance")
#: Keys that to_dict leaves out while they hold their default (added after runs were journalled: an
#: older run's settings, and so its journal's identity, are unchanged).
_NEW_KEYS = {"floor_steps": (), "rough_heights": (), "rough_seeds": (0,)}
#: Keys of earlier versions, with what replaced them.
RENAMED = {"mass_scales": "mass_changes, in percent (a scale of 0.9 is a change of -10)"}


def _with_axes(cls):
    """Adds a list field (default empty) for every perturbation axis of :data:`biped.sim.axes.AXES`."""
    for a in AXES.values():
        cls.__annotations__[a.key] = "tuple"
        setattr(cls, a.key, setting(default=(), unit=a.unit, doc=f"{a.doc}; one episode per value"))
    return cls


@dataclasses.dataclass(frozen=True)
@_with_axes
class Perturbations:
    """Extra, perturbed episodes that every evaluation also simulates.

    Each value of each axis of :data:`biped.sim.axes.AXES` adds one episode
    that differs from the nominal one in that one thing (the same keys and
    units as the robustness referee's grid): ``pushes`` (``[time s, impulse
    N s]`` at a clock time), ``slopes`` (degrees), ``mass_changes`` and
    ``torso_mass_changes`` (percent), ``start_speeds`` (m/s), ``frictions``,
    ``motor_strength_changes`` (percent), ``rough_heights`` (m, rough ground
    from the start, each on every seed of ``rough_seeds``), and
    ``push_impulses`` (N s) and ``floor_steps`` (m, a floor step's height)
    at every phase of ``push_phases``: a push, or a floor step's edge, at a *phase of a step*: the
    nominal walk's support exchange ``push_step`` (0-based) starts the
    episode (its restartable state), which is pushed at ``t_k + phase T_k``
    (``T_k`` the nominal walk's period of that step, so the push lands in the
    phase meant whatever the gait's speed) and walks on for ``push_horizon``
    s, scored over that time.  A floor step's edge is put at ``x_k +
    toe_offset + phase L_k`` (:func:`biped.sim.axes.edge_x`), ``x_k`` the
    stance ankle's x at that exchange and ``L_k`` the length of the step it
    starts (the referee's rule too), so the stance foot stands clear of it
    and over the phases it lies everywhere relative to the next footfall.  Every other perturbed episode walks
    ``perturbed_duration`` s (default: as long as the nominal one) from the
    initial condition, the clock pushes excepted (as long as the nominal one).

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

    push_phases: tuple[float, ...] = setting((), unit="-", doc="fractions of the step, in [0, 1), for push_impulses and floor_steps")
    push_step: int = setting(4, unit="", doc="the support exchange (0-based) the push phases count from")
    push_horizon: float = setting(6.0, unit="s", doc="how long a phase-pushed episode walks on after the exchange")
    perturbed_duration: float | None = setting(None, unit="s", doc="the length of the other perturbed episodes (None: the nominal's)")
    combine: str = setting("mean", unit="", doc="mean | min | cvar: how the episodes' criteria are combined")
    cvar_alpha: float = setting(0.25, unit="-", doc="the worst fraction of episodes that cvar averages")
    combined: str = setting("all", unit="", doc="all | balance: what the rule combines (see above)")
    early_stop: bool = setting(False, unit="", doc="a candidate whose nominal walk falls is not given its perturbed episodes")
    rough_seeds: tuple[int, ...] = setting((0,), unit="", doc="the seeds every rough_heights value is walked on "
                                           "(the referee's are 101, 102, 103: held out)")  # fmt: skip

    def __post_init__(self):
        for a in AXES.values():
            object.__setattr__(self, a.key, a.values(getattr(self, a.key)))
        object.__setattr__(self, "push_phases", check_phases(self.push_phases, "perturbations.push_phases"))
        object.__setattr__(self, "rough_seeds", check_seeds(self.rough_seeds, "perturbations.rough_seeds"))
        if self.rough_heights and not self.rough_seeds:
            raise BipedError("perturbations.rough_heights need rough_seeds (each height is walked on every seed); give one")
        if self.floor_steps and not self.push_phases:
            raise BipedError("perturbations.floor_steps need push_phases (each step is met at every phase of step "
                             "push_step); give them, e.g. [0.0, 0.25, 0.5, 0.75]")  # fmt: skip
        if bool(self.push_phases) != bool(self.push_impulses) and not self.floor_steps:
            raise BipedError("perturbations.push_phases and push_impulses go together (every phase gets every impulse); "
                             "give both or neither")  # fmt: skip
        check_push_step(self.push_step, "perturbations.push_step")
        object.__setattr__(self, "push_horizon", limits.check_duration(self.push_horizon, "perturbations.push_horizon"))
        if self.perturbed_duration is not None:
            object.__setattr__(self, "perturbed_duration",
                               limits.check_duration(self.perturbed_duration, "perturbations.perturbed_duration"))  # fmt: skip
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
        if len(self) + 1 > MAX_EPISODES:  # 1000 impulses x 1000 phases: a million walks per evaluation, a minute to list
            raise BipedError(f"[perturbations] makes {len(self) + 1:,} episodes per evaluation (the nominal one and "
                             f"{len(self):,} perturbed: every push_impulses and floor_steps value at every push_phases "
                             f"value, every rough_heights value on every rough_seeds one), more than the {MAX_EPISODES:,} "
                             "one evaluation may simulate; give fewer values")

    def __len__(self) -> int:
        return axes.case_count(self, AXES.values())

    @classmethod
    def from_mapping(cls, mapping, *, source: str = "perturbations") -> "Perturbations":
        """Builds the table from a ``[perturbations]`` mapping (unknown or renamed keys are errors)."""
        for old, new in RENAMED.items():
            if hasattr(mapping, "keys") and old in mapping:
                raise BipedError(f"perturbations.{old} in {source} is now {new}")
        return dataclass_from_mapping(cls, mapping, what="perturbation", source=source)

    def to_dict(self) -> dict[str, Any]:
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)
               if f.name not in _NEW_KEYS or getattr(self, f.name) != _NEW_KEYS[f.name]}  # fmt: skip
        return {k: ([list(v) if isinstance(v, tuple) else v for v in val] if isinstance(val, tuple) else val)
                for k, val in out.items()}  # fmt: skip


#: An episode of an evaluation (the name earlier versions used): a :class:`~biped.sim.axes.Scenario`.
Episode = Scenario


def scaled_masses(spec: RobotSpec, factor: float) -> RobotSpec:
    """``spec`` with every link's mass and inertia times ``factor``."""
    return axes.scaled_masses(spec, factor)


def blame_gain_settings(exc: BipedError, settings: Mapping[str, Mapping[str, Any]], tables: Mapping[str, Any],
                        gain_source: str) -> BipedError:
    """The error to show when a config with a gain set's settings under it (``settings_under``) failed as ``exc``.

    The merged tables name the config (or "defaults") as the source, so a bad value that the gain
    file carries was blamed on a config that does not hold it.  Each of the gain set's own tables, less
    the keys the config names over it, is checked alone: if one fails, its error (naming the gain file)
    is the one returned; otherwise ``exc``.
    """
    for name, kind in (("robot", RobotSpec), ("controller", ControllerConfig), ("initial", InitialCondition)):
        table = settings.get(name)
        if not table:
            continue
        given = tables.get(name, {})
        own = {key: value for key, value in table.items() if not isinstance(given, Mapping) or key not in given}
        where = f"the {name!r} entry of {gain_source}" if gain_source != "gains" else f"the {name!r} settings the gains carry"
        try:
            kind.from_mapping(own, source=where)
        except BipedError as own_exc:
            return in_source(own_exc, where)
        except TypeError as own_exc:
            return BipedError(f"bad value in {where}: {own_exc}")
    return exc


@dataclasses.dataclass(frozen=True)
class SimConfig:
    """Everything that defines one evaluation's episodes apart from the gains."""

    robot: RobotSpec = dataclasses.field(default_factory=RobotSpec)
    controller: ControllerConfig = dataclasses.field(default_factory=ControllerConfig)
    initial: InitialCondition = dataclasses.field(default_factory=InitialCondition)
    episode: EpisodeConfig = dataclasses.field(default_factory=EpisodeConfig)
    perturbations: Perturbations = dataclasses.field(default_factory=Perturbations)
    terrain: Terrain = dataclasses.field(default_factory=Terrain)

    def __post_init__(self):
        """Checks now what every episode would otherwise fail on later, in a worker.

        Raises:
          BipedError: for an episode that cannot be simulated
            (biped.sim.limits), a push outside it, or a robot (the nominal one
            or a perturbed one) that MuJoCo refuses to compile.
        """
        period, timestep = self.controller.control_period, self.robot.timestep
        limits.check_episode(self.episode.duration, control_period=period, timestep=timestep, name="episode.duration")
        pushes = ([self.episode.push] if self.episode.push else []) + list(self.perturbations.pushes)
        for t, _ in pushes:
            limits.check_push_time(t, duration=self.episode.duration, control_period=period)
        check_model(self.robot)
        for dz in self.perturbations.floor_steps:  # the edge is placed in a worker: checked here, at once
            self.terrain.check_step(dz, "perturbations.floor_steps")
        for scenario in self.episodes():
            if scenario.robot is not self.robot:
                problem = model_problem(scenario.robot)
                if problem is not None:
                    a = axes.AXES[scenario.axis]
                    raise BipedError(
                        f"perturbations.{a.key} {scenario.value:g} makes a robot MuJoCo cannot simulate "
                        f"(MuJoCo: {problem}); give a value nearer {a.nominal(self.nominal()):g}"
                    )

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], *, gains: Any = None, source: str = "config") -> "SimConfig":
        """Builds a SimConfig from a config's ``[robot] [controller] [initial] [episode] [perturbations] [terrain]`` tables.

        Args:
          data: table name -> keys, as a TOML file reads (other tables are ignored).
          gains: a gain set (name, file, Gains or GainSet): its robot,
            controller and initial settings go under the tables' keys, key by
            key (:func:`biped.control.gains.settings_under`), the rule of the
            CLI and the API alike.
          source: where ``data`` came from, for messages.

        Raises:
          BipedError: naming the first bad table, key or value.
        """
        if gains is not None:
            gain_set = load_gain_set(gains)
            try:
                return cls.from_mapping(settings_under(gain_set.settings, data), source=source)
            except BipedError as exc:
                raise blame_gain_settings(exc, gain_set.settings, data, gain_set.source) from None

        def build(kind, name):
            table = data.get(name, {})
            if not isinstance(table, Mapping):
                raise BipedError(f"[{name}] in {source} must be a table of key = value lines")
            where = f"[{name}] of {source}"
            try:
                if hasattr(kind, "from_mapping"):
                    return kind.from_mapping(dict(table), source=where)
                return dataclass_from_mapping(kind, dict(table), what="key", source=where)
            except TypeError as exc:
                raise BipedError(f"bad value in {where}: {exc}") from None

        tables = dict(robot=build(RobotSpec, "robot"), controller=build(ControllerConfig, "controller"),
                      initial=build(InitialCondition, "initial"), episode=build(EpisodeConfig, "episode"),
                      perturbations=build(Perturbations, "perturbations"), terrain=build(Terrain, "terrain"))  # fmt: skip
        try:  # what the tables fail on together (an episode too long, a push outside it): named as theirs are
            return cls(**tables)
        except BipedError as exc:
            raise in_source(exc, source) from None

    @classmethod
    def for_gains(cls, gains: Any, tables: Mapping[str, Any] | None = None) -> "SimConfig":
        """The SimConfig a gain set walks in: its settings, with ``tables`` (a config's) over them key by key."""
        return cls.from_mapping(tables or {}, gains=gains, source="the config")

    def nominal(self, *, extra: float = 0.0) -> Scenario:
        """The unperturbed episode, ``extra`` s longer than it is scored."""
        e = self.episode
        return Scenario("nominal", self.robot, self.controller, self.initial, e.duration + extra, e.slope_deg, e.push,
                        terrain=None if self.terrain == Terrain() else self.terrain)  # fmt: skip

    def episodes(self, *, extra: float = 0.0) -> list[Scenario]:
        """The nominal and every perturbed episode, each ``extra`` s longer than it is scored.

        The order is fixed (the nominal one first, then the axes of
        :data:`biped.sim.axes.AXES` in their order, the pushes at step phases
        last, phase by phase), so a combination over them is reproducible.
        """
        p = self.perturbations
        nominal = self.nominal(extra=extra)
        out = [nominal]
        rest = nominal if p.perturbed_duration is None else nominal.replace(duration=p.perturbed_duration + extra)
        branch = nominal.replace(duration=p.push_horizon + extra, push=None)
        for a in axes.AXES.values():
            values = getattr(p, a.key)
            if a.kind == "timed_push":
                out += [axes.case(nominal, a.name, v) for v in values]
            elif a.kind == "phase_push":
                out += [axes.case(branch, a.name, j, phase=phase).replace(
                        label=f"push {j:+g} N s at phase {phase:g} of step {p.push_step}")
                        for phase in p.push_phases for j in values]  # fmt: skip
            elif a.kind == "phase_step":
                out += [axes.case(branch, a.name, dz, phase=phase).replace(
                        label=f"floor step {dz:+g} m at phase {phase:g} of step {p.push_step}")
                        for phase in p.push_phases for dz in values]  # fmt: skip
            elif a.kind == "seeded":
                out += [axes.case(rest, a.name, v, seed=seed) for seed in p.rough_seeds for v in values]
            else:
                out += [axes.case(rest, a.name, v) for v in values]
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
            terrain=None if self.terrain == Terrain() else self.terrain,  # a flat one may carry edge_free_fall
        )

    def to_dict(self) -> dict[str, Any]:
        return {
            "robot": self.robot.to_dict(),
            "controller": self.controller.to_dict(),
            "initial": dataclasses.asdict(self.initial),
            "episode": self.episode.to_dict(),
            "perturbations": self.perturbations.to_dict(),
            **({} if self.terrain == Terrain() else {"terrain": self.terrain.to_dict()}),  # as before terrain existed
        }
