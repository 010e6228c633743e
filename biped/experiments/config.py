"""Experiment configuration: one TOML file, one table per layer.

A config file may hold these tables (every key optional; unknown keys are
errors, never ignored)::

    [robot]        # biped.robot.spec.RobotSpec fields, plus inertia = "table"|"geometric"
    [controller]   # biped.control.config.ControllerConfig fields
    [initial]      # biped.sim.initial.InitialCondition fields
    [fitness]      # biped.criteria.FitnessConfig fields
    [episode]      # duration, slope_deg, push = [time, impulse]
    [learn]        # LearnConfig: how to learn (start, weights, optimizer, budget ...)
    [metastability]  # biped.experiments.metastability.MFPTConfig: biped robustness's MFPT on rough ground
    [sampling]     # biped.experiments.sampling.SamplingConfig: biped robustness's random-scenario referee

:meth:`ExperimentConfig.load` parses and validates it; each table becomes the
matching frozen dataclass, so a typo fails at once with a one-line message.
Command-line flags go over a config's values through
:meth:`ExperimentConfig.learn_config` (a flag that is not given leaves the
config's value).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any, Mapping

from biped.control.config import LEARNABLE
from biped.control.gains import NAMES, PAPER_ORDER
from biped.criteria import PAPER_WEIGHTS, FitnessConfig, check_weights
from biped.errors import BipedError, check_finite_number, check_texts, dataclass_from_mapping
from biped.settings import setting
from biped.evaluate.base import check_local_workers
from biped.evaluate.registry import EVALUATOR_KINDS
from biped.experiments.metastability import MFPTConfig
from biped.experiments.sampling import SamplingConfig
from biped.optimize import methods
from biped.control.gains import settings_under
from biped.sim.config import SimConfig, blame_gain_settings


def read_toml(path: str | Path) -> dict[str, Any]:
    """Reads a TOML config file: a regular UTF-8 file of at most ``MAX_CONFIG_BYTES``.

    Raises:
      BipedError: for a missing, special (a FIFO, a device), oversized, binary or malformed file.
    """
    from biped.inputs import MAX_CONFIG_BYTES, parse_toml, read_text

    return parse_toml(read_text(path, what="config file", max_bytes=MAX_CONFIG_BYTES), source=f"config file {path}")


def _table(data: Mapping[str, Any], name: str, source: str) -> dict[str, Any]:
    table = data.get(name, {})
    if not isinstance(table, Mapping):
        raise BipedError(f"[{name}] in {source} must be a table of key = value lines")
    return dict(table)


def _build(cls, mapping: Mapping[str, Any], table: str, source: str):
    """Builds dataclass ``cls`` from the ``[table]`` of a config, naming unknown keys and bad types."""
    where = f"[{table}] of {source}"
    if hasattr(cls, "from_mapping"):
        try:
            return cls.from_mapping(mapping, source=where)
        except TypeError as exc:
            raise BipedError(f"bad value in {where}: {exc}") from None
    return dataclass_from_mapping(cls, mapping, what="key", source=where)


SIM_TABLES = ("robot", "controller", "initial", "episode", "perturbations", "terrain")


def sim_config_from_mapping(data: Mapping[str, Any], *, source: str = "config") -> SimConfig:
    """Builds a SimConfig from the ``[robot] [controller] [initial] [episode] [perturbations] [terrain]`` tables."""
    return SimConfig.from_mapping(data, source=source)


def fitness_config_from_mapping(data: Mapping[str, Any], *, source: str = "config") -> FitnessConfig:
    return _build(FitnessConfig, _table(data, "fitness", source), "fitness", source)


def check_tables(data: Mapping[str, Any], allowed: tuple[str, ...], source: str) -> None:
    """Raises BipedError for a top-level key that is not one of ``allowed`` tables."""
    unknown = sorted(set(data) - set(allowed))
    if unknown:
        raise BipedError(f"unknown table [{unknown[0]}] in {source}; allowed tables: {', '.join(allowed)}")


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{k} = {_toml_value(v)}" for k, v in value.items() if v is not None) + "}"
    raise TypeError(f"cannot write {value!r} to TOML")


def to_toml(tables: Mapping[str, Mapping[str, Any]], *, header: str = "") -> str:
    """Writes tables of scalars, lists and inline tables as TOML (None values are left out)."""
    lines = [f"# {line}" for line in header.splitlines()]
    for name, table in tables.items():
        lines.append(f"\n[{name}]")
        lines += [f"{key} = {_toml_value(value)}" for key, value in table.items() if value is not None]
    return "\n".join(lines).lstrip("\n") + "\n"


# --- the [learn] table ----------------------------------------------------------------

# What the learning layer changes in an optimiser's params (biped.optimize, where every default lives
# once) for its coordinates, in which one unit is `scale` (a quarter) of each start value; [learn.options]
# goes over these.  A method not listed (or an option not named) keeps its params' default, e.g. Powell's d,
# the paper's 0.1.
#: -, the largest learn.scale: one unit ten times each start value, so that Powell's first step (d = 0.1 unit,
#: the paper's) changes a gain by its own size.
MAX_SCALE = 10.0
#: The largest evaluation budget, in evaluations, 2500 times the paper's 400 (days of a large cluster).  A budget
#: past it is a typo; 99999999999999999999 learned until the optimiser converged, then compare's curves asked for an
#: array of that many points (NumPy's "Maximum allowed size exceeded" traceback; research/hostile rare, s14).
MAX_EVALS = 1_000_000


def check_budget(value: Any, name: str = "learn.max_evals") -> int:
    """``value`` as an evaluation budget: a whole number from 1 to :data:`MAX_EVALS`, or one BipedError line."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise BipedError(f"{name} must be an integer, got {value!r}")
    if value < 1:
        raise BipedError(f"{name} must be >= 1, got {value}; give a positive budget")
    if value > MAX_EVALS:
        raise BipedError(f"{name} must be at most {MAX_EVALS:,} evaluations, got {value:,}; give a smaller budget")
    return value


