"""How robust is a gait?  Survival of a long walk under pushes, slopes, start speeds, masses and friction.

:func:`robustness` simulates one walk per case of a grid (each case changes
one thing against the nominal walk) through an evaluator, so the cases run
in parallel, and summarises what the gait survives.  It is the referee of
the robust learning: its default grid is held out from the shipped
experiments' training sets (other phases and impulses).

**Survived** (:meth:`biped.task.GaitTask.survived`): the walk runs its whole
duration (default 20 s) without the Robot Falling event or a divergence,
*and* it is still walking at the end: at least one support exchange in the
last quarter of the duration (a robot that stops and stands has not survived).

The grid (:class:`Grid`; defaults in the module constants; every axis can be
given, an empty one is not run):

* **Pushes** on the torso COM along the ground (as ``biped walk --push``: a
  constant force over the one 3 ms control period that holds the push
  time), impulses :data:`PUSH_IMPULSES` (+-0.5 to +-20 N s, finer near zero;
  positive forward), each at the phases :data:`PUSH_PHASES` (eighths of the
  step) of step ``push_step``: the push time is ``t_k + phase (t_{k+1} -
  t_k)`` with ``t_k`` the ``push_step``-th support exchange (0-based) of the
  unperturbed walk, so phase 0 is the heel strike's first tick.  Step 5 lies after the start's transient and leaves most of the
  walk to recover.
* **Slopes** :data:`SLOPES`, degrees, positive uphill.
* **Start speeds** :data:`START_SPEEDS`, m/s: the initial condition's speed
  (the paper's 0.75 m/s is the nominal).
* **Mass changes** :data:`MASS_CHANGES`, percent, two ways: ``mass_all``
  scales every link's mass and inertia (a heavier or lighter robot with the
  same motors; biped.sim.config.scaled_masses), and ``mass_torso`` the
  torso's alone (a payload).
* **Friction** :data:`FRICTIONS`, the ground's sliding coefficient.
* **Floor steps** (m, + up), each met at every phase of ``push_phases`` of
  step ``push_step``, as the pushes: the edge is at ``x_k + toe_offset +
  phase L_k`` (:func:`biped.sim.axes.edge_x`), ``x_k`` the unperturbed
  walk's stance ankle x at exchange ``push_step`` and ``L_k`` that step's
  length (:func:`biped.sim.axes.step_at`), so over the phases the edge
  takes every place relative to the next footfall; a height survives if it
  survives at every phase.
* **Rough ground** (m): heights uniform in +-H from the start, on every seed
  of ``rough_seeds`` (held out: training's default seed is 0); a height
  survives if it survives on every seed.

The nominal value of each axis (0 N s, the config's slope, 0 %, the initial
condition's speed, the spec's friction) is always in its grid.  Summaries:
for pushes, at every phase and overall (the smallest over phases), the
largest forward and backward impulse such that the walk survives every push
of that direction up to it (contiguous from zero); for every other axis, the
contiguous range around the nominal value that survives.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from biped.control.gains import Gains, load_gains
from biped.errors import BipedError, check_finite_number
from biped.experiments.metastability import MFPTConfig, MetastabilityResult
from biped.sim.axes import AXES, PUSH_PHASES, PUSH_STEP, ROUGH_SEEDS, Scenario, check_phases, check_push_step
from biped.sim.axes import case_count, check_seeds, edge_x, step_at
from biped.sim.axes import case as perturbed
from biped.sim.config import SimConfig
from biped.sim.terrain import Terrain
from biped.task import GaitTask

DURATION = 20.0  # s
#: The referee's case kinds: the axes that are not clock pushes, in registry order.
KINDS = tuple(a.name for a in AXES.values() if a.refereed)
UNITS = {a.name: a.unit for a in AXES.values()}
_GRID_AXES = tuple(a for a in AXES.values() if a.refereed)


#: The most cases a robustness grid may have: about 50 times the referee's 413 (Grid()).
MAX_CASES = 20_000


def _with_grid_axes(cls):
    """Adds one field per axis of the referee (its key, its held-out defaults)."""
    from biped.settings import setting

    for a in _GRID_AXES:
        cls.__annotations__[a.key] = "tuple"
        setattr(cls, a.key, setting(default=a.referee, unit=a.unit, doc=a.doc))
    return cls


@dataclasses.dataclass(frozen=True)
@_with_grid_axes
class Grid:
    """The cases of a robustness test: a list of values per axis of :data:`biped.sim.axes.AXES`
    (the same keys and units as training's ``[perturbations]``; an empty list is not run),
    with the pushes at ``push_phases`` of step ``push_step``.  Checked on construction by
    each axis' own check."""

    push_phases: tuple[float, ...] = PUSH_PHASES
    push_step: int = PUSH_STEP
    rough_seeds: tuple[int, ...] = ROUGH_SEEDS

    def __post_init__(self):
        for a in _GRID_AXES:
            values = a.values(getattr(self, a.key), where="grid")
            object.__setattr__(self, a.key, tuple(sorted(set(values))))
        object.__setattr__(self, "push_phases", tuple(sorted(set(check_phases(self.push_phases, "push_phases")))))
        check_push_step(self.push_step, "push_step")
        object.__setattr__(self, "rough_seeds", tuple(sorted(set(check_seeds(self.rough_seeds, "rough_seeds")))))
        if self.size > MAX_CASES:  # --push-impulses x --push-phases of 1000 values each: a million walks, for days
            raise BipedError(f"the robustness grid has {self.size:,} cases (every push_impulses and floor_steps value at "
                             f"every push_phases value, every rough_heights value on every rough_seeds one), more than "
                             f"{MAX_CASES:,} (about 50 times the referee's 413); give fewer values")

    @property
    def size(self) -> int:
        """The perturbed walks of the grid (the nominal one not counted); not __len__, so an empty grid stays truthy."""
        return case_count(self, _GRID_AXES)


RESULT_NAME = "robustness.json"
FIGURE_NAME = "survival.png"


@dataclasses.dataclass(frozen=True)
class Case:
    """One perturbed walk: axis ``kind`` (one of KINDS) at ``value`` (its unit in UNITS).

    ``phase`` for pushes and floor steps at a phase, ``time`` (s, on the
    episode's clock) only for pushes, ``x`` (m, the edge) only for floor
    steps, ``seed`` only for rough ground (none for the nominal value, which
    is the unperturbed walk).
    """

    kind: str
    value: float
    phase: float | None = None
    time: float | None = None
    x: float | None = None
    seed: int | None = None

    @property
    def label(self) -> str:
        a = AXES[self.kind]
        if self.phase is not None:
            return f"{a.label(self.value)} at phase {self.phase:g}"
        return a.label(self.value) if self.seed is None else f"{a.label(self.value)} seed {self.seed}"


@dataclasses.dataclass(frozen=True)
class CaseRunner:
    """Simulates one :class:`Case` (a picklable callable for the evaluators)."""

    gains: Gains
    sim: SimConfig
    duration: float

    def scenario(self, c: Case) -> Scenario:
        """The walk of case ``c``: the nominal one perturbed along its axis (a push at its time)."""
        nominal = self.sim.nominal().replace(duration=self.duration, push=None)
        kind = AXES[c.kind].kind
        if kind == "phase_push":
            return nominal.replace(push=(c.time, c.value) if c.value != 0 else None)
        if kind == "phase_step":
            return nominal if c.x is None else perturbed(nominal, c.kind, c.value, phase=c.phase).replace(
                terrain=(nominal.terrain or Terrain()).with_step(c.x, c.value), floor_step=None)  # fmt: skip
        if kind == "seeded":
            return nominal if c.seed is None else perturbed(nominal, c.kind, c.value, seed=c.seed)
        return perturbed(nominal, c.kind, c.value)

    def spec(self, c: Case):
        """The robot of case ``c``."""
        return self.scenario(c).robot

    def __call__(self, c: Case) -> dict[str, Any]:
        from biped.sim.simulate import simulate

        traj = simulate(self.gains, record="fitness", **self.scenario(c).kwargs)
        return outcome(traj, self.duration)


def outcome(traj, duration: float) -> dict[str, Any]:
    """A walk's result: the Task's referee verdict (:meth:`biped.task.GaitTask.outcome`)."""
    return GaitTask().outcome(traj, duration)


@dataclasses.dataclass
class RobustnessResult:
    """What :func:`robustness` found.

    Attributes:
      nominal: the unperturbed walk's result (as every case's: survived, fell, ...).
      cases: every case with its result, in grid order.
      push_times: phase -> push time (s), or {} when the nominal walk has too few steps.
      pushes: per phase ("0.25") and "overall": {"forward": N s, "backward": N s (negative)}; None
        for a direction the grid has no push in.
      ranges: kind -> [low, high], the contiguous range around nominal that survives (None: not even nominal).
      note: one line on anything not run.
      duration: s.
      metastability: the MFPT on rough ground (:func:`biped.experiments.metastability.mfpt`), when asked for.
    """

    nominal: dict[str, Any]
    cases: list[tuple[Case, dict[str, Any]]]
    push_times: dict[str, float]
    pushes: dict[str, dict[str, float | None]]
    ranges: dict[str, list[float] | None]
    grid: dict[str, list[float]]
    duration: float
    note: str = ""
    metastability: MetastabilityResult | None = None

    def survived(self, kind: str) -> tuple[list[float], list[bool]]:
        """The grid values of ``kind`` and whether each survived (pushes: any phase, first; floor
        steps and rough ground: once per value, survived if it survived at every phase or seed)."""
        if not isinstance(kind, str) or kind not in AXES:  # was a KeyError
            raise BipedError(f"survived's kind must be a perturbation axis, one of {', '.join(AXES)}; got {kind!r:.40}")
        pairs = [(c.value, r["survived"]) for c, r in self.cases if c.kind == kind]
        if AXES[kind].kind in ("phase_step", "seeded"):
            every: dict[float, bool] = {}
            for v, ok in pairs:
                every[v] = every.get(v, True) and ok
            pairs = sorted(every.items())
        return [v for v, _ in pairs], [ok for _, ok in pairs]

    def push_matrix(self) -> tuple[list[float], list[float], np.ndarray]:
        """(impulses, phases, survived (phases x impulses)) of the push grid."""
        impulses, phases = self.grid["push"], self.grid["phase"]
        table = np.zeros((len(phases), len(impulses)), dtype=bool)
        for case, res in self.cases:
            if case.kind == "push":
                table[phases.index(case.phase), impulses.index(case.value)] = res["survived"]
        return impulses, phases, table

    def to_dict(self) -> dict[str, Any]:
        """The result as plain JSON types (what ``robustness.json`` holds)."""
        return {
            "duration_s": self.duration,
            "survived_definition": "no fall or divergence within the duration, and at least one support exchange "
            "in its last quarter",
            "nominal": self.nominal,
            "largest_push_Ns": self.pushes,
            "push_times_s": self.push_times,
            "ranges": self.ranges,
            "grid": self.grid,
            "note": self.note,
            **({} if self.metastability is None else {"metastability": self.metastability.to_dict()}),
            "cases": [{"kind": c.kind, "value": c.value, "phase": c.phase, "time_s": c.time,
                       **({} if c.x is None else {"edge_x_m": c.x}), **({} if c.seed is None else {"seed": c.seed}),
                       **r} for c, r in self.cases],  # fmt: skip
        }


def _values(values: Sequence[float], name: str, *, include: float | None = None) -> list[float]:
    out = []
    for v in values:
        out.append(check_finite_number(v, name))
    if include is not None and include not in out:
        out.append(include)
    return sorted(set(out))


def _contiguous(values: Sequence[float], ok: Sequence[bool], nominal: float) -> list[float] | None:
    """The range [low, high] of the run of survived values around ``nominal`` (None if nominal failed)."""
    order = np.argsort(values)
    v, s = np.asarray(values, dtype=float)[order], np.asarray(ok, dtype=bool)[order]
    idx = np.flatnonzero(v == nominal)
    if not idx.size or not s[idx[0]]:
        return None
    lo = hi = int(idx[0])
    while lo > 0 and s[lo - 1]:
        lo -= 1
    while hi < v.size - 1 and s[hi + 1]:
        hi += 1
    return [float(v[lo]), float(v[hi])]


def _largest_push(impulses: Sequence[float], ok: Sequence[bool], sign: float) -> float | None:
    """The largest impulse of ``sign`` such that every push of that sign up to it survived (0 if the
    smallest failed), or None when the grid has no push of that sign (nothing was tried)."""
    pairs = sorted(((abs(i), s) for i, s in zip(impulses, ok) if i * sign > 0), key=lambda p: p[0])
    if not pairs:
        return None
    best = 0.0
    for magnitude, ok_here in pairs:
        if not ok_here:
            break
        best = magnitude
    return float(sign * best) + 0.0  # no -0.0


def _at_every_phase(phases: Sequence[dict[str, float | None]]) -> dict[str, float | None]:
    """The largest push survived at every phase (each phase's :func:`_largest_push` in both directions):
    the smallest forward one and the backward one nearest zero, None for a direction not tried (every
    phase has the same impulses, so a direction is tried at all of them or at none)."""
    return {
        "forward": None if phases[0]["forward"] is None else min(p["forward"] for p in phases),
        "backward": None if phases[0]["backward"] is None else max(p["backward"] for p in phases),
    }


def robustness(
    gains: Gains | str,
    *,
    duration: float = DURATION,
    sim: SimConfig | None = None,
    grid: Grid | None = None,
    executor: str = "process",
    workers: int | None = None,
    mfpt: MFPTConfig | None = None,
) -> RobustnessResult:
    """Simulates the grid of perturbed walks and summarises what survives (see the module doc).

    Args:
      gains: the gains, or a name or file for :func:`load_gains`.
      duration: s, every walk's length (> 0).
      sim: robot, controller, initial condition and slope of the nominal walk
        (default: the gain set's settings, :meth:`SimConfig.for_gains`).
      grid: the cases (default :class:`Grid`, the held-out grid).
      executor, workers: how the cases run (:func:`biped.evaluate.make_evaluator`).
      mfpt: also estimate the mean first-passage time on rough ground
        (:func:`biped.experiments.metastability.mfpt`) with these settings; None: not.

    Returns:
      :class:`RobustnessResult`.

    Raises:
      BipedError: for bad arguments.
    """
    from biped.evaluate import make_evaluator
    from biped.sim.simulate import simulate

    for name, value, kind, how in (("sim", sim, SimConfig, "SimConfig.for_gains(gains) or SimConfig.from_mapping(tables)"),
                                   ("grid", grid, Grid, "biped.Grid(slopes=..., ...)"),
                                   ("mfpt", mfpt, MFPTConfig, "biped.experiments.metastability.MFPTConfig(...)")):
        if value is not None and not isinstance(value, kind):  # {} was "not given", a str an AttributeError
            raise BipedError(f"robustness's {name} must be a {kind.__name__} ({how}) or None, got {type(value).__name__} {value!r:.40}")
    gains = load_gains(gains)
    sim = sim or SimConfig.for_gains(gains)  # the gain set's robot, controller and start, as on the command line
    grid = grid or Grid()
    duration = check_finite_number(duration, "duration")
    if duration <= 0:
        raise BipedError(f"duration must be > 0 s, got {duration}")
    base = sim.nominal()
    nominals = {a.name: a.nominal(base) for a in _GRID_AXES if a.summary == "range"}
    axes = {name: _values(getattr(grid, AXES[name].key), name, include=nominal) if getattr(grid, AXES[name].key) else []
            for name, nominal in nominals.items()}  # fmt: skip
    impulses, phases, push_step = list(grid.push_impulses), list(grid.push_phases), grid.push_step

    runner = CaseRunner(gains, sim, duration)
    nominal_traj = simulate(gains, record="fitness", **base.replace(duration=duration, push=None).kwargs)
    nominal = outcome(nominal_traj, duration)
    states = nominal_traj.exchange_states
    note = ""
    cases: list[Case] = []
    push_times: dict[str, float] = {}
    if impulses and phases:
        if len(states) > push_step + 1:
            t_k, period = states[push_step].time, states[push_step + 1].time - states[push_step].time
            for phase in phases:
                t = t_k + phase * period
                push_times[f"{phase:g}"] = t
                cases += [Case("push", j, phase=phase, time=t) for j in impulses]
        else:
            note = (
                f"no pushes: the unperturbed walk has {len(states)} support exchanges, and pushes are placed in "
                f"step {push_step} (it needs {push_step + 2})"
            )
    for dz in axes.get("floor_step", ()):
        (base.terrain or Terrain()).check_step(dz, "grid.floor_steps")
    step = step_at(nominal_traj, push_step)
    for kind in axes:
        a, nominal_value = AXES[kind], nominals[kind]
        for v in axes[kind]:
            if a.kind == "phase_step" and v != nominal_value:
                if step is None:
                    continue  # said in the note below
                _, _, x_k, length = step
                cases += [Case(kind, v, phase=f, x=edge_x(x_k, length, f, base.robot)) for f in grid.push_phases]
            elif a.kind == "seeded" and v != nominal_value:
                cases += [Case(kind, v, seed=seed) for seed in grid.rough_seeds]
            else:
                cases.append(Case(kind, v))
    if step is None and any(AXES[k].kind == "phase_step" and len(axes[k]) > 1 for k in axes):
        note = (note + "; " if note else "") + (
            f"no floor steps: the unperturbed walk has {len(states)} support exchanges, and floor steps are placed "
            f"in step {push_step} (it needs {push_step + 2})")  # fmt: skip
    with make_evaluator(executor, runner, workers=workers) as evaluator:
        results = evaluator.map(cases) if cases else []
    paired = list(zip(cases, results))
    out = RobustnessResult(
        nominal=nominal, cases=paired, push_times=push_times, pushes={}, ranges={}, duration=duration, note=note,
        grid={"push": impulses if push_times else [], "phase": phases if push_times else [], "push_step": push_step,
              **axes, **({"rough_seeds": list(grid.rough_seeds)} if axes.get("rough") else {})},
    )  # fmt: skip
    if push_times:
        imp, ph, table = out.push_matrix()
        for row, phase in zip(table, ph):
            out.pushes[f"{phase:g}"] = {"forward": _largest_push(imp, row, 1.0), "backward": _largest_push(imp, row, -1.0)}
        out.pushes["overall"] = _at_every_phase(list(out.pushes.values()))
    for kind, nominal_value in nominals.items():
        values, ok = out.survived(kind)
        if values:
            out.ranges[kind] = _contiguous(values, ok, nominal_value)
    if mfpt is not None:
        from biped.experiments.metastability import mfpt as estimate_mfpt

        out.metastability = estimate_mfpt(gains, mfpt, sim=sim, executor=executor, workers=workers)
    return out


def write_robustness(result: RobustnessResult, out: Path, *, title: str = "") -> list[Path]:
    """Writes ``robustness.json`` and ``survival.png`` into the folder ``out``."""
    from biped.experiments.artifacts import write_json
    from biped.viz.cycle_plots import survival_map

    out = Path(out)
    write_json(out / RESULT_NAME, result.to_dict())
    impulses, phases, table = result.push_matrix()
    others = {}
    for kind in KINDS:
        values, ok = result.survived(kind)
        if values and AXES[kind].summary == "range":
            others[kind.replace("_", " ")] = (values, ok, UNITS[kind])
    figure = survival_map(impulses, phases, table, others, out / FIGURE_NAME, title=title)
    return [out / RESULT_NAME, figure]


def format_report(result: RobustnessResult, *, title: str = "") -> str:
    """A readable summary of :class:`RobustnessResult`."""

    def span(r, unit):
        return "none (the nominal walk does not survive)" if r is None else f"{r[0]:g} .. {r[1]:g} {unit}"

    lines = [title] if title else []
    n = result.nominal
    lines.append(
        f"  nominal walk        {'survives' if n['survived'] else 'does not survive'} {result.duration:g} s "
        f"({n['steps']} steps, {n['distance_m']:.2f} m)"
    )
    lines.append(f"  survived means      no fall within {result.duration:g} s and still stepping in its last quarter")
    if result.pushes:
        lines.append("  largest push survived (every smaller push of that direction too), N s:")
        for phase, p in result.pushes.items():
            label = "overall (any phase)" if phase == "overall" else f"phase {phase}"
            forward, backward = (("none tried" if v is None else f"{v:+g}") for v in (p["forward"], p["backward"]))
            lines.append(f"    {label:<20} forward {forward}   backward {backward}")
    for kind in KINDS:
        label = kind.replace("_", " ")
        if kind in result.ranges:
            values, ok = result.survived(kind)
            r = result.ranges[kind]
            islands = [v for v, o in zip(values, ok) if o and (r is None or not r[0] <= v <= r[1])]
            extra = f"; outside it also {', '.join(f'{v:g}' for v in islands)}" if islands else ""
            lines.append(f"  {label:<19} {span(r, UNITS[kind])}   ({sum(ok)} of {len(ok)} survive{extra})")
    if result.metastability is not None:
        lines.append(f"  {result.metastability}")
        if result.metastability.hazard is not None and result.metastability.estimate.falls:
            lines.append(f"    {result.metastability.hazard}")
        if result.metastability.note:
            lines.append(f"    note: {result.metastability.note}")
    if result.note:
        lines.append(f"  note: {result.note}")
    return "\n".join(lines)
