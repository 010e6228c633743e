"""The walk's Poincaré section: the first control tick after each Support Exchange.

A section point is written in support/swing terms (left and right mirrored),
so one step is one return of the map.  :data:`SECTION_NAMES` are the 17
mechanical coordinates (hip height, torso pitch, support then swing
hip/knee/ankle angles, hip forward and vertical speed, pitch rate, the six
joint rates; rootx is dropped since walking is translation invariant);
:data:`COORDINATES` adds the controller's memory (the filtered foot forces,
support then swing, and the three role integrals).  :func:`section_point`
and :func:`state_at` map a :class:`~biped.sim.state.SimState` to a point and
back; :class:`StepMap` is the one-step return map, simulated.  The analysis
that uses them is :mod:`biped.experiments.cycle` (its design is in
``docs/explanation/limit_cycle_design.md``).
"""

from __future__ import annotations

import dataclasses
from typing import Sequence

import numpy as np

from biped.control import modulation
from biped.control.config import ControllerConfig
from biped.control.gains import Gains
from biped.control.modulation import Modulator
from biped.control.push_off_step import push_off_step_modulator
from biped.control.speed import SpeedModulator, speed_modulator
from biped.control.start_phase import FastStartModulator, StartPhaseModulator, fast_start_modulator, start_phase_modulator
from biped.control.step_feedback import StepFeedback
from biped.errors import BipedError
from biped.sim.config import SimConfig
from biped.sim.state import SimState
from biped.sim.trajectory import Trajectory

#: The coordinates of a Poincaré-section point, in support/swing terms (left
#: and right mirrored, so one step is one return of the map); rootx is left
#: out because walking is translation invariant.
SECTION_NAMES = (
    "hip_z", "pitch",
    "support_hip", "support_knee", "support_ankle", "swing_hip", "swing_knee", "swing_ankle",
    "hip_vx", "hip_vz", "pitch_rate",
    "support_hip_rate", "support_knee_rate", "support_ankle_rate",
    "swing_hip_rate", "swing_knee_rate", "swing_ankle_rate",
)  # fmt: skip
#: A typical size of each coordinate's step-to-step change, for a scaled
#: distance: 0.01 m for heights, 0.05 rad for angles, 0.1 m/s for speeds,
#: 0.5 rad/s for angular rates.
SECTION_SCALE = np.array([0.01, 0.05] + [0.05] * 6 + [0.1, 0.1, 0.5] + [0.5] * 6)


def section_vector(state: SimState) -> np.ndarray:
    """``state`` as a Poincaré-section point (SECTION_NAMES), shape (17,).

    qpos/qvel columns: rootx, rootz, rooty, then hip, knee, ankle of the
    right leg and of the left leg (biped.sim.trajectory.QPOS_NAMES).
    """
    q, v = state.qpos, state.qvel
    right, left = slice(3, 6), slice(6, 9)
    sup, swg = (right, left) if state.controller.state.support == "right" else (left, right)
    return np.concatenate([q[1:3], q[sup], q[swg], v[0:3], v[sup], v[swg]])


CONTROLLER_NAMES = (
    "support_force", "swing_force",  # N, filtered foot forces
    "support_hip_integral", "swing_hip_integral", "swing_ankle_integral",  # rad s
)  # fmt: skip
#: The section coordinates: SECTION_NAMES, then the controller's memory.
COORDINATES = tuple(SECTION_NAMES) + CONTROLLER_NAMES
N_MECHANICAL = len(SECTION_NAMES)  # 17
#: Each coordinate's unit: SECTION_SCALE, then 10 N for forces and 0.01 rad s for integrals.
SCALE = np.concatenate([SECTION_SCALE, [10.0, 10.0, 0.01, 0.01, 0.01]])

_RIGHT, _LEFT = slice(3, 6), slice(6, 9)  # hip, knee, ankle qpos/qvel columns


def section_point(state: SimState, ground: float = 0.0) -> np.ndarray:
    """``state`` as a point of the section in support/swing terms (:data:`COORDINATES`), shape (22,).

    ``ground`` (m) is the floor's height under the support ankle
    (:func:`biped.sim.terrain.support_ground`; 0 on the plane): ``hip_z`` is
    measured above it, so a gait that walks on after a floor step, or on
    rough ground, has the same section point as on the plane and step-to-step
    feedback does not read the floor's height as a state error.
    """
    c = state.controller
    f_right, f_left = c.filtered_force
    forces = (f_right, f_left) if c.state.support == "right" else (f_left, f_right)
    point = np.concatenate([section_vector(state), forces, c.integrals])
    point[0] -= ground
    return point


