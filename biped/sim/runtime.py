"""The episode runtime: the one place that builds the world of an episode and steps it.

Every caller that advances the robot in time (:func:`biped.simulate`, the
viewer's :class:`~biped.viewer.episode.LiveEpisode`, the torque environment
and the energy audit's replay) goes through :class:`EpisodeRuntime`, as
dm_control's ``Environment`` owns its loop and computes its sub-steps once.
The runtime

* builds the MuJoCo model and data once per robot and world (kept per thread
  and reused across episodes: compiling costs about 1 ms, ~2 % of an
  evaluation);
* computes the physics sub-steps of one control tick (``Ts / timestep``);
* tilts gravity for the slope (the floor stays the model's z = 0 plane;
  uphill, gravity gains a backward component along the ground);
* shapes the ground by the episode's :class:`~biped.sim.terrain.Terrain`
  (box geoms whose tops are its heights, in the ground's frame, so steps and
  rough ground ride on the tilted-gravity slope); flat terrain is the plane;
* puts the robot in its initial condition, or in a saved :class:`SimState`;
* applies every disturbance: a push on the torso is a constant force along
  the ground over one control tick (:meth:`schedule_push`), added to whatever
  else acts on the torso (the viewer's mouse);
* calls ``mj_step``, and
* detects divergence: MuJoCo resetting an unstable state (its clock jumps
  back), or warning of one (:data:`BAD_STATE_WARNINGS`).

What the robot does (the compiled controller tick) and when the episode is
over (the Task) are its callers' business; the runtime is the world.
``grep -rn "xfrc_applied\\|opt.gravity" biped`` finds only this module.
"""

from __future__ import annotations

import math
import threading
from typing import Callable

import mujoco
import numpy as np

from biped.control.config import ControllerConfig
from biped.errors import BipedError
from biped.robot.mjcf import build_model
from biped.robot.physics import Physics
from biped.robot.spec import RobotSpec
from biped.sim import limits
from biped.sim.initial import InitialCondition, apply_initial_condition
from biped.sim.state import SimState
from biped.sim.terrain import Terrain, check_terrain

#: MuJoCo warnings that mean the state went bad (a divergence): the episode ends as a fall.
BAD_STATE_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQACC,
    mujoco.mjtWarning.mjWARN_BADCTRL,  # MuJoCo zeroes such a control and goes on
)

MAX_SLOPE_DEG = 30.0  # degrees, the steepest ground an episode accepts (exclusive)

_CACHE = threading.local()  # per thread: (spec, slope, terrain) -> (model, data), reused across episodes
_CACHE_SIZE = 8


def check_slope(slope_deg, name: str = "slope") -> float:
    """``slope_deg`` as a float in (-30, 30) degrees, or BipedError naming ``name``."""
    from biped.errors import check_finite_number

    value = check_finite_number(slope_deg, name)
    if abs(value) >= MAX_SLOPE_DEG:
        raise BipedError(f"{name} must be within +-{MAX_SLOPE_DEG:g} degrees, got {value:g}")
    return value


def control_substeps(config: ControllerConfig, spec: RobotSpec) -> int:
    """Physics steps per control tick, ``control_period / timestep``.

    Raises:
      BipedError: if the control period is not a whole number of timesteps.
    """
    substeps = round(config.control_period / spec.timestep)
    if substeps < 1 or abs(substeps * spec.timestep - config.control_period) > 1e-9:
        raise BipedError(
            f"the control period ({config.control_period} s) must be a whole number of physics "
            f"timesteps ({spec.timestep} s)"
        )
    return substeps


def world_model(spec: RobotSpec, slope: float, terrain: Terrain | None = None) -> mujoco.MjModel:
    """The robot's model in its world: on a slope of ``slope`` rad (gravity tilted), on
    ``terrain``'s ground (None or flat: the z = 0 plane)."""
    terrain = check_terrain(terrain)
    model = build_model(spec, None if terrain is None else terrain.segments())
    model.opt.gravity[:] = (-spec.gravity * math.sin(slope), 0.0, -spec.gravity * math.cos(slope))
    return model


def _cached_world(spec: RobotSpec, slope: float, terrain: Terrain | None = None) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """The model and a freshly reset MjData for it, kept per thread (``mj_resetData``
    returns the data to exactly the state a new MjData has); ``terrain`` is None or not flat."""
    cache = _CACHE.__dict__.setdefault("models", {})
    key = (spec, slope, terrain)
    if key in cache:
        model, data = cache.pop(key)
        mujoco.mj_resetData(model, data)
    else:
        model = world_model(spec, slope, terrain)
        data = mujoco.MjData(model)
        if len(cache) >= _CACHE_SIZE:
            cache.pop(next(iter(cache)))  # the least recently used
    cache[key] = (model, data)
    return model, data


