"""A walking episode stepped one control tick at a time: ``biped walk``'s loop, opened up.

:func:`biped.simulate` runs a whole episode in one call.  A viewer needs the
same episode one tick at a time, so that it can pace the ticks to the wall
clock, pause between them, let the user push the robot and start over.
:class:`LiveEpisode` is that loop body, with the same pieces in the same
order as :func:`biped.simulate`: the model built from the same
:class:`~biped.robot.spec.RobotSpec` with the slope as tilted gravity, the
initial condition, the controller's memory from
:class:`biped.control.controller.Controller`, simulate's own geometry vector
for the kernel, and per tick one call of the compiled
:func:`biped.sim.kernel.episode_tick` followed by ``control_period /
timestep`` physics steps with the torques held.  Left
alone, its states are bit for bit those of :func:`biped.simulate` for the same
gains and configuration (``tests/test_viewer.py``).

Unlike :func:`biped.simulate` it does not stop when the robot falls: the
controller's Robot Falling event switches every motor off (the FSM stays in
``FALLEN``) and the physics goes on, so the robot comes to rest on the floor
until :meth:`LiveEpisode.reset` starts the episode over.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from biped.control.config import ControllerConfig
from biped.control.modulation import Modulator
from biped.control.command import MAX_SPEED
from biped.control.controller import Controller, ControllerSnapshot, controller_params
from biped.control.events import fall_reason
from biped.control.fsm import FsmState, Phase
from biped.control.gains import Gains, load_gains
from biped.control.layout import PARAMS
from biped.control.tick import MEASUREMENT_SIZE
from biped.errors import check_finite_number
from biped.robot.spec import RobotSpec
from biped.sim import kernel
from biped.sim.config import SimConfig
from biped.sim.initial import InitialCondition
from biped.sim.limits import check_push_impulse
from biped.sim.runtime import EpisodeRuntime, world_model
from biped.sim.section import config_modulators, section_point
from biped.sim.state import SimState
from biped.sim.terrain import Terrain, check_terrain, flight_allowance, raise_fall_height
from biped.sim.simulate import kernel_geometry  # simulate's own, so the kernel sees the same robot

#: The model of a recorded walk (the viewer's replay): the runtime's, on the walk's slope in rad and terrain.
episode_model = world_model
_P_FALL_HEIGHT = PARAMS.at.fall_height
_P_MAX_AIRBORNE = PARAMS.at.max_airborne
#: The lowest target change_speed goes to (m/s): a command must stay above 0.
MIN_COMMAND = 0.05  # m/s


class LiveEpisode:
    """One episode of ``biped walk``, advanced by :meth:`tick`.

    Args:
      gains: the controller's parameters, or a name/path for :func:`load_gains`.
      spec: the robot (default ``RobotSpec()``).
      controller: the controller's fixed constants (default ``ControllerConfig()``).
      initial: the initial condition (default ``InitialCondition()``).
      slope_deg: ground slope in degrees, positive uphill (gravity is tilted).
      push: optional ``(time_s, impulse_Ns)`` on the torso COM along the
        ground, as in :func:`biped.simulate`: a constant force over the one
        control period that contains ``time_s``.
      modulators: optional :class:`~biped.control.modulation.Modulator` (or a
        sequence) adjusting the controller's parameters at support exchanges
        and ticks, called as :func:`biped.simulate` calls them; reset with
        the episode (a :meth:`rewind` keeps their current offsets).
      terrain: the ground's shape (:class:`~biped.sim.terrain.Terrain`), as
        in :func:`biped.simulate`; the viewer draws the model's ground boxes.

    Attributes:
      model, data: the MuJoCo model and data it steps (a viewer shows these).
      period: s, the control period.
      substeps: physics steps per tick.
      ticks: control ticks since the last reset.
      fall_time: s, when Robot Falling fired (None while standing).
      fall_reason: ``"torso fell"``, ``"left the ground"`` or ``"diverged"``.
      tick_qpos, tick_qvel: the state at the start of the last tick (as
        biped.simulate records it: a Trajectory's ``qpos[k]`` for tick k).
      memory: the controller's memory (ControllerSnapshot.to_array layout).

    Raises:
      BipedError: on bad arguments (as :func:`biped.simulate` would).
    """

    def __init__(
        self,
        gains: Gains | str,
        *,
        spec: RobotSpec | None = None,
        controller: ControllerConfig | None = None,
        initial: InitialCondition | None = None,
        slope_deg: float = 0.0,
        push: tuple[float, float] | None = None,
        modulators: Modulator | Sequence[Modulator] | None = None,
        terrain: Terrain | None = None,
    ):
        self.gains = load_gains(gains)
        self.spec = spec or RobotSpec()
        self.config = controller or ControllerConfig()
        hooks = config_modulators(self.config, self.spec, modulators)  # as biped.simulate chains them
        self.speed = hooks.speed  # [controller] speed (None: no command)
        self._command0 = None if self.speed is None else self.speed.command  # what reset() starts over with
        self.start_phase = hooks.start_phase  # [controller] start_phase (None: off)
        self.modulator = hooks.chain
        self.initial = initial or InitialCondition()
        self.push = None if push is None else (check_finite_number(push[0], "push time"), check_push_impulse(push[1], "push impulse"))
        self.terrain = check_terrain(terrain)
        self.world = EpisodeRuntime(self.spec, self.config, slope_deg=slope_deg, terrain=self.terrain, shared=False)
        self.slope_deg = self.world.slope_deg
        self.substeps, self.period = self.world.substeps, self.world.period
        self.model, self.data, self.physics = self.world.model, self.world.data, self.world.physics
        hooks.bind(self.data)  # as biped.simulate binds them
        slope = self.world.slope
        self._params0 = np.array(controller_params(self.gains, self.config, self.spec), dtype=float)
        self._params0[_P_MAX_AIRBORNE] += flight_allowance(self.terrain, self.spec.gravity)  # as biped.simulate
        self._params0.flags.writeable = False
        self._params = self._params0.copy()
        self._geo = kernel_geometry(self.physics, self.spec, slope)
        self._meas = np.zeros(MEASUREMENT_SIZE)
        self._rec = np.zeros((1, kernel.RECORD_SIZE))  # the kernel records one row per tick; the viewer keeps none
        self.tick_qpos = np.zeros(self.model.nq)
        self.tick_qvel = np.zeros(self.model.nv)
        self.memory = np.zeros(0)
        self.reset()

    @classmethod
    def from_config(cls, gains: Gains | str, sim: SimConfig) -> "LiveEpisode":
        """The episode ``biped walk --gains GAINS --config F.toml`` simulates (without its duration)."""
        return cls(
            gains,
            spec=sim.robot,
            controller=sim.controller,
            initial=sim.initial,
            slope_deg=sim.episode.slope_deg,
            push=sim.episode.push,
            terrain=sim.terrain,
        )

    def reset(self) -> None:
        """Starts the episode over: the initial condition, and the controller as new."""
        self.world.reset(self.initial)
        if self.push is not None:
            self.world.schedule_push(*self.push)
        controller = Controller(self.gains, config=self.config, spec=self.spec)
        controller.reset(FsmState(support=self.initial.support, phase=Phase.BALANCE))
        self.memory = np.array(controller.snapshot().to_array(), dtype=float)
        self._start_x = self.physics.measure().leg_state(self.initial.support).ankle_x
        self.tick_qpos[:], self.tick_qvel[:] = self.data.qpos, self.data.qvel
        self.ticks = 0
        self._exchanged = False
        if self.speed is not None:  # the command as given, not as the keys changed it
            self.speed.command = self._command0
        if self.modulator is not None:
            self._params[:] = self._params0
            self.modulator.reset(self._params0)
        self._ground_fall_height()
        self.fall_time: float | None = None
        self.fall_reason: str | None = None

    @property
    def time(self) -> float:
        """s, the simulated time."""
        return float(self.data.time)

    @property
    def controller(self) -> ControllerSnapshot:
        """The controller's memory, named."""
        return ControllerSnapshot.from_array(self.memory)

    @property
    def steps(self) -> int:
        """Support exchanges since the start."""
        return self.controller.state.steps

    @property
    def distance(self) -> float:
        """m, how far the support ankle has moved forward since the start (as in the walk summary)."""
        support = self.controller.state.support
        return self.physics.measure().leg_state(support).ankle_x - self._start_x

    @property
    def commanded_speed(self) -> float | None:
        """m/s, the command the laws see now (rate-limited), or None without a commanded speed."""
        return None if self.speed is None else self.speed.command.at(self.time)

    @property
    def measured_speed(self) -> float | None:
        """m/s, the last stride's speed as the speed tracking measured it, or None before one (or without a command)."""
        return self.speed.steps[-1][1] if self.speed is not None and self.speed.steps else None

    def change_speed(self, delta: float) -> float | None:
        """Changes the commanded speed's target by ``delta`` m/s from now on (kept within (0, MAX_SPEED]);
        the laws see it rate-limited.  Returns the new target, or None without a commanded speed."""
        if self.speed is None:
            return None
        command = self.speed.command
        target = min(MAX_SPEED, max(MIN_COMMAND, round(command.target(self.time) + delta, 6)))
        self.speed.command = command.changed(self.time, target)
        return target

    @property
    def diverged(self) -> bool:
        return self.fall_reason == "diverged"

    def rewind(self, ticks: int, memory: np.ndarray) -> None:
        """Goes back to tick ``ticks``, whose physics state is already in ``data``.

        Args:
          ticks: the tick count at that state.
          memory: the controller's memory then (``memory`` as it was after that tick).
        """
        self.memory[:] = memory
        self.ticks = int(ticks)
        self._ground_fall_height()
        if self.fall_time is not None and self.fall_time >= self.time:
            self.fall_time = self.fall_reason = None

    def tick(self) -> None:
        """One control tick: measure, control, then ``substeps`` physics steps.

        Does nothing once the simulation has diverged (until :meth:`reset`).
        """
        if self.diverged:
            return
        data = self.data
        start = data.time
        self.tick_qpos[:], self.tick_qvel[:] = data.qpos, data.qvel
        if self._exchanged and self.terrain is not None:
            self._ground_fall_height()
        if self.modulator is not None:
            if self._exchanged:  # the Poincaré section, as biped.simulate captures it
                section = section_point(SimState.capture(data, self.controller), self._ground)
                self.modulator.at_exchange(section, self._params)
            self.modulator.at_tick(self.ticks, float(start), self._params)
        status = kernel.episode_tick(
            data.qpos, data.qvel, data.sensordata, start, self.memory, self._params, self._geo,
            self._meas, self._rec, 0, data.ctrl,
        )  # fmt: skip
        if status & kernel.DIVERGED:
            self._fell("diverged", start)
            return
        self._exchanged = bool(status & kernel.EXCHANGED)
        if status & kernel.FELL and self.fall_time is None:
            self._fell(fall_reason(self.controller.airborne_time, self._params[_P_MAX_AIRBORNE]), start)
        self.world.step(self.ticks)  # the push, if any, adds to whatever the user applies with the mouse
        self.ticks += 1
        # MuJoCo resets the data (time back to 0) when the state turns bad.
        if data.time < start + 0.5 * self.spec.timestep:
            self._fell("diverged", start)

    def _ground_fall_height(self) -> None:
        """On uneven ground, the floor's height under the support foot (``_ground``, m; 0 on the plane)
        and Robot Falling's threshold above it (as biped.simulate)."""
        self._ground = raise_fall_height(self._params, self._params0[_P_FALL_HEIGHT], self.terrain, self.physics,
                                         self.memory)  # fmt: skip

    def _fell(self, reason: str, time: float) -> None:
        """Robot Falling fired (or the state went bad) on the tick that started at ``time`` s."""
        if self.fall_time is None or reason == "diverged":
            self.fall_time, self.fall_reason = float(time), reason
