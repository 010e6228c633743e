"""``biped learn``: learn the 13 gains by maximising the fitness F_t.

The default is the paper's experiment (section V): start from ``p0``, weights
W = [3 2 1 1], the paper's Powell method over the variables in the paper's
order [kp1 ka1 ki1 kw1 kpo kw2 kp2 ki2 kp3 ki3 theta_sp3 theta_sp2 omega_sp2].

Scaling.  The gains differ by three orders of magnitude (theta_sp3 = 0.05 rad,
ka1 = 60 N m/rad), so the optimisers do not see them raw: each variable is
divided by its *unit*, ``scale * max(|start value|, floor)`` with ``scale =
0.25`` (one unit is 25 % of the start value) and ``floor`` 0.1 rad for the
setpoint angles, 1 rad/s for omega_sp2 and 1 (N m/rad, ...) for the gains,
so a zero start value still gets a usable unit.  The map is a pure scaling
(no offset), so the paper's line-search deviation ``dx = d * x1`` is the same
relative deviation (10 % at d = 0.1) in scaled and in raw units, while the
population methods' step sizes (CMA-ES sigma0, random search spread) mean
"about 25 % of each start value".

Everything evaluated is journaled (:mod:`biped.experiments.journal`); a run
resumes from its folder with the same result as an uninterrupted run.
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from biped.control.gains import NAMES, Gains, load_gains
from biped.errors import BipedError, check_positive
from biped.evaluate.episodes import EpisodeRunner, SpreadEvaluation
from biped.evaluate.objective import GaitObjective
from biped.evaluate.registry import make_evaluator
from biped.experiments.config import LearnConfig, to_toml
from biped.experiments.journal import Journal
from biped.experiments.runfolder import RunFolder
from biped.control.config import LEARNABLE, MODAL_LAWS, PUSH_OFF_STEP_FIELDS
from biped.criteria import FitnessConfig
from biped.optimize import loop, methods
from biped.optimize.result import Result
from biped.outputs import biped_version
from biped.sim.config import SimConfig
from biped.sim.gait import verdict

#: Smallest magnitude a variable's unit is computed from (see the module docstring).
UNIT_FLOOR = {name: (0.1 if name.startswith("theta") else 1.0) for name in NAMES} | LEARNABLE

def _floats(value: Any) -> np.ndarray | None:
    """``value`` as a float array, or None where NumPy makes none (a text, a table, an integer beyond the float range)."""
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        return None


@dataclasses.dataclass(frozen=True)
class Scaling:
    """The map between the learned variables and the optimiser's scaled coordinates: ``x = z * unit``."""

    unit: np.ndarray  # shape (n,): the 13 gains in Table II order, then the learned controller constants

    def __post_init__(self):
        """The unit as a float vector of positive finite numbers, or one BipedError line (it was taken as given:
        None, a text, NaN, 0 or -1 made every step of the optimiser nonsense, research/hostile api3, s14)."""
        unit = _floats(self.unit)
        if unit is None or unit.ndim != 1 or not unit.size or not np.all(np.isfinite(unit)) or np.any(unit <= 0):
            raise BipedError(f"a Scaling's unit must be one vector of positive finite numbers, one per learned variable "
                             f"(Scaling.around(start, scale) makes it), got {self.unit!r:.60}")  # fmt: skip
        object.__setattr__(self, "unit", unit)

    @classmethod
    def around(cls, start: Gains | np.ndarray, scale: float, names: Sequence[str] = NAMES) -> "Scaling":
        """The scaling whose unit is ``scale * max(|start|, floor)`` per variable (see the module docstring).

        Args:
          start: the start gains, or the start vector (13 gains in Table II order, then
            the learned controller constants named in ``names``).
          scale: the fraction of each start value one unit is (0.25 by default).
          names: the variables' names, for their floors (:data:`UNIT_FLOOR`).
        """
        scale = check_positive(scale, "the scaling's scale")  # a NaN scale made every unit NaN, silently
        if isinstance(names, (str, bytes)) or not isinstance(names, (Sequence, np.ndarray)) or not all(
                isinstance(n, str) and n in UNIT_FLOOR for n in names):
            raise BipedError(f"Scaling.around's names must be a sequence of the learned variables' names (biped.NAMES, then "
                             f"learnable controller constants), got {' '.join(repr(names).split())!s:.60}")
        try:
            x = start.to_vector() if isinstance(start, Gains) else np.asarray(start, dtype=float)
        except (TypeError, ValueError):
            raise BipedError(f"Scaling.around needs biped.Gains or a vector of numbers as its start, got {start!r:.40}") from None
        if x.shape != (len(names),) or not np.all(np.isfinite(x)):
            raise BipedError(f"Scaling.around's start must be {len(names)} finite numbers ({', '.join(names)}), got {x.tolist()!r:.80}")
        floor = np.array([UNIT_FLOOR[n] for n in names])
        with np.errstate(over="ignore"):
            unit = scale * np.maximum(np.abs(x), floor)
        if not np.all(np.isfinite(unit)):
            raise BipedError(f"the scaling's units overflow the float range (scale {scale:g} times a start value up to "
                             f"{np.abs(x).max():g}); give a smaller scale")
        return cls(unit)

    def to_scaled(self, x: np.ndarray) -> np.ndarray:
        """Raw variables (Table II units), shape (n,), to the optimiser's dimensionless ``z = x / unit``."""
        return self._vector(x, "x") / self.unit

    def to_gains_vector(self, z: np.ndarray) -> np.ndarray:
        """The optimiser's ``z``, shape (n,), back to raw variables ``x = z * unit`` (Table II units).

        Raises:
          BipedError: for a ``z`` whose variables overflow the float range (an option's step of 1e308 units),
            which was a NumPy overflow warning, then "gain kp1 must be finite, got inf".
        """
        z = self._vector(z, "z")
        with np.errstate(over="ignore", invalid="ignore"):
            x = z * self.unit
        if not np.all(np.isfinite(x)):
            i = int(np.flatnonzero(~np.isfinite(x))[0])
            name = NAMES[i] if i < len(NAMES) else f"learned variable {i + 1}"
            raise BipedError(f"the optimiser stepped to {name} = {x[i]:g} ({z[i]:g} units of {self.unit[i]:g}), beyond the "
                             "float range; give [learn] options with smaller steps (min_step, initial_step, sigma0, spread)")
        return x

    def _vector(self, value: Any, name: str) -> np.ndarray:
        """``value`` as a float vector of the unit's shape, or a BipedError naming ``name`` (a scalar, a string or a
        400-digit integer was a NumPy IndexError, ValueError or OverflowError, or a scalar broadcast over every unit)."""
        vector = _floats(value)
        if vector is None or vector.shape != self.unit.shape:
            raise BipedError(f"the scaling's {name} must be {self.unit.size} numbers (shape {self.unit.shape}), got "
                             f"{type(value).__name__} {' '.join(repr(value).split())!s:.40}")
        return vector


