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
from biped.sim.config import SimConfig, scaled_masses
from biped.task import GaitTask
from biped.sim.limits import check_push_impulse

_MAGNITUDES = (0.5, 1.0, 1.5, 2.0, 3.0, 3.5, 4.0, 5.0, 6.0, 8.0, 10.0, 12.0, 15.0, 20.0)  # finer where gaits give way
PUSH_IMPULSES = tuple(sorted(-m for m in _MAGNITUDES)) + _MAGNITUDES  # N s, + forward
PUSH_PHASES = tuple(k / 8 for k in range(8))  # fractions of the step period after the exchange
PUSH_STEP = 5  # the push phase is measured from this support exchange (0-based)
_SLOPE_MAGNITUDES = (0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 15.0, 20.0)
SLOPES = tuple(sorted(-m for m in _SLOPE_MAGNITUDES)) + (0.0,) + _SLOPE_MAGNITUDES  # degrees, + uphill
START_SPEEDS = (0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.75, 0.8, 0.9, 1.0, 1.1, 1.2, 1.4)  # m/s
MASS_CHANGES = (-50.0, -40.0, -30.0, -20.0, -10.0, -5.0, 0.0, 5.0) + tuple(float(v) for v in range(10, 101, 10))  # percent
FRICTIONS = (0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.5, 0.6, 0.8, 1.0, 1.2, 1.5, 2.0)  # sliding coefficient
DURATION = 20.0  # s
KINDS = ("push", "slope", "start_speed", "mass_all", "mass_torso", "friction")
UNITS = {"push": "N s", "slope": "degrees", "start_speed": "m/s", "mass_all": "%", "mass_torso": "%", "friction": "-"}


@dataclasses.dataclass(frozen=True)
class Grid:
    """The cases of a robustness test (see the module docstring; units in :data:`UNITS`).

    Every axis is a list of values; an empty one is not run.  Checked on
    construction: finite values, phases in [0, 1), slopes within +-30
    degrees, speeds and frictions > 0, mass changes > -100 %.
    """

    impulses: tuple[float, ...] = PUSH_IMPULSES
    phases: tuple[float, ...] = PUSH_PHASES
    push_step: int = PUSH_STEP
    slopes: tuple[float, ...] = SLOPES
    start_speeds: tuple[float, ...] = START_SPEEDS
    mass_changes: tuple[float, ...] = MASS_CHANGES
    frictions: tuple[float, ...] = FRICTIONS

    def __post_init__(self):
        for name in ("impulses", "phases", "slopes", "start_speeds", "mass_changes", "frictions"):
            value = getattr(self, name)
            if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple)):
                raise BipedError(f"the robustness grid's {name} must be a list of numbers, got {value!r}")
            object.__setattr__(self, name, tuple(sorted({check_finite_number(v, f"grid {name} value") for v in value})))
        if isinstance(self.push_step, bool) or not isinstance(self.push_step, int) or self.push_step < 0:
            raise BipedError(f"push_step must be an integer >= 0, got {self.push_step!r}")
        if any(not 0 <= p < 1 for p in self.phases):
            raise BipedError(f"push phases must be in [0, 1), got {list(self.phases)}")
        for impulse in self.impulses:
            check_push_impulse(impulse, "push impulse")
        if any(abs(v) >= 30 for v in self.slopes):
            raise BipedError(f"slopes must be within +-30 degrees, got {list(self.slopes)}")
        if any(v <= 0 for v in self.start_speeds):
            raise BipedError(f"start speeds must be > 0 m/s, got {list(self.start_speeds)}")
        if any(v <= -100 for v in self.mass_changes):
            raise BipedError(f"mass changes must be > -100 %, got {list(self.mass_changes)}")
        if any(v <= 0 for v in self.frictions):
            raise BipedError(f"frictions must be > 0, got {list(self.frictions)}")
RESULT_NAME = "robustness.json"
FIGURE_NAME = "survival.png"


