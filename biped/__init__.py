"""biped: learn the walking cycle of a passivity-based planar biped.

The main entry points, by layer::

    from biped import RobotSpec, Gains, load_gains, simulate, fitness

    traj = simulate(load_gains("p0"))        # one 5.5 s episode
    print(traj.summary["steps"], fitness(traj).F_t)

What the command line does, the API does with the same names:

* ``biped walk``: :func:`simulate`, scored by :func:`fitness`;
* ``biped learn``: :func:`learn` (in memory; :func:`learn_in_folder` writes a
  run folder as the command does), which maximises a :class:`GaitObjective`
  over gains mapped by a :class:`Scaling`; ``GaitObjective(...).score(vector)``
  is the objective's Python entry and returns a :class:`Fitness`, as
  :func:`fitness` does;
* ``biped robustness``: :func:`robustness` over a :class:`Grid`;
* ``biped analyze``: :func:`analyze`, the walking cycle's limit-cycle analysis.

The names load on first use (PEP 562), so ``import biped`` and the command
line start in milliseconds and a signal during start-up is handled at once.
To export one more name, add it to ``_EXPORTS`` (``__all__`` follows, sorted).

See README.md for the command line (``biped walk``, ``biped learn`` ...).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

# Before anything imports mujoco: a MUJOCO_GL value that mujoco rejects would make every
# import of it raise (biped.robot.gl; it imports no more than the standard library).
from biped.robot import gl as _gl

_gl.sanitize_environment()

#: Public name -> (module, attribute in it).
_EXPORTS: dict[str, tuple[str, str]] = {
    "BipedError": ("biped.errors", "BipedError"),
    "Controller": ("biped.control.controller", "Controller"),
    "ControllerConfig": ("biped.control.config", "ControllerConfig"),
    "CycleAnalysis": ("biped.experiments.cycle", "CycleAnalysis"),
    "Fitness": ("biped.criteria", "Fitness"),
    "FitnessConfig": ("biped.criteria", "FitnessConfig"),
    "GaitObjective": ("biped.evaluate.objective", "GaitObjective"),
    "Gains": ("biped.control.gains", "Gains"),
    "Grid": ("biped.experiments.robustness", "Grid"),
    "InitialCondition": ("biped.sim.initial", "InitialCondition"),
    "LearnConfig": ("biped.experiments.config", "LearnConfig"),
    "LearnResult": ("biped.experiments.learn", "LearnResult"),
    "NAMES": ("biped.control.gains", "NAMES"),
    "PAPER_ORDER": ("biped.control.gains", "PAPER_ORDER"),
    "RobotSpec": ("biped.robot.spec", "RobotSpec"),
    "RobustnessResult": ("biped.experiments.robustness", "RobustnessResult"),
    "Scaling": ("biped.experiments.learn", "Scaling"),
    "SimState": ("biped.sim.state", "SimState"),
    "Trajectory": ("biped.sim.trajectory", "Trajectory"),
    "analyze": ("biped.experiments.cycle", "analyze"),
    "build_model": ("biped.robot.mjcf", "build_model"),
    "fitness": ("biped.criteria", "fitness"),
    "learn": ("biped.experiments.learn", "run_learning"),
    "learn_in_folder": ("biped.experiments.learn", "learn_in_folder"),
    "load_gains": ("biped.control.gains", "load_gains"),
    "mjcf": ("biped.robot.mjcf", "mjcf"),
    "named_sets": ("biped.control.gains", "named_sets"),
    "robustness": ("biped.experiments.robustness", "robustness"),
    "simulate": ("biped.sim.simulate", "simulate"),
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    """Imports a public name on first use and keeps it (PEP 562); ``__version__`` is the installed package's."""
    if name == "__version__":
        from importlib import metadata

        try:
            value = metadata.version("biped")
        except metadata.PackageNotFoundError:  # a source tree on sys.path, never installed
            value = "unknown"
        globals()[name] = value
        return value
    try:
        module, attribute = _EXPORTS[name]
    except KeyError:
        raise AttributeError(f"module 'biped' has no attribute {name!r}") from None
    value = getattr(importlib.import_module(module), attribute)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    """The public names, the submodules already imported and the module's dunders (what a shell
    completes ``biped.`` with), not this file's own helpers (``importlib``, ``Any``, ``annotations``)."""
    loaded = {name for name, value in globals().items() if isinstance(value, type(_gl)) and name != "importlib"
              and not name.startswith("_")}  # fmt: skip
    return sorted(set(__all__) | loaded | {name for name in globals() if name.startswith("__")} | {"__version__"})


if TYPE_CHECKING:  # for type checkers and IDEs, which do not run __getattr__
    from biped.control.config import ControllerConfig
    from biped.control.controller import Controller
    from biped.control.gains import NAMES, PAPER_ORDER, Gains, load_gains, named_sets
    from biped.criteria import Fitness, FitnessConfig, fitness
    from biped.errors import BipedError
    from biped.evaluate.objective import GaitObjective
    from biped.experiments.config import LearnConfig
    from biped.experiments.cycle import CycleAnalysis, analyze
    from biped.experiments.learn import LearnResult, Scaling, learn_in_folder
    from biped.experiments.learn import run_learning as learn
    from biped.experiments.robustness import Grid, RobustnessResult, robustness
    from biped.robot.mjcf import build_model, mjcf
    from biped.robot.spec import RobotSpec
    from biped.sim.initial import InitialCondition
    from biped.sim.simulate import simulate
    from biped.sim.state import SimState
    from biped.sim.trajectory import Trajectory
