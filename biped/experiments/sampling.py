"""A random-scenario referee: survival under many disturbances at once, drawn from ranges.

The referee's grid (:mod:`biped.experiments.robustness`) changes one thing
at a time, at values and times fixed in advance.  A held-out set of the kind
issue 17 holds back combines disturbances, at values and times no grid has.
:func:`sampled` is the product's own estimate of that: N episodes, each a
:class:`~biped.sim.axes.Scenario` with every disturbance of
:class:`SamplingConfig` drawn **jointly and independently** from its range
(:func:`draw`), through the axes' own ``apply`` (:func:`biped.sim.axes.combined`):

* a push on the torso (``push``): impulse magnitude uniform in
  ``push_impulses``, its sign + or - with probability 1/2, at a phase
  uniform in [0, 1) of the step that starts at support exchange k, k
  uniform among the integers of ``push_steps``;
* the slope, the start speed, every link's mass change, the torso's mass
  change, the friction and the motors' strength: each uniform in its range
  (the same units and value checks as the axes of :data:`biped.sim.axes.AXES`);
* rough ground from the start (heights uniform in +-H, H uniform in
  ``rough_heights``, on a ground seed of its own per sample);
* a floor step (dz uniform in ``floor_steps``) met at a phase uniform in
  [0, 1) of the step from exchange k, k uniform in ``push_steps`` (drawn
  apart from the push's).

**Where the push and the floor step go.**  As in the grid, a phase is a
phase of a walk *without* the push and the floor step: the sample's own walk
with every other disturbance it has (its slope, masses, start, rough
ground ...) is simulated first, and the push lands at ``t_k + phase T_k`` of
that walk (:meth:`~biped.sim.axes.Scenario.at_time`), the floor step's edge at
``x_k + toe + phase L_k`` (:meth:`~biped.sim.axes.Scenario.edge_terrain`).
Then the sample's episode is walked with everything.  So a sample costs two
walks (one when it has neither a push nor a floor step, or when neither could be placed).  If that first walk
makes too few support exchanges for step k (it fell or stopped first), the
push (or the floor step) is not placed, the sample is walked without it, and
its result says so (``push_placed`` false); the per-factor breakdown leaves
such a sample out of that factor's counts, since its fate was not the push's.

**Output.** The survival fraction (the referee's verdict,
:meth:`biped.task.GaitTask.survived`) with its exact two-sided 95 %
Clopper-Pearson interval (:func:`biped.analysis.metastability.clopper_pearson`),
and per factor the survival among samples with the factor in the lower and
the upper half of its range, with Fisher's exact test of the two halves (and,
for a range around the nominal value, near against far from it): the factor
whose halves differ most clearly (the smallest p) is the one that hurts most.

Each sample is drawn from its own generator, ``numpy.random.default_rng([seed, i])``,
so sample i is the same for any N and any executor, and switching one range
off leaves every other draw as it was.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Mapping

import numpy as np

from biped.analysis.metastability import CONFIDENCE, clopper_pearson
from biped.control.gains import Gains, load_gains
from biped.errors import BipedError, check_count, check_finite_number, dataclass_from_mapping
from biped.settings import setting
from biped.sim.axes import AXES, Scenario, check_push_step, combined, edge_x, step_at
from biped.sim.config import SimConfig

SAMPLES = 200  # episodes
MAX_SAMPLES = 10_000  # episodes, 50 times SAMPLES
#: The rough-ground seeds of the samples are drawn in [ROUGH_SEED_LOW, 2^31): held out from training's
#: seed 0, the referee grid's 101-103 and the MFPT's 0 .. seeds - 1.
ROUGH_SEED_LOW = 1_000_000
OFF = "none"

#: The factors drawn from a value range, in the order they are drawn: (SamplingConfig field, axis name).
#: The draws of a sample always follow this order, a factor switched off included, so switching one off
#: changes no other factor's value.
_VALUE_FACTORS = (
    ("slopes", "slope"),
    ("start_speeds", "start_speed"),
    ("mass_changes", "mass"),
    ("torso_mass_changes", "torso_mass"),
    ("frictions", "friction"),
    ("motor_strength_changes", "motor_strength"),
)


def _range(value: Any, key: str, check) -> tuple[float, float] | None:
    """A ``[low, high]`` range of ``sampling.key`` with each end checked by ``check(value, name)``;
    ``"none"`` (or None) switches it off."""
    name = f"sampling.{key}"
    if value is None or (isinstance(value, str) and value.strip().lower() == OFF):
        return None
    if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple)) or len(value) != 2:
        raise BipedError(f"{name} must be a range [low, high] or \"none\" (switched off), got {value!r}")
    low, high = (check(v, name) for v in value)
    if low > high:
        raise BipedError(f"{name} must be [low, high] with low <= high, got [{low:g}, {high:g}]; swap them")
    return (low, high)


def _magnitude(value, name):
    value = AXES["push"].check(value, name)
    if value < 0:
        raise BipedError(f"{name} is a range of push magnitudes in N s (the sign is drawn), >= 0, got {value:g}")
    return value


@dataclasses.dataclass(frozen=True)
class SamplingConfig:
    """The random-scenario referee's settings (the ``[sampling]`` table; ``biped robustness --sample``).

    Every range is ``[low, high]`` in its axis' unit, drawn uniformly; ``"none"``
    switches it off (the nominal value), and ``[v, v]`` always gives ``v``.  The
    defaults are harder than, and held out from, every shipped training set
    (whose values are a few fixed points: pushes +-2.5 and +-4.5 N s at phases
    0.1, 0.4, 0.7 of step 4, slopes +-3.5 degrees, starts 0.5 and 1.0 m/s, masses
    +-10 %, friction 0.35, floor steps -3 and +2 cm) and from the referee grid
    (one axis at a time, pushes at eighths of step 5): here every value and
    time is continuous and all of them come at once.

    Raises:
      BipedError: naming the ``sampling.<key>``, the value and the fix.
    """

    samples: int = setting(SAMPLES, unit="episodes", doc="How many episodes to draw and walk (1 to 10,000).")
    seed: int = setting(0, unit="", doc="The draws' seed: sample i comes from numpy.random.default_rng([seed, i]) (an integer >= 0).")
    push_impulses: Any = setting(
        (2.5, 4.0), unit="N s",
        doc="The push's magnitude range, its sign drawn + or - evenly: 2.5-4 N s, up to issue 17's +-4 N s target "
        "and beyond the +-2 N s the shipped sets survive at every phase, at continuous values training never uses.",
    )  # fmt: skip
    push_steps: Any = setting(
        (5, 10), unit="support exchanges",
        doc="The steps the push and the floor step come in: the step from support exchange k (0-based), k uniform "
        "in this range, each its own: 5-10, after the start's transient (training pushes in step 4), leaving 10 s "
        "or more of a 20 s walk to recover.",
    )  # fmt: skip
    slopes: Any = setting((-3.0, 3.0), unit="degrees", doc="The slope's range, + uphill: +-3 degrees, inside training's +-3.5 but every value in between.")
    start_speeds: Any = setting(
        (0.3, 1.2), unit="m/s", doc="The start speed's range: issue 17's 0.3-1.2 m/s target (training starts from 0.5 and 1.0 m/s)."
    )
    mass_changes: Any = setting((-20.0, 20.0), unit="%", doc="Every link's mass and inertia change: +-20 %, twice training's +-10 %.")
    torso_mass_changes: Any = setting(
        (-20.0, 20.0), unit="%", doc="The torso's mass and inertia change (a payload), on top of every link's: +-20 %; no training set changes it."
    )
    frictions: Any = setting(
        (0.5, 1.2), unit="-", doc="The ground's friction coefficient: 0.5-1.2 around the robot's 0.8 (training's single value is 0.35)."
    )
    motor_strength_changes: Any = setting(
        (-20.0, 0.0), unit="%", doc="Every motor's torque limit change: 0 to -20 % (a low battery); no training set changes it."
    )
    rough_heights: Any = setting(
        (0.0, 0.01), unit="m",
        doc="Rough ground from the start, heights uniform in +-H, H drawn in this range: up to issue 17's +-1 cm, "
        f"on a ground seed of each sample's own (drawn >= {ROUGH_SEED_LOW}; training's seed is 0).",
    )  # fmt: skip
    floor_steps: Any = setting(
        (-0.03, 0.015), unit="m",
        doc="A floor step's height dz, + up, met at a phase uniform in [0, 1) of a step of push_steps: issue 17's "
        "-3 cm down to +1.5 cm up, every height in between (training's are -3 and +2 cm at three phases).",
    )  # fmt: skip

    def __post_init__(self):
        object.__setattr__(self, "samples", check_count(self.samples, "sampling.samples"))
        if self.samples > MAX_SAMPLES:  # --sample 1000000000 walked for ever
            raise BipedError(f"sampling.samples (--sample) must be at most {MAX_SAMPLES:,} (50 times the default {SAMPLES}), "
                             f"got {self.samples:,}; each sample is a whole walk")
        object.__setattr__(self, "seed", check_count(self.seed, "sampling.seed", minimum=0))
        object.__setattr__(self, "push_impulses", _range(self.push_impulses, "push_impulses", _magnitude))
        steps = _range(self.push_steps, "push_steps", check_push_step)
        if steps is None:
            raise BipedError("sampling.push_steps cannot be switched off: give a range [k1, k2] of support exchanges, "
                             "e.g. [5, 10] (switch push_impulses and floor_steps off instead)")  # fmt: skip
        object.__setattr__(self, "push_steps", steps)
        for key, name in _VALUE_FACTORS:
            object.__setattr__(self, key, _range(getattr(self, key), key, AXES[name].check))
        object.__setattr__(self, "rough_heights", _range(self.rough_heights, "rough_heights", AXES["rough"].check))
        object.__setattr__(self, "floor_steps", _range(self.floor_steps, "floor_steps", AXES["floor_step"].check))

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any], *, source: str = "sampling") -> "SamplingConfig":
        """Builds the settings from a ``[sampling]`` table; an unknown key or bad value is a BipedError naming ``source``."""
        return dataclass_from_mapping(cls, mapping, what="sampling key", source=source)

    def ranges(self) -> dict[str, list[float] | None]:
        """Every range by its key (None: switched off), as plain JSON types."""
        keys = ["push_impulses", "push_steps"] + [k for k, _ in _VALUE_FACTORS] + ["rough_heights", "floor_steps"]
        return {k: None if getattr(self, k) is None else list(getattr(self, k)) for k in keys}


@dataclasses.dataclass(frozen=True)
class Sample:
    """One drawn episode.

    Attributes:
      index: i, the sample's number (its generator is ``default_rng([seed, i])``).
      values: axis name -> the drawn value, for the factors switched on: the
        value axes in their units, ``push`` the signed impulse (N s), ``rough``
        the height H (m), ``floor_step`` dz (m).
      push_at: (k, phase) of the push: the step from support exchange k, the phase in [0, 1); None without a push.
      floor_step_at: (k, phase) of the floor step; None without one.
      rough_seed: the rough ground's seed; None without rough ground.
    """

    index: int
    values: dict[str, float]
    push_at: tuple[int, float] | None = None
    floor_step_at: tuple[int, float] | None = None
    rough_seed: int | None = None

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"index": self.index, **self.values}
        if self.push_at is not None:
            out["push_step"], out["push_phase"] = self.push_at
        if self.floor_step_at is not None:
            out["floor_step_step"], out["floor_step_phase"] = self.floor_step_at
        if self.rough_seed is not None:
            out["rough_seed"] = self.rough_seed
        return out


def draw_one(config: SamplingConfig, index: int) -> Sample:
    """Sample ``index`` of ``config`` (from ``default_rng([config.seed, index])``; every quantity is
    drawn, in a fixed order, whether its range is on or not)."""
    rng = np.random.default_rng([config.seed, index])
    k_low, k_high = config.push_steps

    def uniform(r):
        u = float(rng.uniform())  # always drawn, so a range switched off moves no other draw
        return None if r is None else float(r[0] + u * (r[1] - r[0]))

    magnitude, sign = uniform(config.push_impulses), 1.0 if rng.uniform() < 0.5 else -1.0
    push_at = (int(rng.integers(k_low, k_high + 1)), float(rng.uniform()))
    values: dict[str, float] = {}
    for key, name in _VALUE_FACTORS:
        v = uniform(getattr(config, key))
        if v is not None:
            values[name] = v
    rough, rough_seed = uniform(config.rough_heights), int(rng.integers(ROUGH_SEED_LOW, 2**31))
    dz, step_at_ = uniform(config.floor_steps), (int(rng.integers(k_low, k_high + 1)), float(rng.uniform()))
    push = None if magnitude is None or magnitude == 0 else sign * magnitude
    if push is not None:
        values["push"] = push
    if rough is not None and rough > 0:
        values["rough"] = rough
    if dz is not None and dz != 0:
        values["floor_step"] = dz
    return Sample(index, values, push_at if push is not None else None, step_at_ if "floor_step" in values else None,
                  rough_seed if "rough" in values else None)  # fmt: skip


def draw(config: SamplingConfig) -> list[Sample]:
    """The ``config.samples`` samples of ``config`` (see :func:`draw_one`)."""
    return [draw_one(config, i) for i in range(config.samples)]


@dataclasses.dataclass(frozen=True)
class SampleRunner:
    """Walks one :class:`Sample` (a picklable callable for the evaluators; see the module doc)."""

    gains: Gains
    sim: SimConfig
    duration: float

    def base(self, s: Sample) -> Scenario:
        """The sample's scenario without its push and floor step (every other disturbance applied)."""
        nominal = self.sim.nominal().replace(duration=self.duration, push=None)
        values: dict[str, Any] = {n: v for n, v in s.values.items() if AXES[n].kind == "value"}
        if "rough" in s.values:
            values["rough"] = (s.values["rough"], s.rough_seed)
        return combined(nominal, values)

    def scenario(self, s: Sample, first=None) -> tuple[Scenario, dict[str, Any]]:
        """The sample's whole scenario, its push at a clock time and its floor step at an x placed on
        ``first``, the walk of :meth:`base` (simulated when None), and what was placed where."""
        from biped.sim.simulate import simulate

        base = self.base(s)
        if "push" not in s.values and "floor_step" not in s.values:
            return base, {}
        if first is None:
            first = simulate(self.gains, record="fitness", **base.kwargs)
        placed: dict[str, Any] = {}
        out = base
        if "push" in s.values:
            k, phase = s.push_at
            step = step_at(first, k)
            placed["push_placed"] = step is not None
            if step is not None:
                pushed = combined(out, {"push": (phase, s.values["push"])})
                out = pushed.replace(push=pushed.at_time(step[0], step[1]), phase_push=None)
                placed["push_time_s"] = out.push[0]
        if "floor_step" in s.values:
            k, phase = s.floor_step_at
            step = step_at(first, k)
            placed["floor_step_placed"] = step is not None
            if step is not None:
                stepped = combined(out, {"floor_step": (phase, s.values["floor_step"])})
                out = stepped.replace(terrain=stepped.edge_terrain(step[2], step[3]), floor_step=None)
                placed["edge_x_m"] = edge_x(step[2], step[3], phase, out.robot)
        placed["first_walk_steps"] = int(first.summary["steps"])
        return out.replace(label=f"sample {s.index}"), placed

    def __call__(self, s: Sample) -> dict[str, Any]:
        from biped.experiments.robustness import outcome
        from biped.sim.simulate import simulate

        phased = "push" in s.values or "floor_step" in s.values
        first = simulate(self.gains, record="fitness", **self.base(s).kwargs) if phased else None
        scenario, placed = self.scenario(s, first)
        if phased and not placed.get("push_placed") and not placed.get("floor_step_placed"):
            traj = first  # nothing to place: the sample's walk is the first walk (simulate is deterministic)
        else:
            traj = simulate(self.gains, record="fitness", **scenario.kwargs)
        return {**outcome(traj, self.duration), **placed}


