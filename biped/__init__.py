"""biped: learn the walking cycle of a passivity-based planar biped.

The main entry points, by layer::

    from biped import RobotSpec, Gains, load_gains, simulate, fitness

    traj = simulate(load_gains("p0"))        # one 5.5 s episode
    print(traj.summary["steps"], fitness(traj).F_t)

See README.md for the command line (``biped walk``, ``biped learn`` ...).
"""

from biped.control.config import ControllerConfig
from biped.control.controller import Controller
from biped.control.gains import NAMES, PAPER_ORDER, Gains, load_gains, named_sets
from biped.errors import BipedError
from biped.criteria import Fitness, FitnessConfig, fitness
from biped.robot.mjcf import build_model, mjcf
from biped.robot.spec import RobotSpec
from biped.sim.initial import InitialCondition
from biped.sim.simulate import simulate
from biped.sim.state import SimState
from biped.sim.trajectory import Trajectory

__all__ = [
    "BipedError",
    "Controller",
    "ControllerConfig",
    "Fitness",
    "FitnessConfig",
    "Gains",
    "InitialCondition",
    "NAMES",
    "PAPER_ORDER",
    "RobotSpec",
    "SimState",
    "Trajectory",
    "build_model",
    "fitness",
    "load_gains",
    "mjcf",
    "named_sets",
    "simulate",
]