LINE_XTOL = 0.05  # -, relative: a line search closes at a bracket of ~6 % of the value (x1 ~ 4 units)
ITERATION_FTOL = 1e-3  # -, relative decrease of F_t per Powell iteration below which the run has converged
LEARNING_OPTIONS: dict[str, dict[str, Any]] = {
    "powell": {"xtol": LINE_XTOL, "ftol": ITERATION_FTOL},
    "scipy-powell": {"xtol": LINE_XTOL, "ftol": ITERATION_FTOL},
    "nelder-mead": {"initial_step": 1.0},  # units of x: one unit, 25 % of each start value
    "cma": {"sigma0": 0.5},  # units of x: half a unit, ~12 % of each start value
    "random": {"spread": 1.0},  # units of x: one unit
}


@dataclasses.dataclass(frozen=True)
class LearnConfig:
    """The ``[learn]`` table: how to learn."""

    start: str = setting("p0", unit="", doc='The start gains: a shipped gain set, a JSON file, or "auto" (a random start search).')
    weights: tuple[float, float, float, float] = setting(
        PAPER_WEIGHTS, unit="-", doc="W = [w_l w_b w_e w_c] of eq. (6), each >= 0 and not all 0; the paper's final choice is [3 2 1 1]."
    )
    optimizer: str = setting("powell", unit="", doc="A registered optimizer (biped.optimize.methods.METHODS); the paper's Powell by default.")
    max_evals: int = setting(400, unit="evaluations", doc="The budget: the most distinct simulations; never exceeded.")
    seed: int = setting(0, unit="", doc="Seed of the random methods and of the automatic start.")
    scale: float = setting(
        0.25, unit="-", doc="One optimiser unit, as a fraction of each start value (floored at 0.1 rad for the "
        "angle setpoints, 1 for the others), so gains three orders of magnitude apart are searched alike; at most 10.",
    )
    order: tuple[str, ...] | None = setting(
        None, unit="", doc="The sequence of line searches of the Powell methods, by variable name; unset: the "
        "paper's order, then `variables`.",
    )
    variables: tuple[str, ...] = setting(
        (), unit="", doc="Controller constants learned with the 13 gains (biped.control.config.LEARNABLE, e.g. "
        "balance_cd, balance_cv).",
    )
    options: Mapping[str, Any] = setting(
        unit="", doc="Optimizer options (the optimizer's params below); unknown ones are an error.",
        default_factory=dict,
    )
    executor: str = setting("process", unit="", doc='Where evaluations run: "serial", "process" or "ray".')
    workers: int | None = setting(None, unit="", doc="Parallel evaluations; unset: every core.")
    address: str | None = setting(None, unit="", doc="A Ray cluster's address (with executor = \"ray\"); unset: a local instance.")

    def __post_init__(self):
        check_texts(self, "learn")  # an array for a mode text
        object.__setattr__(self, "weights", check_weights(self.weights))
        if not isinstance(self.optimizer, str) or self.optimizer not in methods.METHODS:  # a table: not 'unhashable'
            raise BipedError(f"unknown optimizer {self.optimizer!r}; choose one of {', '.join(methods.METHODS)}")
        check_budget(self.max_evals)
        if isinstance(self.seed, bool) or not isinstance(self.seed, int):
            raise BipedError(f"learn.seed must be an integer, got {self.seed!r}")
        scale = check_finite_number(self.scale, "learn.scale")
        if scale <= 0:
            raise BipedError(f"learn.scale must be > 0, got {scale}")
        if scale > MAX_SCALE:  # 1e308 overflowed every unit: the run folder was made, then "gain kp1 must be finite, got nan"
            raise BipedError(f"learn.scale must be at most {MAX_SCALE:g}, got {scale:g}; at {MAX_SCALE:g} Powell's first step "
                             "(0.1 unit) is already each start value itself (the default is 0.25)")
        if isinstance(self.variables, str) or not isinstance(self.variables, (list, tuple)):
            raise BipedError(f"learn.variables must be a list of controller constants, got {self.variables!r}")
        unknown = [v for v in self.variables if not isinstance(v, str) or v not in LEARNABLE]
        if unknown:
            raise BipedError(f"learn.variables: {unknown[0]!r} is not a learnable controller constant; "
                             f"choose from {', '.join(LEARNABLE)}")  # fmt: skip
        if len(set(self.variables)) != len(self.variables):
            raise BipedError(f"learn.variables names a constant twice: {list(self.variables)}")
        object.__setattr__(self, "variables", tuple(self.variables))
        if self.order is None:
            object.__setattr__(self, "order", PAPER_ORDER + self.variables)
        if (isinstance(self.order, str) or not isinstance(self.order, (list, tuple))  # order = 3: not a TypeError
                or not all(isinstance(name, str) for name in self.order) or sorted(self.order) != sorted(self.names)):
            raise BipedError(f"learn.order must name each learned variable once: {' '.join(PAPER_ORDER + self.variables)}; "
                             f"got {self.order!r}")  # fmt: skip
        object.__setattr__(self, "order", tuple(self.order))
        if self.executor not in EVALUATOR_KINDS:
            raise BipedError(f"unknown executor {self.executor!r}; choose one of {', '.join(EVALUATOR_KINDS)}")
        if self.workers is not None and (isinstance(self.workers, bool) or not isinstance(self.workers, int) or self.workers < 1):
            raise BipedError(f"learn.workers must be an integer >= 1, got {self.workers!r}")
        if self.address is not None and not isinstance(self.address, str):  # refused before a run folder is made
            raise BipedError(f"learn.address must be text like \"127.0.0.1:6379\" (a Ray cluster's HOST:PORT), got {self.address!r}")
        if self.executor != "ray" or self.address is None:  # local processes: bounded by the machine
            check_local_workers(self.workers, kind=self.executor)
        if not isinstance(self.options, Mapping):
            raise BipedError(f"learn.options must be a table of optimizer options, got {self.options!r}")
        known = set(methods.METHODS[self.optimizer].options)
        unknown = sorted(set(self.options) - known)
        if unknown:
            raise BipedError(
                f"unknown option {unknown[0]!r} for optimizer {self.optimizer}; it takes: {', '.join(sorted(known))}"
            )
        object.__setattr__(self, "options", dict(self.options))
        try:  # each option's value, now (every command reads [learn]), not when a run folder is already made
            methods.params(methods.METHODS[self.optimizer], self.optimizer_options())
        except BipedError as exc:
            raise BipedError(f"learn.options: {exc}") from None

    @property
    def names(self) -> tuple[str, ...]:
        """The learned variables, in the optimiser's vector order: the 13 gains, then ``variables``."""
        return NAMES + self.variables

    def optimizer_options(self) -> dict[str, Any]:
        """The options the optimiser runs with: :data:`LEARNING_OPTIONS`, ``order`` (as indices) for a
        method that takes one, then ``options``; the method's params dataclass holds the rest."""
        options = dict(LEARNING_OPTIONS.get(self.optimizer, {}))
        if "order" in methods.METHODS[self.optimizer].options:
            options["order"] = [self.names.index(name) for name in self.order]
        options.update(self.options)
        return options

    def result_dict(self) -> dict[str, Any]:
        """The fields that decide the result (not where or how fast it runs)."""
        d = dataclasses.asdict(self)
        for name in ("executor", "workers", "address"):
            d.pop(name)
        d["weights"] = list(self.weights)
        d["order"] = list(self.order)
        d["variables"] = list(self.variables)
        return d

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any], *, source: str = "learn") -> "LearnConfig":
        """Builds the settings from a ``[learn]`` table; an unknown key or bad value is a BipedError naming ``source``."""
        return dataclass_from_mapping(cls, mapping, what="learn parameter", source=source)