def state_at(point: Sequence[float], base: SimState, ground: float = 0.0) -> SimState:
    """The SimState whose section point is ``point`` (its ``hip_z`` above a floor at ``ground`` m);
    support, rootx, time, touch readings, warm start and FSM state are ``base``'s (the inverse of
    :func:`section_point`)."""
    x = np.asarray(point, dtype=float)
    if x.shape != (len(COORDINATES),):
        raise BipedError(f"a section point has {len(COORDINATES)} coordinates, got shape {x.shape}")
    right = base.controller.state.support == "right"
    sup, swg = (_RIGHT, _LEFT) if right else (_LEFT, _RIGHT)
    qpos, qvel = base.qpos.copy(), base.qvel.copy()
    qpos[1:3], qpos[sup], qpos[swg] = (x[0] + ground, x[1]), x[2:5], x[5:8]
    qvel[0:3], qvel[sup], qvel[swg] = x[8:11], x[11:14], x[14:17]
    forces = (float(x[17]), float(x[18])) if right else (float(x[18]), float(x[17]))
    controller = dataclasses.replace(base.controller, filtered_force=forces, integrals=tuple(float(v) for v in x[19:22]))
    return base.replace(qpos=qpos, qvel=qvel, controller=controller)


def step_feedback(config: ControllerConfig) -> StepFeedback | None:
    """The step-to-step feedback modulator of ``config.step_feedback`` (None when it has none).

    Raises:
      BipedError: for a coordinate that is not one of :data:`COORDINATES`.
    """
    design = config.step_feedback
    if design is None:
        return None
    unknown = [c for c in design.coordinates if c not in COORDINATES]
    if unknown:
        raise BipedError(f"controller.step_feedback.coordinates: unknown section coordinate {unknown[0]!r}; "
                         f"the coordinates are {', '.join(COORDINATES)}")  # fmt: skip
    return StepFeedback(design, [COORDINATES.index(c) for c in design.coordinates])


@dataclasses.dataclass
class ConfigModulators:
    """The parameter modulators a controller's constants ask for, chained as every runtime calls them.

    Attributes:
      speed: ``[controller] speed``'s modulator (None: no commanded speed).
      start_phase: ``[controller] start_phase``'s (None: off, or a walk restarted from a saved state).
      chain: step feedback, the push-off step law, the caller's own modulators, the speed, the start
        phase and the fast start, in that order (:func:`biped.control.modulation.chain`; None: no hook is
        called, bit for bit).
      fast_start: ``[controller] fast_start``'s (None: off, or a walk restarted from a saved state).
    """

    speed: SpeedModulator | None
    start_phase: StartPhaseModulator | None
    chain: Modulator | None
    fast_start: FastStartModulator | None = None

    def bind(self, data) -> None:
        """Points them at ``data`` (an MjData): the hip's distance (``qpos``) at each exchange for the
        speed tracking, the hip's forward speed (``qvel``) at the first tick for the start phase."""
        if self.speed is not None:
            self.speed.bind(data.qpos)
        for first_tick in (self.start_phase, self.fast_start):
            if first_tick is not None:
                first_tick.bind(data.qvel)


def config_modulators(config: ControllerConfig, spec, extra: Modulator | Sequence[Modulator] | None = None, *,
                      fresh_start: bool = True) -> ConfigModulators:  # fmt: skip
    """The modulators of ``config`` (and ``extra``, a caller's), as :func:`biped.simulate`, the viewer's
    episode and the residual env all chain them; ``fresh_start`` False (a walk from a saved state) has no
    start phase.  ``spec``: the :class:`~biped.robot.spec.RobotSpec` (its link lengths, for the speed)."""
    speed = speed_modulator(config, spec)
    start_phase = start_phase_modulator(config) if fresh_start else None
    fast_start = fast_start_modulator(config) if fresh_start else None
    return ConfigModulators(speed, start_phase, modulation.chain(step_feedback(config), push_off_step_modulator(config),
                                                                 extra, speed, start_phase, fast_start),
                            fast_start)  # fmt: skip


def schedule(traj: Trajectory) -> tuple:
    """The ticks at which some leg changes its mode, and the episode's length in ticks."""
    changes = np.flatnonzero(np.any(np.diff(traj.leg_mode, axis=0) != 0, axis=1))
    return traj.time.size, tuple(changes.tolist())


@dataclasses.dataclass(frozen=True)
class StepMap:
    """The one-step return map from ``base``'s support, in SCALE units: z -> z' (or None).

    ``z`` is a section point divided by :data:`SCALE`.  None when the robot
    falls, or takes no step within ``horizon`` s, or (with ``schedule``) when
    some event of the step happens on another tick than in ``schedule``.
    """

    gains: Gains
    base: SimState
    sim: SimConfig
    horizon: float  # s
    schedule: tuple | None = None

    def run(self, z: np.ndarray) -> Trajectory:
        from biped.sim.simulate import simulate

        return simulate(
            self.gains, start=state_at(np.asarray(z) * SCALE, self.base), duration=self.horizon, stop_after_steps=1,
            spec=self.sim.robot, controller=self.sim.controller, slope_deg=self.sim.episode.slope_deg,
            record="fitness" if self.schedule is None else "full",
        )  # fmt: skip

    def __call__(self, z: np.ndarray) -> np.ndarray | None:
        traj = self.run(z)
        end = traj.final_state
        if traj.summary["fell"] or end is None or end.controller.state.support == self.base.controller.state.support:
            return None
        if self.schedule is not None and schedule(traj) != self.schedule:
            return None
        return section_point(end) / SCALE