@dataclasses.dataclass(frozen=True)
class Case:
    """One perturbed walk: ``kind`` (one of KINDS) at ``value`` (its unit in UNITS).

    ``phase`` and ``time`` (s, on the episode's clock) only for pushes.
    """

    kind: str
    value: float
    phase: float | None = None
    time: float | None = None

    @property
    def label(self) -> str:
        if self.kind == "push":
            return f"push {self.value:+g} N s at phase {self.phase:g}"
        return f"{self.kind} {self.value:g} {UNITS[self.kind]}"


@dataclasses.dataclass(frozen=True)
class CaseRunner:
    """Simulates one :class:`Case` (a picklable callable for the evaluators)."""

    gains: Gains
    sim: SimConfig
    duration: float

    def spec(self, case: Case):
        spec = self.sim.robot
        if case.kind == "mass_all":
            return scaled_masses(spec, 1 + case.value / 100)
        if case.kind == "mass_torso":
            factor = 1 + case.value / 100
            return dataclasses.replace(spec, torso_mass=spec.torso_mass * factor, torso_inertia=spec.torso_inertia * factor)
        if case.kind == "friction":
            return dataclasses.replace(spec, friction=case.value)
        return spec

    def __call__(self, case: Case) -> dict[str, Any]:
        from biped.sim.simulate import simulate

        initial = dataclasses.replace(self.sim.initial, speed=case.value) if case.kind == "start_speed" else self.sim.initial
        traj = simulate(
            self.gains, duration=self.duration, spec=self.spec(case), controller=self.sim.controller, initial=initial,
            record="fitness", slope_deg=case.value if case.kind == "slope" else self.sim.episode.slope_deg,
            push=(case.time, case.value) if case.kind == "push" and case.value != 0 else None,
        )  # fmt: skip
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
      pushes: per phase ("0.25") and "overall": {"forward": N s, "backward": N s (negative)}.
      ranges: kind -> [low, high], the contiguous range around nominal that survives (None: not even nominal).
      note: one line on anything not run.
      duration: s.
    """

    nominal: dict[str, Any]
    cases: list[tuple[Case, dict[str, Any]]]
    push_times: dict[str, float]
    pushes: dict[str, dict[str, float | None]]
    ranges: dict[str, list[float] | None]
    grid: dict[str, list[float]]
    duration: float
    note: str = ""

    def survived(self, kind: str) -> tuple[list[float], list[bool]]:
        """The grid values of ``kind`` and whether each survived (pushes: any phase, first)."""
        pairs = [(c.value, r["survived"]) for c, r in self.cases if c.kind == kind]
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
            "cases": [{"kind": c.kind, "value": c.value, "phase": c.phase, "time_s": c.time, **r} for c, r in self.cases],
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


def _largest_push(impulses: Sequence[float], ok: Sequence[bool], sign: float) -> float:
    """The largest impulse of ``sign`` such that every push of that sign up to it survived (0 if none)."""
    pairs = sorted(((abs(i), s) for i, s in zip(impulses, ok) if i * sign > 0), key=lambda p: p[0])
    best = 0.0
    for magnitude, ok_here in pairs:
        if not ok_here:
            break
        best = magnitude
    return float(sign * best) + 0.0  # no -0.0


def robustness(
    gains: Gains | str,
    *,
    duration: float = DURATION,
    sim: SimConfig | None = None,
    grid: Grid | None = None,
    executor: str = "process",
    workers: int | None = None,
) -> RobustnessResult:
    """Simulates the grid of perturbed walks and summarises what survives (see the module doc).

    Args:
      gains: the gains, or a name or file for :func:`load_gains`.
      duration: s, every walk's length (> 0).
      sim: robot, controller, initial condition and slope of the nominal walk.
      grid: the cases (default :class:`Grid`, the held-out grid).
      executor, workers: how the cases run (:func:`biped.evaluate.make_evaluator`).

    Returns:
      :class:`RobustnessResult`.

    Raises:
      BipedError: for bad arguments.
    """
    from biped.evaluate import make_evaluator
    from biped.sim.simulate import simulate

    gains = load_gains(gains)
    sim = sim or SimConfig()
    grid = grid or Grid()
    duration = check_finite_number(duration, "duration")
    if duration <= 0:
        raise BipedError(f"duration must be > 0 s, got {duration}")
    nominals = {"slope": sim.episode.slope_deg, "start_speed": sim.initial.speed, "mass_all": 0.0, "mass_torso": 0.0,
                "friction": sim.robot.friction}  # fmt: skip
    axes = {
        "slope": _values(grid.slopes, "slope", include=nominals["slope"]) if grid.slopes else [],
        "start_speed": _values(grid.start_speeds, "start speed", include=nominals["start_speed"]) if grid.start_speeds else [],
        "mass_all": _values(grid.mass_changes, "mass change", include=0.0) if grid.mass_changes else [],
        "friction": _values(grid.frictions, "friction", include=nominals["friction"]) if grid.frictions else [],
    }
    axes["mass_torso"] = axes["mass_all"]
    impulses, phases, push_step = list(grid.impulses), list(grid.phases), grid.push_step

    runner = CaseRunner(gains, sim, duration)
    nominal_traj = simulate(
        gains, duration=duration, spec=sim.robot, controller=sim.controller, initial=sim.initial,
        slope_deg=sim.episode.slope_deg, record="fitness",
    )  # fmt: skip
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
    cases += [Case(kind, v) for kind in ("slope", "start_speed", "mass_all", "mass_torso", "friction") for v in axes[kind]]
    with make_evaluator(executor, runner, workers=workers) as evaluator:
        results = evaluator.map(cases) if cases else []
    paired = list(zip(cases, results))
    out = RobustnessResult(
        nominal=nominal, cases=paired, push_times=push_times, pushes={}, ranges={}, duration=duration, note=note,
        grid={"push": impulses if push_times else [], "phase": phases if push_times else [], "push_step": push_step,
              **axes},
    )  # fmt: skip
    if push_times:
        imp, ph, table = out.push_matrix()
        for row, phase in zip(table, ph):
            out.pushes[f"{phase:g}"] = {"forward": _largest_push(imp, row, 1.0), "backward": _largest_push(imp, row, -1.0)}
        out.pushes["overall"] = {
            "forward": min(p["forward"] for p in out.pushes.values()),
            "backward": max(p["backward"] for p in out.pushes.values()),
        }
    for kind, nominal_value in nominals.items():
        values, ok = out.survived(kind)
        if values:
            out.ranges[kind] = _contiguous(values, ok, nominal_value)
    return out


def write_robustness(result: RobustnessResult, out: Path, *, title: str = "") -> list[Path]:
    """Writes ``robustness.json`` and ``survival.png`` into the folder ``out``."""
    from biped.experiments.artifacts import write_json
    from biped.viz.cycle_plots import survival_map

    out = Path(out)
    write_json(out / RESULT_NAME, result.to_dict())
    impulses, phases, table = result.push_matrix()
    others = {}
    for kind, name in (("slope", "slope"), ("start_speed", "start speed"), ("mass_all", "mass of every link"),
                       ("mass_torso", "torso mass"), ("friction", "friction")):  # fmt: skip
        values, ok = result.survived(kind)
        if values:
            others[name] = (values, ok, UNITS[kind])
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
            lines.append(f"    {label:<20} forward {p['forward']:+g}   backward {p['backward']:+g}")
    for kind, label in (("slope", "slope"), ("start_speed", "start speed"), ("mass_all", "mass, every link"),
                        ("mass_torso", "mass, torso"), ("friction", "friction")):  # fmt: skip
        if kind in result.ranges:
            values, ok = result.survived(kind)
            r = result.ranges[kind]
            islands = [v for v, o in zip(values, ok) if o and (r is None or not r[0] <= v <= r[1])]
            extra = f"; outside it also {', '.join(f'{v:g}' for v in islands)}" if islands else ""
            lines.append(f"  {label:<19} {span(r, UNITS[kind])}   ({sum(ok)} of {len(ok)} survive{extra})")
    if result.note:
        lines.append(f"  note: {result.note}")
    return "\n".join(lines)
