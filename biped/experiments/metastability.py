"""Metastability on rough ground: the mean first-passage time (MFPT) of a gait, in steps.

:func:`mfpt` walks the gain set (with its settings, :meth:`SimConfig.for_gains`)
on rough ground of height ``H`` (pieces 0.1 m long at heights uniform in
``+-H`` m, :meth:`biped.sim.terrain.Terrain.rough`), one walk of up to
``duration`` s per seed 0 .. N-1, each seed a fresh stretch of ground,
through an evaluator (a process pool by default, so the walks use every
core).  Each walk counts its support exchanges before it falls (the Robot
Falling event or a divergence) or its time is up; the estimator
(:func:`biped.analysis.metastability.estimate_mfpt`) turns them into the
MFPT with its exact 95 % interval, by **Monte Carlo over seeds** (not from a
Markov chain of the return map).

**The warm-up.** The first :data:`WARMUP_STEPS` steps of every walk are not
at risk: they are the start's transient from the initial condition to the
limit cycle, and a fall there would measure the start, not metastability.
So the ground is flat for them: the rough ground begins just past the toe of
the stance foot at the nominal walk's ``warmup``-th support exchange
(:func:`rough_start`), every walk is the nominal walk until then, and its
first footfall on rough ground is step ``warmup + 1``, the first step at
risk.  A walk that falls within the warm-up anyway (a gait that cannot walk
that far on the flat) is a *start fall*, reported and not counted.
``docs/explanation/metastability.md`` says why, and what the estimator was
validated on.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from biped.analysis.metastability import HazardTest, MFPTEstimate, constant_hazard_test, estimate_mfpt
from biped.control.gains import Gains, load_gains
from biped.errors import BipedError, check_count, check_finite_number
from biped.sim import limits
from biped.sim.config import SimConfig
from biped.settings import setting
from biped.sim.terrain import MAX_REACH, MAX_ROUGH_HEIGHT, Terrain

SEEDS = 20  # walks (rough-ground seeds 0 .. SEEDS - 1)
MAX_SEEDS = 1000  # walks, 50 times SEEDS (research uses up to 40)
DURATION = 120.0  # s, each walk's longest
#: The steps of each walk not at risk, walked on flat ground, the start's transient (``biped analyze
#: --gains robust-v1`` finds the walk within tolerance of its fixed point from step 3) and two steps more.
WARMUP_STEPS = 5  # steps
#: In m/s, faster than any gait walks, so the rough ground reaches REACH_SPEED * duration past its start.
REACH_SPEED = 1.5  # m/s
#: In m, the flat ground past the warm-up's last stance toe before the rough ground begins.
TOE_CLEARANCE = 0.02  # m
METHOD = "Monte Carlo over rough-ground seeds: geometric MLE (steps at risk / falls), exact Clopper-Pearson interval"


@dataclasses.dataclass(frozen=True)
class RoughWalk:
    """Walks the gain set on rough ground of one seed (a picklable callable for the evaluators).

    Attributes:
      gains: the controller's gains.
      sim: the nominal walk's robot, controller, start, slope (and terrain, which the roughness is added to).
      height: m, the roughness +-H.
      duration: s, the walk's longest.
      extent: m, how far the rough ground reaches past its start.
      start: m, where the rough ground begins (:func:`rough_start`).
    """

    gains: Gains
    sim: SimConfig
    height: float
    duration: float
    extent: float
    start: float

    def terrain(self, seed: int) -> Terrain:
        """The ground of walk ``seed``: the nominal walk's terrain (if any) made rough from ``start`` on."""
        base = self.sim.nominal().kwargs.get("terrain") or Terrain()
        return dataclasses.replace(base, rough_height=self.height, rough_seed=seed, rough_extent=self.extent,
                                   rough_start=self.start)  # fmt: skip

    def __call__(self, seed: int) -> dict[str, Any]:
        from biped.sim.simulate import simulate

        kwargs = self.sim.nominal().replace(duration=self.duration, push=None).kwargs
        kwargs["terrain"] = self.terrain(seed)
        s = simulate(self.gains, record="fitness", **kwargs).summary
        return {
            "seed": seed,
            "steps": int(s["steps"]),
            "fell": bool(s["fell"]),
            "fall_reason": s["fall_reason"],
            "balance_time_s": float(s["balance_time_s"]),
            "distance_m": float(s["distance_m"]),
        }