@dataclasses.dataclass
class LearnResult:
    """What a learning run found."""

    start: Gains
    best: Gains
    best_record: dict[str, Any]
    start_record: dict[str, Any]
    nfev: int  # distinct evaluations in the run (journaled ones included)
    simulated: int  # of which this process simulated (the rest came from the journal)
    message: str
    success: bool
    wall_s: float
    out: Path | None
    optimizer: Result | None = None  # the optimiser's own result (history, trace)
    best_controller: dict[str, float] = dataclasses.field(default_factory=dict)  # the learned controller constants


ProgressFn = loop.Callback
"""Called after every batch with the run so far (a :class:`~biped.optimize.result.Result`
whose ``record`` is the best evaluation's); returning True stops the run."""


def check_learning_arguments(*, config: Any, sim: Any, fitness_config: Any, start: Any, journal: Any = None,
                             callables: Mapping[str, Any] = {}, flags: Mapping[str, Any] = {}) -> None:
    """The arguments of :func:`run_learning` and :func:`learn_in_folder` of the right kinds, or one BipedError naming
    the first that is not (a string ``journal`` or ``start`` was an AttributeError half-way into the run, a string
    ``render`` or ``on_start`` was taken: a truthy flag, a callback that raised only when a start was searched)."""
    for name, value, kind in (("config", config, LearnConfig), ("sim", sim, SimConfig), ("fitness_config", fitness_config, FitnessConfig),
                              ("start", start, Gains)):  # fmt: skip
        if (value is not None or name == "config") and not isinstance(value, kind):  # was an AttributeError
            hint = " (a name or file: load_gains(...), or LearnConfig(start=...))" if name == "start" else ""
            raise BipedError(f"the learning's {name} must be a biped {kind.__name__}{hint}, got {type(value).__name__} {value!r:.40}")
    if journal is not None and not all(callable(getattr(journal, m, None)) for m in ("lookup", "add")):
        raise BipedError(f"the learning's journal must be a biped Journal (a Store: lookup and add; or None: in memory), got {type(journal).__name__} "
                         f"{journal!r:.40}")
    for name, value in callables.items():
        if value is not None and not callable(value):
            raise BipedError(f"the learning's {name} must be a function or None, got {type(value).__name__} {value!r:.40}")
    for name, value in flags.items():
        if not isinstance(value, (bool, np.bool_)):
            raise BipedError(f"the learning's {name} must be True or False, got {type(value).__name__} {value!r:.40}")


