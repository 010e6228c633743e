r"""``biped/PassiveBipedResidual-v0``: a gain set's controller walks, the agent adds bounded residual torques.

Learning to walk from scratch at the torque level (``biped/PassiveBiped-v0``)
is hard: PPO with Stable-Baselines3's defaults learns nothing useful there in
100k steps.  Here the paper's controller, with a gain set that walks
(default ``robust``), drives the robot exactly as :func:`biped.simulate`
does, and the agent's action is added to its torques, bounded to a fraction
of each motor's limit.  A policy starts from a walking gait and only has to
improve on it: walk farther, faster, more cheaply, or survive pushes.  With a
zero action every step reproduces :func:`biped.simulate` of that gain set bit
for bit (``tests/test_envs_residual.py``).

Everything not said here is as in ``biped/PassiveBiped-v0``
(:mod:`biped.envs.torque`): the step (one 3 ms control tick), the slope and
the push of ``sim.episode``, the termination (the paper's Robot Falling, or
a diverging simulation), the truncation, the seeded reset noise, the
rendering, exact copies, no step after the episode's end.

## Step

At every step the controller (:func:`biped.control.tick.control_tick`, the
same tick that :func:`biped.simulate` runs compiled) has already read the
current measurement and commanded its torques ``u`` (in the observation).
The applied torques are ``clip(u + r, -limit, limit)``, where ``r`` is the
action clipped to ``+-residual_fraction * limit``; then the physics advances
one control period and the controller reads the new measurement.  A gain
set with step-to-step feedback (``[controller] step_feedback``, e.g.
``robust-step``) has it applied as :func:`biped.simulate` applies it: its
parameters move at the first tick after every support exchange
(:mod:`biped.control.step_feedback`).  So do a commanded speed
(``[controller] speed``, e.g. ``cruise``: :mod:`biped.control.speed`) and a
start phase (``[controller] start_phase``, e.g. ``robust-start``:
:mod:`biped.control.start_phase`).

## Action Space

``Box(-bound, bound, (4,), float64)``: the residual torques in N m, in
MuJoCo's ``ctrl`` order, ``bound = residual_fraction * limit`` (with the
default 0.25: 10 N m at the hips, 5 N m at the ankles).  A residual beyond its
bound is clipped to it.  With ``normalize_action=True`` the action is
``Box(-1, 1, (4,))``, each entry a fraction of its bound.

| Num | Action | Min | Max | Unit |
| --- | --- | --- | --- | --- |
| 0 | right hip residual torque, flexion positive | -residual_fraction * hip_torque_limit (-10) | 10 | N m |
| 1 | right ankle residual torque, plantarflexion positive | -residual_fraction * ankle_torque_limit (-5) | 5 | N m |
| 2 | left hip residual torque | -10 | 10 | N m |
| 3 | left ankle residual torque | -5 | 5 | N m |

## Observation Space

``Box(-inf, inf, (28,), float64)`` (float32 with ``dtype="float32"``): the
22 measurements of ``biped/PassiveBiped-v0`` (entries 0-21, the same table),
then what the controller decided from them:

| Num | Name | Unit | Meaning |
| --- | --- | --- | --- |
| 22 | `command_hip_right` | N m | the controller's right hip torque for this step |
| 23 | `command_ankle_right` | N m | its right ankle torque |
| 24 | `command_hip_left` | N m | its left hip torque |
| 25 | `command_ankle_left` | N m | its left ankle torque |
| 26 | `support` | - | the support leg of the controller's FSM: 0 right, 1 left |
| 27 | `phase` | - | its phase: 0 loading, 1 balance, 2 release, 3 fallen |

## Rewards

``reward = reward_forward + reward_survive + reward_ctrl``, as in
``biped/PassiveBiped-v0`` except that ``reward_ctrl = -ctrl_cost_weight *
sum_i (r_i / limit_i)^2`` charges the agent's residual only (relative to each
motor's limit), not the controller's torques: a zero action costs nothing.

## Arguments

| Argument | Default | Meaning |
| --- | --- | --- |
| `gains` | `"robust"` | the controller's gain set: a shipped name, a JSON file or a `Gains` |
| `sim` | from the gain set | robot, controller constants, initial condition, episode; default the gain set's settings (as `biped.simulate` takes them) with `EpisodeConfig()` |
| `residual_fraction` | 0.25 | the residual's bound, a fraction of each motor's limit, in (0, 2] |
| `max_episode_duration` | `sim.episode.duration` (5.5) | s of simulated time before truncation |
| `forward_reward_weight` | 1.0 | weight of the torso COM's speed, per m/s (each weight within ±1e6) |
| `healthy_reward` | 1.0 | reward of each step that does not end in a fall |
| `ctrl_cost_weight` | 0.1 | weight of the summed squared relative residuals |
| `reset_noise_scale` | 0.005 | half-width of the uniform noise on the initial condition (m/s, rad; at most 1) |
| `normalize_action` | False | action in [-1, 1], a fraction of each residual's bound |
| `dtype` | `"float64"` | `"float32"` for float32 action and observation Boxes |
| `render_mode` | None | None or `"rgb_array"` |
| `width`, `height` | 640, 360 | rendered image size, pixels (at most 960 x 540) |

## Version History

* v0: the paper's controller with a shipped gain set plus bounded residual
  torques; 28 observations (the 22 measurements, the controller's command,
  support and phase).
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np
from gymnasium import spaces

from biped.control import tick as T
from biped.control.config import ControllerConfig
from biped.control.controller import Controller, ControllerSnapshot
from biped.control.fsm import FsmState, Phase
from biped.control.gains import Gains, GainSet, load_gain_set
from biped.control.layout import PARAMS, STATE
from biped.errors import BipedError, check_finite_number
from biped.envs.torque import ACTION, DEFAULT_RESET_NOISE_SCALE, ObservationEntry, PassiveBipedEnv
from biped.robot.spec import RobotSpec
from biped.sim.config import SimConfig
from biped.sim.initial import InitialCondition
from biped.sim.section import config_modulators, section_point
from biped.sim.state import SimState
from biped.sim.terrain import flight_allowance, raise_fall_height

DEFAULT_GAINS = "robust"  # walks 60 s at about 0.67 m/s (biped/gains/robust.json)
DEFAULT_RESIDUAL_FRACTION = 0.25  # of each motor's limit: 10 N m at the hips, 5 N m at the ankles
MAX_RESIDUAL_FRACTION = 2.0  # the residual can at most turn the controller's torque around

#: The entries after the 22 measurements.
EXTRA_OBSERVATION: tuple[ObservationEntry, ...] = (
    ObservationEntry("command_hip_right", "N m", "the controller's right hip torque for this step"),
    ObservationEntry("command_ankle_right", "N m", "its right ankle torque"),
    ObservationEntry("command_hip_left", "N m", "its left hip torque"),
    ObservationEntry("command_ankle_left", "N m", "its left ankle torque"),
    ObservationEntry("support", "-", "the support leg of the controller's FSM: 0 right, 1 left"),
    ObservationEntry("phase", "-", "its phase: 0 loading, 1 balance, 2 release, 3 fallen"),
)
_S = STATE.at
_P = PARAMS.at


def _gain_set_sim(gain_set) -> SimConfig:
    """The SimConfig a gain set walks in: its settings where it has them, else the defaults (as biped.simulate)."""
    settings, source = gain_set.settings, gain_set.source
    return SimConfig(
        robot=RobotSpec.from_mapping(settings.get("robot", {}), source=f"the robot of {source}"),
        controller=ControllerConfig.from_mapping(settings.get("controller", {}), source=f"the controller of {source}"),
        initial=InitialCondition.from_mapping(settings.get("initial", {}), source=f"the initial condition of {source}"),
    )


class PassiveBipedResidualEnv(PassiveBipedEnv):
    """A gain set's controller walks; the agent adds bounded residual torques (see the module docstring).

    Args:
      sim: as ``PassiveBipedEnv``'s; default the gain set's settings.
      gains: the controller's gain set (a shipped name, a JSON file, or
        :class:`~biped.control.gains.Gains`), default ``"robust"``.
      residual_fraction: the residual's bound as a fraction of each motor's
        limit, in (0, 2].
      **kwargs: the other arguments of
        :class:`~biped.envs.torque.PassiveBipedEnv` (``max_episode_duration``,
        the reward weights, ``reset_noise_scale``, ``normalize_action``,
        ``dtype``, ``render_mode``, ``width``, ``height``).

    Raises:
      BipedError: on a bad argument or an unknown gain set.
    """

    _ID = "PassiveBipedResidual-v0"
    _ACTION_WHAT = "residual torques (N m)"

    def __init__(
        self,
        sim: SimConfig | None = None,
        *,
        gains: str | os.PathLike | Gains | GainSet = DEFAULT_GAINS,
        residual_fraction: float = DEFAULT_RESIDUAL_FRACTION,
        max_episode_duration: float | None = None,
        forward_reward_weight: float = 1.0,
        healthy_reward: float = 1.0,
        ctrl_cost_weight: float = 0.1,
        reset_noise_scale: float = DEFAULT_RESET_NOISE_SCALE,
        normalize_action: bool = False,
        dtype: str = "float64",
        render_mode: str | None = None,
        width: int = 640,
        height: int = 360,
    ):
        if not isinstance(gains, (str, os.PathLike, Gains, GainSet)):
            raise BipedError(f"gains must be a gain set's name, a JSON file's path or a biped.Gains, got {type(gains).__name__}")
        gain_set = load_gain_set(gains)
        fraction = check_finite_number(residual_fraction, "residual_fraction")
        if not 0 < fraction <= MAX_RESIDUAL_FRACTION:
            raise BipedError(f"residual_fraction must be in (0, {MAX_RESIDUAL_FRACTION:g}] (of each motor's limit), got {fraction:g}")
        self.gains, self.residual_fraction = gain_set.gains, fraction
        super().__init__(
            sim if sim is not None else _gain_set_sim(gain_set),
            max_episode_duration=max_episode_duration,
            forward_reward_weight=forward_reward_weight,
            healthy_reward=healthy_reward,
            ctrl_cost_weight=ctrl_cost_weight,
            reset_noise_scale=reset_noise_scale,
            normalize_action=normalize_action,
            dtype=dtype,
            render_mode=render_mode,
            width=width,
            height=height,
        )
        self._controller = Controller(self.gains, config=self.sim.controller, spec=self.sim.robot)
        self._params = np.array(self._controller.params, dtype=np.float64)
        # Robot Falling as biped.simulate applies it on uneven ground: a foot may fall off an edge first
        self._params[_P.max_airborne] += flight_allowance(self._world.terrain, self.sim.robot.gravity)
        self._params0 = self._params.copy()
        self._params0.flags.writeable = False
        # [controller] step_feedback, speed and start_phase, chained and called as biped.simulate chains and
        # calls them (None: no call, bit for bit)
        self._hooks = config_modulators(self.sim.controller, self.sim.robot)
        self._modulator = self._hooks.chain
        self._steps_seen = 0.0
        self._ground = 0.0  # m, the floor under the support ankle at the last support exchange
        self._memory = np.zeros(STATE.size)
        self._command = np.zeros(len(ACTION))  # N m, the controller's torques for the coming step

    # --- what the subclass changes ---------------------------------------------------------
    def _action_box(self) -> spaces.Box:
        if self.normalize_action:
            return spaces.Box(-1.0, 1.0, shape=(len(ACTION),), dtype=self.dtype)
        bound = (self.residual_fraction * self._limits).astype(self.dtype)
        return spaces.Box(-bound, bound, dtype=self.dtype)

    def _torques(self, action: np.ndarray) -> tuple[np.ndarray, float]:
        bound = self.residual_fraction * self._limits
        residual = np.clip(action, -1.0, 1.0) * bound if self.normalize_action else np.clip(action, -bound, bound)
        torques = np.clip(self._command + residual, -self._limits, self._limits)
        relative = residual * self._inverse_limits
        return torques, float(relative @ relative)

    def _extra_entries(self) -> tuple[ObservationEntry, ...]:
        return EXTRA_OBSERVATION

    def _extra_observation(self) -> list[float]:
        return [*self._command, self._memory[_S.support], self._memory[_S.phase]]

    def _after_reset(self) -> None:
        """The controller starts balanced on the initial support foot, as in biped.simulate, and decides."""
        self._controller.reset(FsmState(support=self.sim.initial.support, phase=Phase.BALANCE))
        self._memory = np.array(self._controller.memory, dtype=np.float64)
        self._params[:] = self._params0
        self._steps_seen = self._memory[_S.steps]
        self._ground = self._ground_fall_height()
        if self._modulator is not None:
            self._modulator.reset(self._params0)
        self._decide()

    def _after_step(self, over: bool) -> None:
        self._decide()

    def _decide(self) -> None:
        """The controller's tick on the current measurement: its torques for the next step."""
        exchanged = self._memory[_S.steps] != self._steps_seen  # the first tick after a support exchange
        if exchanged:
            self._steps_seen = self._memory[_S.steps]
            self._ground = self._ground_fall_height()
        if self._modulator is not None:
            self._hooks.bind(self.data)  # what they read of the state: this episode's MjData (a copied env has its own)
            if exchanged:
                state = SimState.capture(self.data, ControllerSnapshot.from_array(self._memory))
                self._modulator.at_exchange(section_point(state, self._ground), self._params)
            self._modulator.at_tick(self._tick, float(self.data.time), self._params)
        self._command = np.array(T.control_tick(self._observation, self._memory, self._params), dtype=np.float64)

    def _ground_fall_height(self) -> float:
        """The controller's Robot Falling threshold raised by the floor under the support ankle, as biped.simulate
        raises it (:func:`biped.sim.terrain.raise_fall_height`); returns that floor's height (m, 0 on the plane)."""
        return raise_fall_height(self._params, self._params0[_P.fall_height], self._world.terrain, self.physics,
                                 self._memory)  # fmt: skip

    def _info(self, fall_reason: str | None) -> dict[str, Any]:
        return {**super()._info(fall_reason), "steps": int(self._memory[_S.steps])}