@dataclasses.dataclass(frozen=True)
class MetastabilityResult:
    """What :func:`mfpt` found.

    Attributes:
      height: m, the roughness +-H.
      duration: s, each walk's longest.
      estimate: the MFPT and its interval (:class:`~biped.analysis.metastability.MFPTEstimate`).
      walks: per seed: seed, steps, fell, fall_reason, balance_time_s, distance_m.
      extent: m, how far each walk's rough ground reached.
      start: m, where it began (past the warm-up's last stance toe).
      hazard: the check of the constant hazard the estimate assumes
        (:func:`~biped.analysis.metastability.constant_hazard_test`).
      note: one line on anything to know, or "".
    """

    height: float
    duration: float
    estimate: MFPTEstimate
    walks: tuple[dict[str, Any], ...]
    extent: float
    start: float
    hazard: HazardTest | None = None
    note: str = ""

    def __str__(self) -> str:
        e = self.estimate
        head = f"MFPT on ±{self.height:g} m rough ground:"
        counts = f"{e.episodes} walks, {e.falls} falls"
        if e.warmup:
            counts += f" after the first {e.warmup} steps, {e.start_falls} before"
        if e.steps == 0:
            return f"{head} unknown, no step at risk ({counts})"
        if e.lower_bound_only and not e.start_falls:
            counts = f"{e.episodes} walks, none fell"
        return f"{head} {e.phrase(counts)}"

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON types (the ``metastability`` entry of ``robustness.json``)."""
        return {
            "height_m": self.height,
            "duration_s": self.duration,
            "rough_start_m": self.start,
            "rough_extent_m": self.extent,
            "piece_length_m": Terrain().rough_length,
            "summary": str(self),
            "mfpt": self.estimate.to_dict(),
            "constant_hazard": None if self.hazard is None else {**dataclasses.asdict(self.hazard), "summary": str(self.hazard)},
            "note": self.note,
            "walks": list(self.walks),
        }


@dataclasses.dataclass(frozen=True)
class MFPTConfig:
    """How :func:`mfpt` measures: the ground's roughness, the walks, the warm-up.

    Raises:
      BipedError: naming the field that is out of range and the fix.
    """

    height: float = setting(
        0.01, unit="m", doc=f"Rough ground's height: pieces 0.1 m long, each uniform in +-height (in (0, {MAX_ROUGH_HEIGHT:g}])."
    )
    seeds: int = setting(SEEDS, unit="", doc="Walks, one per rough-ground seed 0 .. seeds - 1 (1 to 1000).")
    duration: float = setting(
        DURATION, unit="s", doc="Each walk's longest (at most 600 s); a walk still up then is right-censored."
    )
    warmup: int = setting(
        WARMUP_STEPS, unit="steps",
        doc="Steps of each walk not at risk (the start's transient); a fall within them is a start fall, not counted.",
    )  # fmt: skip

    def __post_init__(self):
        h = check_finite_number(self.height, "the MFPT's rough height (--mfpt, [metastability] height)")
        if not 0.0 < h <= MAX_ROUGH_HEIGHT:
            raise BipedError(f"the MFPT's rough height (--mfpt, [metastability] height) must be in (0, {MAX_ROUGH_HEIGHT:g}] m, got {h:g}; "
                             "e.g. 0.01 for +-1 cm")  # fmt: skip
        object.__setattr__(self, "height", h)
        object.__setattr__(self, "seeds", check_count(self.seeds, "the MFPT's seeds (--mfpt-seeds, [metastability] seeds)"))
        if self.seeds > MAX_SEEDS:  # 1e9 listed a billion seeds before the first walk: memory, not an answer
            raise BipedError(f"the MFPT's seeds (--mfpt-seeds, [metastability] seeds) must be at most {MAX_SEEDS:,} "
                             f"(50 times the default {SEEDS}), got {self.seeds:,}; each seed is a walk of up to the MFPT's duration")
        object.__setattr__(self, "duration", limits.check_duration(self.duration, "the MFPT's walk duration (--mfpt-duration, [metastability] duration)"))
        object.__setattr__(self, "warmup", check_count(self.warmup, "the MFPT's warm-up steps (--mfpt-warmup, [metastability] warmup)", minimum=0))

    @property
    def extent(self) -> float:
        """m, how far the rough ground reaches: REACH_SPEED * duration (600 s: 900 m of the 1000 m allowed)."""
        return float(min(math.ceil(REACH_SPEED * self.duration), MAX_REACH - Terrain().rough_start))


def rough_start(gains: Gains, sim: SimConfig, warmup: int) -> tuple[float, str]:
    """m, where the rough ground begins so that the first ``warmup`` steps are on the flat, and a note.

    The nominal walk (on ``sim``'s own ground) to its ``warmup``-th support
    exchange: just past that stance foot's toe (TOE_CLEARANCE beyond it).  With
    ``warmup`` 0, or a nominal walk that falls or stops before it (said in the
    note), the terrain's default start (the first footfall is on rough ground).
    """
    from biped.sim.simulate import simulate

    default = Terrain().rough_start
    if warmup == 0:
        return default, ""
    traj = simulate(gains, record="fitness", stop_after_steps=warmup + 1,  # exchange warmup's tick recorded
                    **sim.nominal().replace(duration=limits.MAX_DURATION, push=None).kwargs)  # fmt: skip
    states = traj.exchange_states
    if len(states) < warmup + 1:
        return default, (f"the nominal walk makes {min(len(states), warmup)} of the {warmup} warm-up steps on flat ground, so the "
                         f"rough ground begins at {default:g} m")  # fmt: skip
    i = int(np.searchsorted(traj.time, states[warmup - 1].time - 1e-9))
    return max(float(traj.support_ankle_x[i]) + sim.robot.toe_offset + TOE_CLEARANCE, default), ""


def mfpt(
    gains: Gains | str,
    config: MFPTConfig | None = None,
    *,
    sim: SimConfig | None = None,
    executor: str = "process",
    workers: int | None = None,
) -> MetastabilityResult:
    """The MFPT of the gain set on rough ground (see the module doc).

    Args:
      gains: the gains, or a name or file for :func:`load_gains`.
      config: the roughness, the walks and the warm-up (default :class:`MFPTConfig`: +-1 cm,
        20 walks of up to 120 s, 5 warm-up steps).
      sim: the nominal walk (default: the gain set's settings, :meth:`SimConfig.for_gains`).
      executor, workers: how the walks run (:func:`biped.evaluate.make_evaluator`).

    Returns:
      :class:`MetastabilityResult`.

    Raises:
      BipedError: for bad arguments.
    """
    from biped.evaluate import make_evaluator

    gains = load_gains(gains)
    sim = sim or SimConfig.for_gains(gains)
    config = config or MFPTConfig()
    if not isinstance(config, MFPTConfig):
        raise BipedError(f"config must be an MFPTConfig, got {type(config).__name__}")
    start, note = rough_start(gains, sim, config.warmup)
    runner = RoughWalk(gains, sim, config.height, config.duration, config.extent, start)
    with make_evaluator(executor, runner, workers=workers) as evaluator:
        walks = tuple(evaluator.map(list(range(config.seeds))))
    steps, fell = [w["steps"] for w in walks], [w["fell"] for w in walks]
    estimate = estimate_mfpt(steps, fell, warmup=config.warmup, method=METHOD)
    hazard = constant_hazard_test(steps, fell, warmup=config.warmup)
    reach = start + config.extent
    outran = [w["seed"] for w in walks if w["distance_m"] > reach]
    if outran:  # cannot happen below REACH_SPEED; said rather than flat steps counted silently
        note = "; ".join(filter(None, [note, f"walks {outran} outran the rough ground ({reach:g} m)"]))
    return MetastabilityResult(config.height, config.duration, estimate, walks, config.extent, start, hazard, note)