def run_learning(
    config: LearnConfig,
    *,
    sim: SimConfig | None = None,
    fitness_config: FitnessConfig | None = None,
    journal: Journal | None = None,
    start: Gains | None = None,
    progress: ProgressFn | None = None,
    objective: Callable[[np.ndarray], dict[str, Any]] | None = None,
    evaluate_ahead: bool = True,
) -> LearnResult:
    """Runs one learning, journaling every evaluation.

    Args:
      config: the ``[learn]`` settings.
      sim: what each evaluation simulates (default ``SimConfig()``).
      fitness_config: fitness normalisers.
      journal: where evaluations are journaled and looked up (resume); None
        keeps them in memory only.
      start: the start gains (default: ``load_gains(config.start)``).
      progress: see :data:`ProgressFn`.
      objective: the evaluation function (default :class:`GaitObjective`).
      evaluate_ahead: let idle workers evaluate the points the optimiser may
        ask for next (:mod:`biped.optimize.loop`); the result is the same
        either way, only the wall time differs.

    Returns:
      A :class:`LearnResult`.
    """
    check_learning_arguments(config=config, sim=sim, fitness_config=fitness_config, start=start, journal=journal,
                             callables=dict(progress=progress, objective=objective), flags=dict(evaluate_ahead=evaluate_ahead))
    sim = sim or SimConfig()
    check_variables_act(config, sim)
    fitness_config = fitness_config or FitnessConfig()
    if start is None and config.start == "auto":
        from biped.experiments.autostart import find_start  # autostart builds on this module

        start, _ = find_start(seed=config.seed, sim=sim, fitness_config=fitness_config, weights=config.weights,
                              executor=config.executor, workers=config.workers, address=config.address)  # fmt: skip
    start = start or load_gains(config.start)
    if objective is None:
        objective = GaitObjective(sim=sim, fitness=fitness_config, weights=config.weights, variables=config.variables)
    start_vector = np.concatenate([start.to_vector(), [getattr(sim.controller, v) for v in config.variables]])
    scaling = Scaling.around(start_vector, config.scale, config.names)
    x0 = scaling.to_scaled(start_vector)
    optimizer = methods.make_optimizer(
        config.optimizer, x0, max_evals=config.max_evals, seed=config.seed, options=config.optimizer_options()
    )
    store = journal if journal is not None else loop.MemoryStore()
    t0 = time.perf_counter()
    spread = isinstance(objective, GaitObjective) and len(objective.plan()) > 1  # a candidate is many episodes
    fn = EpisodeRunner(objective) if spread else objective
    with make_evaluator(config.executor, fn, workers=config.workers, address=config.address) as evaluator:
        result = loop.run(
            optimizer,
            SpreadEvaluation(evaluator, objective).map if spread else evaluator.map,
            max_evals=config.max_evals,
            to_item=scaling.to_gains_vector,
            value=negative_fitness,
            store=store,
            callback=progress,
            workers=evaluator.workers if evaluate_ahead else 1,
            submit=None if spread else evaluator.submit,
        )
    # the start as the optimiser evaluated it (x0 / unit * unit may differ from x0 by an ulp)
    start_record = store.lookup(scaling.to_gains_vector(x0))
    best = scaling.to_gains_vector(result.x)
    return LearnResult(
        start=start,
        best=Gains.from_vector(best[: len(NAMES)]),
        best_record=result.record,
        start_record=start_record,
        nfev=result.nfev,
        simulated=result.evaluated,
        message=result.message,
        success=result.success,
        wall_s=time.perf_counter() - t0,
        out=None,
        optimizer=result,
        best_controller=dict(zip(config.variables, best[len(NAMES):].tolist())),
    )