class EpisodeRuntime:
    """The world of one episode: model, data, sub-steps, slope and disturbances.

    Args:
      spec: the robot.
      controller: the controller's constants (its control period sets the tick).
      slope_deg: ground slope in degrees, positive uphill, within +-30.
      terrain: the ground's shape (:class:`~biped.sim.terrain.Terrain`);
        None or a flat one is the plain plane.
      shared: reuse this thread's cached model and data (what an evaluation
        wants); a viewer or an environment that keeps its runtime for long
        passes False and gets its own.

    Attributes:
      model, data: the MuJoCo model and data.
      physics: named accessors of them (:class:`biped.robot.physics.Physics`).
      period: s, the control period; substeps: physics steps per tick.
      slope: rad.
      terrain: the Terrain, or None for the plane (a flat Terrain is None).
      t0: s, the clock at the last reset.

    Raises:
      BipedError: for a slope out of range or a control period that is not a
        whole number of timesteps.
    """

    def __init__(self, spec: RobotSpec, controller: ControllerConfig, *, slope_deg: float = 0.0,
                 terrain: Terrain | None = None, shared: bool = True):  # fmt: skip
        self.spec, self.config = spec, controller
        self.slope_deg = check_slope(slope_deg)
        self.slope = math.radians(self.slope_deg)
        self.terrain = check_terrain(terrain)
        self.substeps = control_substeps(controller, spec)
        self.period = controller.control_period
        if shared:
            self.model, self.data = _cached_world(spec, self.slope, self.terrain)
        else:
            self.model = world_model(spec, self.slope, self.terrain)
            self.data = mujoco.MjData(self.model)
        self.physics = Physics(self.model, self.data, spec, self.slope)
        self.torso_id = self.model.body("torso").id
        self._half_step = 0.5 * spec.timestep
        self._pushes: dict[int, float] = {}  # tick (since the reset) -> force along the ground, N
        self.t0 = float(self.data.time)

    # --- the start ---------------------------------------------------------------------
    def reset(self, initial: InitialCondition | None = None, *, start: SimState | None = None) -> None:
        """Puts the world at the start of an episode: ``initial`` (default
        ``InitialCondition()``) or the saved state ``start``; clears the pushes."""
        mujoco.mj_resetData(self.model, self.data)
        if start is None:
            apply_initial_condition(self.physics, initial or InitialCondition(), self.spec)
            mujoco.mj_forward(self.model, self.data)
        else:
            start.apply(self.model, self.data)
        self._pushes.clear()
        self.t0 = float(self.data.time)

    # --- disturbances ------------------------------------------------------------------
    def schedule_push(self, time: float, impulse: float) -> int:
        """A push of ``impulse`` N s on the torso COM along the ground (positive forward),
        as a constant force over the one control tick that holds ``time`` (s, on the
        episode's clock).  Returns that tick (0 = the first after the reset)."""
        tick = limits.push_tick(time, control_period=self.period, start=self.t0)
        self._pushes[tick] = self._pushes.get(tick, 0.0) + impulse / self.period
        return tick

    def push_force(self, tick: int) -> float:
        """N, the scheduled push force over tick ``tick`` (0 when none)."""
        return self._pushes.get(tick, 0.0)

    @property
    def pushes(self) -> dict[int, float]:
        """tick -> N, every scheduled push force."""
        return dict(self._pushes)

    # --- time --------------------------------------------------------------------------
    def step(self, tick: int) -> None:
        """Advances one control tick (``substeps`` physics steps, ``ctrl`` held), with
        tick ``tick``'s push, if any, acting over it on top of any other torso force."""
        force = self._pushes.get(tick) if self._pushes else None
        if force is None:
            mujoco.mj_step(self.model, self.data, self.substeps)
            return
        xfrc = self.data.xfrc_applied
        xfrc[self.torso_id, 0] += force
        mujoco.mj_step(self.model, self.data, self.substeps)
        xfrc[self.torso_id, 0] -= force

    def step_substeps(self, tick: int, after_substep: Callable[[np.ndarray, float], None]) -> None:
        """:meth:`step`, one physics step at a time: ``after_substep(qpos_before, push_force)``
        runs after each (for an energy audit), while the push still acts."""
        force = self._pushes.get(tick, 0.0)
        xfrc = self.data.xfrc_applied
        if force:
            xfrc[self.torso_id, 0] += force
        for _ in range(self.substeps):
            before = self.data.qpos.copy()
            mujoco.mj_step(self.model, self.data)
            after_substep(before, force)
        if force:
            xfrc[self.torso_id, 0] -= force

    def reset_by_mujoco(self, ticks: int) -> bool:
        """True if MuJoCo reset an unstable state: the clock is behind ``ticks`` ticks after the reset."""
        return self.data.time < self.t0 + ticks * self.period - self._half_step

    def warned_bad_state(self) -> bool:
        """True if MuJoCo warned of a bad state (:data:`BAD_STATE_WARNINGS`) since the reset."""
        return any(self.data.warning[w].number for w in BAD_STATE_WARNINGS)

    @property
    def time(self) -> float:
        """s, the episode's clock."""
        return float(self.data.time)
