"""Gains: the 13 learning variables of the paper's Table II.

Optimisers see arrays (:meth:`Gains.to_vector`, :meth:`Gains.from_vector`);
everyone else sees names.  The vector order is the field order below, which
is Table II's; :data:`PAPER_ORDER` is the sequence in which section V
optimises them.

Units follow the control laws (``biped.control.laws``): proportional gains
in N m/rad, integral gains in N m/(rad s), speed gains in N m s/rad, setpoints
in rad and rad/s.
"""

from __future__ import annotations

import dataclasses
import json
import os
from importlib import resources
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from biped.errors import BipedError, check_finite_number
from biped.inputs import MAX_GAINS_BYTES, check_examinable, parse_json, read_text


@dataclasses.dataclass(frozen=True)
class Gains:
    """The controller parameters (Table II)."""

    kp1: float  # N m/rad      swing ankle P: swing foot's clearance (eq. 2)
    ki1: float  # N m/(rad s)  swing ankle I: error removal of foot clearance (eq. 2)
    ka1: float  # N m/rad      support ankle: keeping the support leg vertical (eq. 1)
    kw1: float  # N m s/rad    support ankle: preventing the support leg's motion (eq. 1)
    kw2: float  # N m s/rad    swing hip: accelerating the swing leg (eq. 4)
    kp2: float  # N m/rad      swing hip P: reaching the gait angle (eq. 4)
    ki2: float  # N m/(rad s)  swing hip I: error removal for the gait angle (eq. 4)
    theta_sp2: float  # rad    swing hip: gait angle setpoint (eq. 4)
    omega_sp2: float  # rad/s  swing hip: swinging speed setpoint (eq. 4)
    kp3: float  # N m/rad      support hip P: keeping the torso in a proper azimuth (eq. 5)
    ki3: float  # N m/(rad s)  support hip I: error removal for the torso azimuth (eq. 5)
    theta_sp3: float  # rad    support hip: torso azimuth setpoint (eq. 5)
    kpo: float  # N m/rad      push-off ankle: pushing the toe to the ground (eq. 3)
    #: The settings the gains were learned with (table -> keys, :data:`SETTING_TABLES`), as a shipped
    #: set or a ``best.json`` carries them: ``biped.simulate(load_gains("robust"))`` walks on robust's
    #: robot.  Not a gain: not in the vector, equality or hash; kept by :meth:`replace`.
    settings: Mapping[str, Mapping[str, Any]] = dataclasses.field(default_factory=dict, compare=False, repr=False)

    def __post_init__(self):
        for name in NAMES:
            object.__setattr__(self, name, check_finite_number(getattr(self, name), f"gain {name}"))
        if not isinstance(self.settings, Mapping) or any(t not in SETTING_TABLES or not isinstance(v, Mapping)
                                                          for t, v in self.settings.items()):  # fmt: skip
            raise BipedError(f"gain settings must be tables among {', '.join(SETTING_TABLES)}, got {self.settings!r}")
        object.__setattr__(self, "settings", {t: dict(v) for t, v in self.settings.items()})

    def to_vector(self) -> np.ndarray:
        """The 13 values in Table II order, shape (13,)."""
        return np.array([getattr(self, name) for name in NAMES], dtype=float)

    @classmethod
    def from_vector(cls, vector: Sequence[float]) -> "Gains":
        """Inverse of :meth:`to_vector`.

        Raises:
          BipedError: if ``vector`` does not hold 13 finite numbers.
        """
        try:
            values = np.asarray(vector, dtype=float).reshape(-1)
        except (TypeError, ValueError, OverflowError):  # a string, a dict, a 400-digit integer (was Python's own error)
            raise BipedError(f"a gains vector needs {len(NAMES)} finite numbers in the order {' '.join(NAMES)}, "
                             f"got {type(vector).__name__} {vector!r:.40}") from None
        if values.shape != (len(NAMES),):
            raise BipedError(f"a gains vector needs {len(NAMES)} values in the order {' '.join(NAMES)}, got {values.size}")
        return cls(*(float(v) for v in values))

    def to_dict(self) -> dict[str, float]:
        """The 13 gains by name (Table II units), in Table II order."""
        return {name: getattr(self, name) for name in NAMES}

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any], *, source: str = "gains") -> "Gains":
        """Builds gains from a mapping of all 13 names to numbers.

        Raises:
          BipedError: naming the first unknown, missing or non-numeric entry.
        """
        if not isinstance(mapping, Mapping):
            raise BipedError(f"{source} must be a JSON object of the 13 gains, got {type(mapping).__name__}")
        unknown = sorted(set(mapping) - set(NAMES))
        if unknown:
            raise BipedError(f"unknown gain {unknown[0]!r} in {source}; the gains are: {' '.join(NAMES)}")
        missing = [n for n in NAMES if n not in mapping]
        if missing:
            raise BipedError(f"gain {missing[0]!r} is missing from {source}; give all of: {' '.join(NAMES)}")
        values = {n: check_finite_number(mapping[n], f"gain {n} in {source}") for n in NAMES}
        return cls(**values)

    def replace(self, **changes: float) -> "Gains":
        """A copy with the named gains changed, e.g. ``g.replace(ka1=60.0)``; the others as they are."""
        return dataclasses.replace(self, **changes)

    def to_json(self) -> str:
        """The gains as a JSON object of the 13 names, as :meth:`save` writes and :func:`load_gains` reads."""
        return json.dumps(self.to_dict(), indent=2)

    def save(self, path: str | Path) -> None:
        """Writes the gains as a JSON file (atomically, never through a symbolic link)."""
        from biped.outputs import write_text

        write_text(path, self.to_json() + "\n")