def negative_fitness(record: Mapping[str, Any]) -> float:
    """The value the optimisers minimise: ``-F_t`` of an evaluation record."""
    return -record["fitness"]["F_t"]


# --- a run folder -----------------------------------------------------------------


def resolved_tables(config: LearnConfig, sim: SimConfig, fitness_config: FitnessConfig) -> dict[str, dict[str, Any]]:
    """Every setting of a run, as TOML tables (what ``config.toml`` holds)."""
    tables = sim.to_dict()
    tables["fitness"] = fitness_config.to_dict()
    learn = config.result_dict()
    learn.update(executor=config.executor, workers=config.workers, address=config.address)
    tables["learn"] = learn
    return tables


def run_identity(config: LearnConfig, sim: SimConfig, fitness_config: FitnessConfig, start: Gains | None = None) -> dict[str, Any]:
    """Every input that decides a run's result (not where or how fast it runs): its journal's identity.

    The settings, the start gains' values (an edited start file is another
    run; an automatic start follows from the settings and has its own
    journal) and the biped version.
    """
    tables = resolved_tables(config, sim, fitness_config)
    if config.start == "auto":
        start_values: Any = "auto"
    else:
        start_values = (start or load_gains(config.start)).to_dict()
    return {k: v for k, v in tables.items() if k != "learn"} | {
        "learn": config.result_dict(),
        "start_gains": start_values,
        "biped_version": biped_version(),
    }


#: The mode field whose "off" leaves each learnable controller constant unread (torso_damping has none: 0 is its off).
LEARNABLE_LAW: dict[str, str] = {
    "balance_cd": "balance_feedback", "balance_cv": "balance_feedback",
    **{name: fields[0] for _, fields in MODAL_LAWS for name in fields[1:] if name in LEARNABLE},
    **{name: PUSH_OFF_STEP_FIELDS[0] for name in PUSH_OFF_STEP_FIELDS[1:] if name in LEARNABLE},
}
assert set(LEARNABLE) - set(LEARNABLE_LAW) == {"torso_damping"}


def check_variables_act(config: LearnConfig, sim: SimConfig | None = None) -> None:
    """Refuses a learned controller constant (``[learn] variables``) whose law is off in ``sim``'s controller: the
    optimiser would spend its budget on a number no walk reads, and the run report it as learned.

    Raises:
      BipedError: naming the constant, its law's mode field and the fix.
    """
    controller = (sim or SimConfig()).controller
    for name in config.variables:
        mode = LEARNABLE_LAW.get(name)
        if mode is not None and getattr(controller, mode) == "off":
            raise BipedError(f"learn.variables names {name}, but controller.{mode} is 'off', so no walk reads it; turn "
                             f"its law on ([controller] {mode} = ...) or leave {name} out of learn.variables")


def check_optimizer_settings(config: LearnConfig, start: Gains | None, sim: SimConfig | None = None) -> None:
    """Builds the run's optimiser once and drops it, so a bad option fails before anything is written.

    Its start vector is the run's: the 13 gains, then the learned controller constants (``config.variables``,
    their values from ``sim``), so an option sized by the vector (Powell's ``order``) is checked at the run's
    size.  With no ``start`` (an automatic one, searched later) every scaled coordinate is 1.

    Raises:
      BipedError: naming the option the optimiser refused.
    """
    if start is None:
        x0 = np.ones(len(config.names))
    else:
        controller = (sim or SimConfig()).controller
        vector = np.concatenate([start.to_vector(), [getattr(controller, v) for v in config.variables]])
        x0 = Scaling.around(vector, config.scale, config.names).to_scaled(vector)
    optimizer = methods.make_optimizer(config.optimizer, x0, max_evals=config.max_evals, seed=config.seed,
                                       options=config.optimizer_options())  # fmt: skip
    optimizer.close()