@dataclasses.dataclass(frozen=True)
class _Factor:
    name: str  # the breakdown's row
    unit: str
    key: str  # the range's key in SamplingConfig
    value: Any  # value(sample) -> float, or None where the sample has no such factor
    placed: str | None = None  # the result's flag that must be true for the sample to count
    split: Any = None  # split(range) -> the value that parts the halves; default the midpoint
    halves: tuple[str, str] = ("lower half", "upper half")
    shown: Any = None  # shown(range) -> the range the breakdown shows; default the key's range


def _factors(config: SamplingConfig, nominal: Mapping[str, float]) -> list[_Factor]:
    """The breakdown's factors of ``config`` (those switched on; a zero-width range splits nothing);
    ``nominal``: the value axes' nominal values, for the factors "distance from nominal"."""
    out = [_Factor(name, AXES[name].unit, key, lambda s, n=name: s.values.get(n)) for key, name in _VALUE_FACTORS]
    for key, name in _VALUE_FACTORS:  # a range around the nominal value: both of its ends may hurt
        r, c = getattr(config, key), nominal.get(name)
        if r is not None and c is not None and r[0] < c < r[1]:
            far = max(c - r[0], r[1] - c)
            out.append(_Factor(f"{name} off nominal", AXES[name].unit, key,
                               lambda s, n=name, c=c: None if n not in s.values else abs(s.values[n] - c),
                               split=lambda r, far=far: far / 2, halves=(f"within {far / 2:g} of {c:g}", "farther"),
                               shown=lambda r, far=far: (0.0, far)))  # fmt: skip
    push, floor = "push_placed", "floor_step_placed"
    out += [
        _Factor("push magnitude", "N s", "push_impulses", lambda s: abs(s.values["push"]) if "push" in s.values else None, push),
        _Factor("push direction", "", "push_impulses", lambda s: s.values.get("push"), push, split=lambda r: 0.0,
                halves=("backward", "forward"), shown=lambda r: (-r[1], r[1])),
        _Factor("push phase", "", "push_impulses", lambda s: s.push_at[1] if s.push_at else None, push,
                split=lambda r: 0.5, halves=("phase < 0.5", "phase >= 0.5"), shown=lambda r: (0.0, 1.0)),
        _Factor("push step", "support exchange", "push_impulses", lambda s: s.push_at[0] if s.push_at else None, push,
                split=lambda r: 0.5 * sum(config.push_steps), shown=lambda r: config.push_steps),
        _Factor("rough", "m", "rough_heights", lambda s: s.values.get("rough", 0.0 if config.rough_heights else None)),
        _Factor("floor step", "m", "floor_steps", lambda s: s.values.get("floor_step"), floor),
        _Factor("floor step phase", "", "floor_steps", lambda s: s.floor_step_at[1] if s.floor_step_at else None, floor,
                split=lambda r: 0.5, halves=("phase < 0.5", "phase >= 0.5"), shown=lambda r: (0.0, 1.0)),
    ]  # fmt: skip
    return [f for f in out if getattr(config, f.key) is not None]