NAMES: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(Gains) if f.name != "settings")

# Section V: "the best sequence was found as [kp1 ka1 ki1 kw1 kpo kw2 kp2 ki2 kp3 ki3 theta_sp3 theta_sp2 omega_sp2]".
PAPER_ORDER: tuple[str, ...] = (
    "kp1", "ka1", "ki1", "kw1", "kpo", "kw2", "kp2", "ki2", "kp3", "ki3", "theta_sp3", "theta_sp2", "omega_sp2",
)  # fmt: skip


def named_sets() -> list[str]:
    """Names of the gain sets shipped with the package."""
    folder = resources.files("biped") / "gains"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".json"))


#: The settings a gain set may carry: the tables of the robot, controller and
#: initial condition it was learned with (``biped walk --gains NAME`` applies them).
SETTING_TABLES = ("robot", "controller", "initial")


@dataclasses.dataclass(frozen=True)
class GainSet:
    """Gains and the settings they need.

    Attributes:
      gains: the 13 gains.
      settings: table name (:data:`SETTING_TABLES`) -> the keys it sets, as in
        a TOML config (validated where they are applied, by the config types).
      source: where it came from, for messages.
    """

    gains: Gains
    settings: Mapping[str, Mapping[str, Any]] = dataclasses.field(default_factory=dict)
    source: str = ""


def load_gain_set(name_or_path: str | Path | Gains | GainSet) -> GainSet:
    """Loads a gain set by shipped name (``"p0"``, ``"robust"``) or from a JSON file.

    A file holds either a plain mapping of the 13 names, or an object with a
    ``gains`` key (as ``best.json`` written by ``biped learn``) and optionally
    ``robot``, ``controller`` and ``initial`` tables: the settings the gains
    were learned with.

    Raises:
      BipedError: for an unknown name, a missing or unreadable file, or bad values.
    """
    if isinstance(name_or_path, GainSet):
        return name_or_path
    if isinstance(name_or_path, Gains):
        return GainSet(name_or_path, name_or_path.settings, "gains")
    if not isinstance(name_or_path, (str, os.PathLike)):  # str() of a dict or None was read as a name
        fix = "; build them with Gains.from_mapping({...}) (all 13 gains)" if isinstance(name_or_path, Mapping) else ""
        raise BipedError(f"gains must be a Gains, a gain set's name or a JSON file's path, got "
                         f"{type(name_or_path).__name__} {name_or_path!r:.80}{fix}")
    text_name = str(name_or_path)
    shipped = named_sets()
    if not text_name.strip():
        raise BipedError(f"the gains name is empty; use one of {', '.join(shipped)} or a path to a JSON file")
    if text_name in shipped:
        source = f"named gain set {text_name!r}"
        text = (resources.files("biped") / "gains" / f"{text_name}.json").read_text()
    else:
        path = check_examinable(text_name, "gains file")
        if not path.exists():
            raise BipedError(
                f"no gains named {text_name!r} and no such file; use one of {', '.join(shipped)} or a path to a JSON file"
            )
        if path.is_dir():
            if (path / "best.json").exists():
                path = path / "best.json"
            else:
                raise BipedError(f"{text_name} is a folder without best.json; give a gains JSON file")
        source = str(path)
        # a regular file of at most MAX_GAINS_BYTES, UTF-8: a FIFO or /dev/zero is refused, not read
        text = read_text(path, what="gains file", max_bytes=MAX_GAINS_BYTES)
    data = parse_json(text, source=source)
    settings: dict[str, dict[str, Any]] = {}
    if isinstance(data, dict) and "gains" in data:
        for table in SETTING_TABLES:
            value = data.get(table)
            if value is None:
                continue
            if not isinstance(value, Mapping):
                raise BipedError(f"the {table!r} entry of {source} must be a table of settings, got {type(value).__name__}")
            settings[table] = dict(value)
        gains = Gains.from_mapping(data["gains"], source=f"{source} (its 'gains' entry)")
    else:
        gains = Gains.from_mapping(data, source=source)
    return GainSet(dataclasses.replace(gains, settings=settings), settings, source)


def load_gains(name_or_path: str | Path | Gains | GainSet) -> Gains:
    """The gains of :func:`load_gain_set`, carrying the settings they were learned with (``Gains.settings``)."""
    return load_gain_set(name_or_path).gains


def settings_under(settings: Mapping[str, Mapping[str, Any]], tables: Mapping[str, Any]) -> dict[str, Any]:
    """``tables`` (a config's, as TOML reads it) with a gain set's ``settings`` under them, key by key.

    The one rule of the CLI and the API alike: a gain set's robot, controller
    and initial settings apply wherever the config does not name the key.

    Raises:
      BipedError: if a config table that a setting goes under is not a table.
    """
    out = dict(tables)
    for name, table in settings.items():
        given = out.get(name, {})
        if not isinstance(given, Mapping):
            raise BipedError(f"[{name}] must be a table of key = value lines, got {given!r}")
        out[name] = {**table, **given}
    return out