def learn_in_folder(
    out: Path,
    config: LearnConfig,
    *,
    sim: SimConfig | None = None,
    fitness_config: FitnessConfig | None = None,
    resume: bool = False,
    progress: ProgressFn | None = None,
    render: bool = True,
    start: Gains | None = None,
    on_start: Callable[[Any], None] | None = None,
) -> LearnResult:
    """Runs (or resumes) a learning in ``out`` and writes its results there.

    Files written: ``config.toml`` (every setting), ``journal.sqlite`` (every
    evaluation), ``best.json`` (``gains``, ``fitness``, ``summary`` and more),
    ``learning_curve.png``, and with ``render``: ``before_filmstrip.png``,
    ``after_filmstrip.png``, ``before_after.png`` (the paper's Fig. 6),
    ``before.gif``, ``after.gif`` and ``after_trajectory.npz``.

    With ``start = "auto"`` in ``config`` and no ``start`` given, the start is
    searched first (journaled in the folder, so a resume replays it) and
    ``on_start(report)`` is called with the search's
    :class:`~biped.experiments.autostart.StartReport`.

    Raises:
      BipedError: if ``out`` already holds a run and ``resume`` is False, or
        holds a different run's journal, or another process uses it; or a
        setting is bad (checked before anything is written).
    """
    check_learning_arguments(config=config, sim=sim, fitness_config=fitness_config, start=start,
                             callables=dict(progress=progress, on_start=on_start), flags=dict(resume=resume, render=render))
    sim = sim or SimConfig()
    fitness_config = fitness_config or FitnessConfig()
    from biped.inputs import check_path

    folder = RunFolder(check_path(out, "the learning's folder"))
    # Everything is checked before anything is written: the folder, the start, the optimiser's options.
    folder.check_start(resume=resume)
    if start is None and config.start != "auto":
        start = load_gains(config.start)
    check_optimizer_settings(config, start, sim)
    check_variables_act(config, sim)
    toml = to_toml(resolved_tables(config, sim, fitness_config),
                   header="The resolved settings of this run (biped learn --config this file reproduces it).")  # fmt: skip
    with folder.lock():
        if start is None:
            # a start searched with the run's seed, journaled in the folder, so a resume replays it
            from biped.experiments.autostart import auto_start_in_folder

            start, report = auto_start_in_folder(folder.path, config, sim=sim, fitness_config=fitness_config, resume=resume)
            if on_start is not None:
                on_start(report)
        with folder.open(run_identity(config, sim, fitness_config, start), toml, resume=resume, names=config.names) as journal:
            result = run_learning(config, sim=sim, fitness_config=fitness_config, journal=journal, start=start,
                                  progress=progress)  # fmt: skip
            rows = list(journal.rows())
        result.out = folder.path
        try:
            _write_results(folder, result, rows, config, sim, render=render, fitness_config=fitness_config)
        except OSError as exc:
            raise BipedError(
                f"cannot write the results into {folder.path} ({exc.strerror or exc}: {exc.filename or ''}); every "
                f"evaluation is in its journal: make room and run biped learn --resume {folder.path}"
            ) from None
    return result


def settings_tables(sim: SimConfig, controller: Mapping[str, float] | None = None) -> dict[str, dict[str, Any]]:
    """The robot, controller and initial-condition settings of ``sim`` that differ from the defaults, and
    ``controller`` (learned constants) over them: what a gain set carries so that ``biped walk --gains`` walks
    it on the robot it was learned on (tables without a difference are left out)."""
    from biped.control.config import ControllerConfig
    from biped.robot.spec import RobotSpec
    from biped.sim.initial import InitialCondition

    out: dict[str, dict[str, Any]] = {}
    for name, value, default in (("robot", sim.robot, RobotSpec()), ("controller", sim.controller, ControllerConfig()),
                                 ("initial", sim.initial, InitialCondition())):  # fmt: skip
        changed = {f.name: getattr(value, f.name) for f in dataclasses.fields(value)
                   if getattr(value, f.name) != getattr(default, f.name)}  # fmt: skip
        if name == "controller":
            changed.update(controller or {})
        changed = {k: list(v) if isinstance(v, tuple) else v for k, v in changed.items()}
        if changed:
            out[name] = changed
    return out


