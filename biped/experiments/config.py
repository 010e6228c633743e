"""Experiment configuration: one TOML file, one table per layer.

A config file may hold these tables (every key optional; unknown keys are
errors, never ignored)::

    [robot]        # biped.robot.spec.RobotSpec fields, plus inertia = "table"|"geometric"
    [controller]   # biped.control.config.ControllerConfig fields
    [initial]      # biped.sim.initial.InitialCondition fields
    [fitness]      # biped.fitness.FitnessConfig fields
    [episode]      # duration, slope_deg, push = [time, impulse]
    [learn]        # see biped.experiments.learn.LearnConfig

:func:`load_config` parses and validates it; each table becomes the matching
frozen dataclass, so a typo fails at once with a one-line message.
"""

from __future__ import annotations

import json
import tomllib
from pathlib import Path
from typing import Any, Mapping

from biped.control.config import ControllerConfig
from biped.errors import BipedError, dataclass_from_mapping
from biped.fitness import FitnessConfig
from biped.robot.spec import RobotSpec
from biped.sim.config import EpisodeConfig, Perturbations, SimConfig
from biped.sim.initial import InitialCondition


def read_toml(path: str | Path) -> dict[str, Any]:
    """Reads a TOML file, raising BipedError for a missing or malformed file."""
    path = Path(path)
    if not path.is_file():
        raise BipedError(f"config file {path} does not exist; give the path of a .toml file")
    try:
        return tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise BipedError(f"config file {path} is not valid TOML: {exc}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise BipedError(f"cannot read config file {path}: {exc}") from None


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


SIM_TABLES = ("robot", "controller", "initial", "episode", "perturbations")


def sim_config_from_mapping(data: Mapping[str, Any], *, source: str = "config") -> SimConfig:
    """Builds a SimConfig from the ``[robot] [controller] [initial] [episode]`` tables."""
    return SimConfig(
        robot=_build(RobotSpec, _table(data, "robot", source), "robot", source),
        controller=_build(ControllerConfig, _table(data, "controller", source), "controller", source),
        initial=_build(InitialCondition, _table(data, "initial", source), "initial", source),
        episode=_build(EpisodeConfig, _table(data, "episode", source), "episode", source),
        perturbations=_build(Perturbations, _table(data, "perturbations", source), "perturbations", source),
    )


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