ALL_TABLES = SIM_TABLES + ("fitness", "learn", "metastability", "sampling")


@dataclasses.dataclass(frozen=True)
class ExperimentConfig:
    """A whole config file: what to simulate, how to score it, how to learn.

    Attributes:
      sim: the ``[robot] [controller] [initial] [episode] [perturbations] [terrain]`` tables.
      fitness: the ``[fitness]`` table.
      learn: the ``[learn]`` table as written (made a :class:`LearnConfig`, with
        the command line's flags over it, by :meth:`learn_config`).
      metastability: the ``[metastability]`` table (``biped robustness`` estimates the MFPT on
        rough ground when it is given), None without one.
      sampling: the ``[sampling]`` table (``biped robustness`` walks the random-scenario
        referee, :mod:`biped.experiments.sampling`, when it is given), None without one.
      source: where it came from, for messages.
    """

    sim: SimConfig = dataclasses.field(default_factory=SimConfig)
    fitness: FitnessConfig = dataclasses.field(default_factory=FitnessConfig)
    learn: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    source: str = "defaults"
    metastability: MFPTConfig | None = None
    sampling: SamplingConfig | None = None

    @classmethod
    def load(cls, path: str | Path | None, *, base: Mapping[str, Mapping[str, Any]] | None = None,
             base_source: str | None = None) -> "ExperimentConfig":
        """Reads and validates a config file (None: the defaults, the paper's experiment).

        Args:
          path: the TOML file.
          base: tables the file's keys go over, key by key (a gain set's
            settings: a config changes only the keys it names).
          base_source: where ``base`` came from (the gain file), for a bad value of its own.

        Raises:
          BipedError: for a missing or malformed file, an unknown table or key, or a bad value.
        """
        data = read_toml(path) if path is not None else {}
        source = str(path) if path is not None else "defaults"
        check_tables(data, ALL_TABLES, source)
        written = data
        if base:
            try:
                data = settings_under(base, data)  # the one rule, biped.control.gains
            except BipedError as exc:
                raise BipedError(f"{exc} in {source}") from None
        learn = data.get("learn", {})
        if not isinstance(learn, Mapping):
            raise BipedError(f"[learn] in {source} must be a table")
        try:
            sim = sim_config_from_mapping(data, source=source)
        except BipedError as exc:
            if not base or base_source is None:
                raise
            raise blame_gain_settings(exc, base, written, base_source) from None
        return cls(
            sim=sim,
            fitness=fitness_config_from_mapping(data, source=source),
            learn=dict(learn),
            source=source,
            metastability=_build(MFPTConfig, _table(data, "metastability", source), "metastability", source)
            if "metastability" in data else None,
            sampling=_build(SamplingConfig, _table(data, "sampling", source), "sampling", source)
            if "sampling" in data else None,
        )  # fmt: skip

    def learn_config(self, *, source: str, drop: tuple[str, ...] = (), **flags: Any) -> LearnConfig:
        """The ``[learn]`` table with the given flags over it (None flags leave the table's value).

        Args:
          source: how the user knows these settings, for messages.
          drop: keys of the table that the caller sets itself (a sweep's weights).
          flags: LearnConfig fields from the command line.
        """
        table = {key: value for key, value in self.learn.items() if key not in drop}
        table.update({key: value for key, value in flags.items() if value is not None})
        return LearnConfig.from_mapping(table, source=source)