RUN_NAME = "run.json"  # the last session's context: date, version, wall time, evaluations simulated and replayed


def run_context(result: LearnResult, rows: list) -> dict[str, Any]:
    """When, with which biped and at what cost a run was learned (``run.json``, the report's context; kept
    out of ``best.json``, which is the same whether a run was resumed or on which executor it ran).

    ``wall_s`` and the simulated/replayed counts are this session's (a resume
    replays the journal's evaluations instead of simulating them again);
    ``simulated_s`` is the robot time of every journaled evaluation's episodes,
    each until it ended (a fall ends one early).
    """
    from datetime import datetime, timezone

    simulated_s = 0.0
    for row in rows:
        summary = row["summary"]
        episodes = summary.get("episodes")
        if isinstance(episodes, list) and episodes:
            simulated_s += sum(float(e.get("balance_time_s", 0.0)) for e in episodes)
        else:
            simulated_s += float(summary["balance_time_s"])
    return {
        "finished_utc": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "biped_version": biped_version(),
        "wall_s": round(result.wall_s, 3),
        "evaluations_simulated": result.simulated,
        "evaluations_replayed": result.nfev - result.simulated,
        "simulated_s": round(simulated_s, 3),
    }


def _write_results(folder: RunFolder, result: LearnResult, rows: list, config: LearnConfig, sim: SimConfig, *, render: bool,
                   fitness_config: FitnessConfig | None = None) -> None:  # fmt: skip
    """best.json, the learning curve and, with ``render``, Fig. 6's filmstrips and animations."""
    folder.write_best({
        "gains": result.best.to_dict(),
        **settings_tables(sim, result.best_controller),
        "fitness": result.best_record["fitness"],
        "summary": result.best_record["summary"],
        "verdict": verdict(result.best_record["summary"]),
        "start": {
            "gains": result.start.to_dict(),
            "fitness": result.start_record["fitness"],
            "summary": result.start_record["summary"],
            "verdict": verdict(result.start_record["summary"]),
        },
        "evaluations": result.nfev,
        "optimizer": config.optimizer,
        "optimizer_message": result.message,
        "weights": list(config.weights),
    })  # fmt: skip
    from biped.experiments.artifacts import write_json

    write_json(folder.path / RUN_NAME, run_context(result, rows))
    from biped.criteria import weighted
    from biped.viz.plots import learning_curve

    weights = weighted(config.weights, fitness_config or FitnessConfig())
    learning_curve(rows, folder.path / "learning_curve.png", weights=weights,
                   title=f"biped learn: {config.optimizer} from {config.start}; weights "
                         + ", ".join(f"{name} {w:g}" for name, w in weights.items()))  # fmt: skip
    if render:
        write_before_after(result.start, result.best, folder.path, sim=sim, after_controller=result.best_controller)


def write_before_after(
    before: Gains, after: Gains, out: Path, *, sim: SimConfig, after_controller: Mapping[str, float] | None = None
) -> None:
    """Fig. 6 for a run: filmstrips and animations of the start and the best gains.

    ``sim`` is the run's, whose controller holds the start's values of any learned
    controller constants; ``after_controller`` holds the best's (``LearnResult.best_controller``).
    """
    from biped.sim.simulate import simulate
    from biped.viz.animation import animate
    from biped.viz.filmstrip import before_after_filmstrip, filmstrip

    kwargs = sim.simulate_kwargs()
    traj_before = simulate(before, **kwargs)
    traj_after = simulate(after, **{**kwargs, "controller": dataclasses.replace(sim.controller, **(after_controller or {}))})
    traj_after.save(out / "after_trajectory.npz")
    filmstrip(traj_before, out / "before_filmstrip.png", spec=sim.robot)
    filmstrip(traj_after, out / "after_filmstrip.png", spec=sim.robot)
    before_after_filmstrip(traj_before, traj_after, out / "before_after.png", spec=sim.robot)
    animate(traj_before, out / "before.gif", spec=sim.robot)
    animate(traj_after, out / "after.gif", spec=sim.robot)