def breakdown(config: SamplingConfig, samples: list[tuple[Sample, dict[str, Any]]],
              nominal: Mapping[str, float] | None = None) -> dict[str, dict[str, Any]]:  # fmt: skip
    """Per factor: survival among the samples in the lower and the upper half of its range (a value
    at the split counts as upper), with Fisher's exact test (two-sided) of the two halves.

    A value range around its ``nominal`` value (axis name -> value) has a second row, "NAME off
    nominal": the samples within half the range's larger distance from nominal against those
    farther (a gait may fail at both ends, which the halves of the range would not show).  A
    sample whose push (floor step) was not placed counts for no push (floor step) factor.
    """
    from scipy import stats

    out: dict[str, dict[str, Any]] = {}
    for f in _factors(config, nominal or {}):
        r = getattr(config, f.key)
        split = f.split(r) if f.split is not None else 0.5 * (r[0] + r[1])
        if f.split is None and r[0] == r[1] or f.shown is not None and f.shown(r)[0] == f.shown(r)[1]:
            continue  # a zero-width range: every sample has the same value
        counts = {h: [0, 0] for h in f.halves}  # [n, survived]
        for s, res in samples:
            v = f.value(s)
            if v is None or (f.placed is not None and not res.get(f.placed, False)):
                continue
            c = counts[f.halves[v >= split]]
            c[0] += 1
            c[1] += bool(res["survived"])
        (n_lo, s_lo), (n_hi, s_hi) = counts[f.halves[0]], counts[f.halves[1]]
        p = float(stats.fisher_exact([[s_lo, n_lo - s_lo], [s_hi, n_hi - s_hi]]).pvalue) if n_lo and n_hi else None
        out[f.name] = {
            "unit": f.unit,
            "range": list(r if f.shown is None else f.shown(r)),
            "split": split,
            **{side: {"half": h, "n": n, "survived": k, "fraction": (k / n) if n else None}
               for side, (h, (n, k)) in zip(("lower", "upper"), counts.items())},
            "difference": (s_hi / n_hi - s_lo / n_lo) if n_lo and n_hi else None,
            "fisher_p": p,
        }  # fmt: skip
    return out


def hurts_most(factors: dict[str, dict[str, Any]]) -> tuple[str, str] | None:
    """(factor, ``"lower"`` or ``"upper"``: its worse half) whose two halves' survival differ most
    clearly: the smallest Fisher p (ties: the larger difference), so that a large difference between
    a handful of samples does not outrank a smaller one between a hundred; None when no halves differ."""
    rows = [(f["fisher_p"], -abs(f["difference"]), name) for name, f in factors.items() if f["difference"]]
    if not rows:
        return None
    name = min(rows)[2]
    return name, "lower" if factors[name]["difference"] > 0 else "upper"


@dataclasses.dataclass
class SampledResult:
    """What :func:`sampled` found.

    Attributes:
      config: the ranges and the draw.
      duration: s, every walk's length.
      nominal: the unperturbed walk's verdict.
      samples: every sample with its result (the referee's verdict, and where its push and floor step were placed).
      survived: samples that survived.
      interval: the exact two-sided 95 % Clopper-Pearson interval of the survival fraction.
      factors: the per-factor breakdown (:func:`breakdown`).
      metastability: the MFPT on rough ground, when asked for (as the grid's).
    """

    config: SamplingConfig
    duration: float
    nominal: dict[str, Any]
    samples: list[tuple[Sample, dict[str, Any]]]
    survived: int
    interval: tuple[float, float]
    factors: dict[str, dict[str, Any]]
    metastability: Any = None

    @property
    def fraction(self) -> float:
        return self.survived / len(self.samples)

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON types (``robustness.json`` of ``biped robustness --sample``)."""
        worst = hurts_most(self.factors)
        return {
            "duration_s": self.duration,
            "survived_definition": "no fall or divergence within the duration, and at least one support exchange "
            "in its last quarter",
            "nominal": self.nominal,
            "sampled": {
                "samples": len(self.samples),
                "seed": self.config.seed,
                "survived": self.survived,
                "fraction": self.fraction,
                "interval": list(self.interval),
                "interval_method": f"exact two-sided Clopper-Pearson, {100 * CONFIDENCE:g} %",
                "ranges": self.config.ranges(),
                "factors": self.factors,
                "hurts_most": None if worst is None else {"factor": worst[0], "half": self.factors[worst[0]][worst[1]]["half"]},
            },
            **({} if self.metastability is None else {"metastability": self.metastability.to_dict()}),
            "samples": [{**s.to_dict(), **r} for s, r in self.samples],
        }


def sampled(
    gains: Gains | str,
    config: SamplingConfig | None = None,
    *,
    duration: float = 20.0,
    sim: SimConfig | None = None,
    executor: str = "process",
    workers: int | None = None,
    mfpt=None,
) -> SampledResult:
    """Walks ``config.samples`` drawn scenarios (see the module doc) and summarises their survival.

    Args:
      gains: the gains, or a name or file for :func:`load_gains`.
      config: the ranges and the draw (default :class:`SamplingConfig`).
      duration: s, every walk's length (> 0).
      sim: the nominal walk's robot, controller, start, slope and terrain (default: the gain set's).
      executor, workers: how the samples run (:func:`biped.evaluate.make_evaluator`); the verdicts
        do not depend on them.
      mfpt: also estimate the MFPT on rough ground with these settings (as :func:`biped.experiments.robustness.robustness`).

    Raises:
      BipedError: for bad arguments.
    """
    from biped.evaluate import make_evaluator
    from biped.experiments.robustness import outcome
    from biped.sim.simulate import simulate

    gains = load_gains(gains)
    sim = sim or SimConfig.for_gains(gains)
    config = config or SamplingConfig()
    duration = check_finite_number(duration, "duration")
    if duration <= 0:
        raise BipedError(f"duration must be > 0 s, got {duration}")
    if config.floor_steps is not None:
        terrain = sim.nominal().terrain
        if terrain is not None:
            for dz in config.floor_steps:
                terrain.check_step(dz, "sampling.floor_steps")
    base = sim.nominal().replace(duration=duration, push=None)
    nominal = outcome(simulate(gains, record="fitness", **base.kwargs), duration)
    samples = draw(config)
    runner = SampleRunner(gains, sim, duration)
    with make_evaluator(executor, runner, workers=workers) as evaluator:
        results = evaluator.map(samples)
    paired = list(zip(samples, results))
    survived = sum(bool(r["survived"]) for r in results)
    out = SampledResult(config, duration, nominal, paired, survived, clopper_pearson(survived, len(samples)),
                        breakdown(config, paired, {name: AXES[name].nominal(base) for _, name in _VALUE_FACTORS}))  # fmt: skip
    if mfpt is not None:
        from biped.experiments.metastability import mfpt as estimate_mfpt

        out.metastability = estimate_mfpt(gains, mfpt, sim=sim, executor=executor, workers=workers)
    return out


def _pct(x: float | None) -> str:
    return "-" if x is None else f"{100 * x:.1f} %"


def format_sampled(result: SampledResult, *, title: str = "", failures: int = 10) -> str:
    """A readable summary of :class:`SampledResult` (the first ``failures`` failed samples listed)."""
    lo, hi = result.interval
    n = len(result.samples)
    lines = [title] if title else []
    nom = result.nominal
    lines.append(f"  nominal walk        {'survives' if nom['survived'] else 'does not survive'} {result.duration:g} s "
                 f"({nom['steps']} steps, {nom['distance_m']:.2f} m)")  # fmt: skip
    lines.append(f"  survived means      no fall within {result.duration:g} s and still stepping in its last quarter")
    lines.append(f"  sampled             {result.survived} of {n} survive ({_pct(result.fraction)}), 95 % interval "
                 f"{_pct(lo)} .. {_pct(hi)} (exact Clopper-Pearson), seed {result.config.seed}")  # fmt: skip
    lines.append("  ranges              " + ", ".join(f"{k} {'off' if r is None else f'{r[0]:g}..{r[1]:g}'}"
                                                     for k, r in result.config.ranges().items()))  # fmt: skip
    if result.factors:
        lines.append("  survival by factor (lower half | upper half of its range; Fisher's exact p):")
        for name, f in result.factors.items():
            (h0, c0), (h1, c1) = ((f[side]["half"], f[side]) for side in ("lower", "upper"))
            unit = f" {f['unit']}" if f["unit"] else ""
            p = "-" if f["fisher_p"] is None else f"{f['fisher_p']:.2g}"
            lines.append(f"    {name:<24} {f['range'][0]:g}..{f['range'][1]:g}{unit}: {h0} {c0['survived']}/{c0['n']} "
                         f"({_pct(c0['fraction'])}) | {h1} {c1['survived']}/{c1['n']} ({_pct(c1['fraction'])}), p {p}")  # fmt: skip
        worst = hurts_most(result.factors)
        if worst is not None:
            lines.append(f"  hurts most          {worst[0]}, its {result.factors[worst[0]][worst[1]]['half']}")
    failed = [(s, r) for s, r in result.samples if not r["survived"]]
    if failed:
        lines.append(f"  failed samples ({len(failed)}; every sample's values in --json / robustness.json):")
        for s, r in failed[:failures]:
            values = ", ".join(f"{k} {v:+.3g}" for k, v in s.values.items())
            why = r["fall_reason"] or ("stopped" if not r["fell"] else "fell")
            extra = "" if r.get("push_placed", True) else " (push not placed: the walk without it made too few steps)"
            lines.append(f"    #{s.index:<4} {why} at {r['balance_time_s']:.2f} s: {values}{extra}")
        if len(failed) > failures:
            lines.append(f"    ... and {len(failed) - failures} more")
    if result.metastability is not None:
        lines.append(f"  {result.metastability}")
    return "\n".join(lines)
