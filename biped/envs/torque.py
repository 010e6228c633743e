r"""``biped/PassiveBiped-v0``: the robot at the torque level, one step per control tick.

The environment is the robot that :func:`biped.simulate` walks, with the
paper's controller taken out: the agent plays the controller.  Every step it
reads what the controller reads and sets what the controller sets, at the
controller's rate, so a policy trained here could replace the finite-state
machine one for one, and the paper's controller itself, fed this
environment's observations, reproduces :func:`biped.simulate` bit for bit
(``tests/test_envs_torque.py``).  The conventions follow Gymnasium's MuJoCo
environments (Walker2d-v5): a float64 observation Box, the reward as a sum of
terms each reported in ``info`` as ``reward_<name>``, a seeded reset noise.

## Step

One step is one control period (the paper's Ts, ``ControllerConfig
.control_period``, 3 ms): the action's torques are written to the motors and
held over ``Ts / RobotSpec.timestep`` (3) MuJoCo steps, as
:func:`biped.simulate` does.  The slope of ``sim.episode`` tilts gravity, and
its push (if any) acts on the torso over the one tick that contains its time,
both exactly as in :func:`biped.simulate`.

## Action Space

``Box(-limit, limit, (4,), float64)``, the motor torques in N m, in MuJoCo's
``ctrl`` order, with the limits of the robot's motors (``RobotSpec``).  A
torque beyond its limit is clipped to it, as the motors clip (``info
["torques"]`` holds the applied ones).  The knees have no motors.

| Num | Action | Min | Max | Unit |
| --- | --- | --- | --- | --- |
| 0 | right hip torque, flexion (thigh forward) positive | -hip_torque_limit (-40) | hip_torque_limit (40) | N m |
| 1 | right ankle torque, plantarflexion (toe down) positive | -ankle_torque_limit (-20) | ankle_torque_limit (20) | N m |
| 2 | left hip torque | -40 | 40 | N m |
| 3 | left ankle torque | -20 | 20 | N m |

With ``normalize_action=True`` the action is ``Box(-1, 1, (4,))`` instead,
each entry the torque as a fraction of its motor's limit (an entry beyond
[-1, 1] is clipped), which is what most RL libraries expect.  By default
the torques are in N m, what the controller's laws produce, so a policy and
the paper's laws speak the same units.  With ``dtype="float32"`` both the
action and the observation Box are float32 (the physics stays float64; an
observation is rounded to float32 when returned).

An action must be 4 finite real numbers: a wrong shape, a NaN, an infinity,
a complex number or a string is a :class:`~biped.errors.BipedError`, never
silently truncated.

## Observation Space

``Box(-inf, inf, (22,), float64)`` (float32 with ``dtype="float32"``): the 22 measurements the paper's
controller reads at a tick (``biped.control.layout.MEASUREMENT``
layout, from :meth:`biped.robot.physics.Physics.measure`), nothing more.
Angles are those of ``biped.robot.physics``: "vertical" is the direction of
gravity (so the measurements do not change with the slope), "forward" the
walking direction along the ground.  Rates are time derivatives of the angles;
contact forces are the normal forces on the foot's heel and toe contact
spheres during the last physics step.

| Num | Name | Unit | Meaning |
| --- | --- | --- | --- |
| 0 | `torso_pitch` | rad | torso's forward lean from the vertical |
| 1 | `com_z` | m | torso centre of mass above the ground |
| 2 | `thigh_right` | rad | right thigh's angle from the vertical, knee forward positive |
| 3 | `thigh_rate_right` | rad/s | its rate |
| 4 | `knee_right` | rad | right knee flexion (0 at the kneecap) |
| 5 | `foot_right` | rad | right foot's pitch against the ground, toe down positive |
| 6 | `leg_right` | rad | lean of the right ankle-to-hip line from the vertical, hip forward positive |
| 7 | `leg_rate_right` | rad/s | its rate |
| 8 | `ankle_right` | rad | right ankle angle, plantarflexion positive |
| 9 | `ankle_rate_right` | rad/s | its rate |
| 10 | `heel_force_right` | N | normal contact force on the right heel |
| 11 | `toe_force_right` | N | normal contact force on the right toe |
| 12 | `thigh_left` | rad | left thigh's angle from the vertical, knee forward positive |
| 13 | `thigh_rate_left` | rad/s | its rate |
| 14 | `knee_left` | rad | left knee flexion (0 at the kneecap) |
| 15 | `foot_left` | rad | left foot's pitch against the ground, toe down positive |
| 16 | `leg_left` | rad | lean of the left ankle-to-hip line from the vertical, hip forward positive |
| 17 | `leg_rate_left` | rad/s | its rate |
| 18 | `ankle_left` | rad | left ankle angle, plantarflexion positive |
| 19 | `ankle_rate_left` | rad/s | its rate |
| 20 | `heel_force_left` | N | normal contact force on the left heel |
| 21 | `toe_force_left` | N | normal contact force on the left toe |

The controller also remembers things (its FSM state, filtered forces and
integrals); the observation does not include them, as it includes nothing the
controller does not measure.  ``info`` adds the torso COM's x position and
speed (the reward's), the time and the airborne time.

## Rewards

``reward = reward_forward + reward_survive + reward_ctrl``, per step:

- ``reward_forward = forward_reward_weight * (x_after - x_before) / Ts``: the
  torso COM's progress along the ground during the step, in m/s (weight 1 by
  default, as Walker2d's).
- ``reward_survive = healthy_reward`` (1 by default) on every step that does
  not end in a fall, 0 on the one that does (Walker2d-v5's rule).
- ``reward_ctrl = -ctrl_cost_weight * sum_i (tau_i / limit_i)^2`` over the
  four applied torques, each relative to its motor's limit, so hips and ankles
  cost the same at their limits (at most 4 ``ctrl_cost_weight`` per step;
  weight 0.1 by default).  Walker2d's cost on raw actions would charge a hip
  four times an ankle here.

## Episode End

*Termination* is the paper's Robot Falling, the same test with the same
constants as the controller's (:meth:`biped.task.GaitTask.terminated`):
the torso COM below ``ControllerConfig.fall_height_fraction`` of its standing
height (on ``sim.terrain``'s uneven ground, above the floor under the torso
COM), or both feet off the ground (heel and toe forces summed not above
``contact_threshold``) for longer than ``max_airborne_time`` (on uneven ground
plus the free-fall time over its tallest edge, as every episode runtime
allows: :func:`biped.sim.terrain.flight_allowance`); or a diverging
simulation (MuJoCo reset a bad state, as :func:`biped.simulate` detects it),
whose step returns the last sound observation.  ``info["fall_reason"]`` says
which: ``"torso fell"``, ``"left the ground"`` or ``"diverged"`` (``None``
while standing).

*Truncation* after ``max_episode_duration`` seconds (default
``sim.episode.duration``, the paper's T_e = 5.5 s: 1833 steps).

After the step that terminates or truncates, the episode is over: the
unwrapped env pays no further reward, because a further ``step`` raises
``gymnasium.error.ResetNeeded`` until ``reset()`` (as does a ``step``
before the first ``reset``).  Gymnasium's vector envs reset it themselves.

## Arguments

| Argument | Default | Meaning |
| --- | --- | --- |
| `sim` | `SimConfig()` | robot, controller constants, initial condition, episode (slope, push) |
| `max_episode_duration` | `sim.episode.duration` (5.5) | s of simulated time before truncation |
| `forward_reward_weight` | 1.0 | weight of the torso COM's speed, per m/s (each weight within ±1e6) |
| `healthy_reward` | 1.0 | reward of each step that does not end in a fall |
| `ctrl_cost_weight` | 0.1 | weight of the summed squared relative torques |
| `reset_noise_scale` | 0.005 | half-width of the uniform noise on the initial condition (m/s, rad; at most 1) |
| `normalize_action` | False | action in [-1, 1], a fraction of each motor's limit |
| `dtype` | `"float64"` | `"float32"` for float32 action and observation Boxes |
| `render_mode` | None | None or `"rgb_array"` |
| `width`, `height` | 640, 360 | rendered image size, pixels (at most 960 x 540) |

``reset`` takes ``seed`` and no ``options`` (None or an empty dict; anything
else is a BipedError).

## Copying and pickling

``copy.deepcopy`` and ``pickle`` copy the whole state (MuJoCo's data, the
step count, the RNG), so a copy made mid-episode steps exactly as the
original, bit for bit (``tests/test_envs_api.py``); its renderer is made
anew on its first ``render``.

## Starting State

:func:`biped.sim.initial.apply_initial_condition` with ``sim.initial`` (the
paper's 0.75 m/s, right foot flat on the ground).  With
``reset_noise_scale > 0`` each field of the initial condition gets uniform
noise in ``[-reset_noise_scale, reset_noise_scale]`` in its own unit: the
speed in m/s, the support leg's lean, the torso's pitch, the swing thigh's
angle and the swing knee in rad (default 0.005: 5 mm/s and 0.3 degrees).  The
noise perturbs the posture, not raw ``qpos`` as Walker2d does, so the support
foot still stands flat on the ground without penetration.  The noise comes
from ``reset(seed=...)``, so the same seed and the same actions give
bit-identical observations.

## Rendering

``render_mode="rgb_array"`` renders offscreen from a camera that tracks the
torso from the side (``width`` x ``height`` pixels, at most 960 x 540, the
model's offscreen buffer) through :class:`biped.robot.gl.Renderer`: with
``MUJOCO_GL`` unset on a headless machine it finds EGL or OSMesa itself, and
where no OpenGL works ``render`` raises one :class:`~biped.errors.BipedError`
naming the fix (every later ``render`` the same, at once), never aborting
the interpreter.  Nothing else needs rendering.

## Version History

* v0: the torque-level robot of the paper (22 measurements in, 4 torques out);
  ``normalize_action`` and ``dtype`` options; exact copies; no reward after
  the episode's end.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, NamedTuple

import gymnasium
import mujoco
import numpy as np
from gymnasium import spaces
from gymnasium.error import ResetNeeded

from biped.control.layout import LEG, MEASUREMENT
from biped.control.controller import measurement_vector
from biped.errors import BipedError, check_finite_number
from biped.robot import gl
from biped.robot.mujoco_messages import collect_warnings
from biped.robot.physics import Measurement
from biped.sim.config import SimConfig
from biped.sim.limits import episode_ticks
from biped.sim.runtime import EpisodeRuntime, check_slope, control_substeps
from biped.task import GaitTask


M, L = MEASUREMENT.at, LEG.at


class ObservationEntry(NamedTuple):
    """One entry of the observation vector: its name, unit and meaning."""

    name: str
    unit: str
    meaning: str


def _leg_entries(side: str) -> list[ObservationEntry]:
    entries = {
        L.thigh: (f"thigh_{side}", "rad", f"{side} thigh's angle from the vertical, knee forward positive"),
        L.thigh_rate: (f"thigh_rate_{side}", "rad/s", "its rate"),
        L.knee: (f"knee_{side}", "rad", f"{side} knee flexion (0 at the kneecap)"),
        L.foot: (f"foot_{side}", "rad", f"{side} foot's pitch against the ground, toe down positive"),
        L.leg: (f"leg_{side}", "rad", f"lean of the {side} ankle-to-hip line from the vertical, hip forward positive"),
        L.leg_rate: (f"leg_rate_{side}", "rad/s", "its rate"),
        L.ankle: (f"ankle_{side}", "rad", f"{side} ankle angle, plantarflexion positive"),
        L.ankle_rate: (f"ankle_rate_{side}", "rad/s", "its rate"),
        L.heel_force: (f"heel_force_{side}", "N", f"normal contact force on the {side} heel"),
        L.toe_force: (f"toe_force_{side}", "N", f"normal contact force on the {side} toe"),
    }
    return [ObservationEntry(*entries[k]) for k in sorted(entries)]


#: The observation vector, entry by entry, in the controller's layout (biped.control.layout.MEASUREMENT).
OBSERVATION: tuple[ObservationEntry, ...] = (
    ObservationEntry("torso_pitch", "rad", "torso's forward lean from the vertical"),
    ObservationEntry("com_z", "m", "torso centre of mass above the ground"),
    *_leg_entries("right"),
    *_leg_entries("left"),
)
# The observation is the measurement up to the torso rate, which the controller's layout appends after the
# legs (MEASUREMENT's last field; the torso damping's input): the observation space stays as it was.
assert len(OBSERVATION) == MEASUREMENT.size - 1 == M.torso_rate
assert OBSERVATION[M.com_z].name == "com_z" and OBSERVATION[M.left].name == "thigh_left"

#: The action vector: (name, RobotSpec field of its limit), in ``ctrl`` order.
ACTION: tuple[tuple[str, str], ...] = (
    ("hip_right", "hip_torque_limit"),
    ("ankle_right", "ankle_torque_limit"),
    ("hip_left", "hip_torque_limit"),
    ("ankle_left", "ankle_torque_limit"),
)

DEFAULT_RESET_NOISE_SCALE = 5e-3  # m/s for the speed, rad for the angles (Walker2d's value)
#: The largest reset_noise_scale (m/s for the speed, rad for the angles), 200 times Walker2d's: a start's
#: angles are within +-pi rad and its speed within +-5 m/s (biped.sim.initial), so a wider noise mostly
#: draws starts that reset() refuses (and past about 9e307 NumPy's uniform draw itself overflows).
MAX_RESET_NOISE_SCALE = 1.0
#: The largest |weight| of a reward term: a reward term is a few units per step (m/s, 1, a summed squared
#: fraction of the motor limits up to 4), so a million times another is past any use, while a weight near
#: 1e308 made every reward -inf or inf.
MAX_REWARD_WEIGHT = 1e6
#: The most steps an episode may have: what an int64 step counter holds (a max_episode_duration of
#: 1e308 s had an infinite number of steps, an OverflowError).
MAX_EPISODE_STEPS = 2**63 - 1
#: The dtypes the spaces may have (the ``dtype`` argument).
DTYPES = {"float64": np.float64, "float32": np.float32}
# The noisy fields of InitialCondition (speed in m/s, the rest in rad).
_NOISY_FIELDS = ("speed", "support_lean", "torso_pitch", "swing_thigh", "swing_knee")
# The model's offscreen buffer (biped.robot.mjcf: <global offwidth offheight>), pixels.
MAX_RENDER_SIZE = (960, 540)
# The side camera: distance (m) and elevation (degrees) from the torso it tracks.
_CAMERA_DISTANCE, _CAMERA_ELEVATION = 2.2, -10.0


def checked_action(action: Any, size: int, what: str) -> np.ndarray:
    """``action`` as a float64 vector of ``size`` finite real numbers, or BipedError.

    Args:
      action: what the agent passed to ``step``.
      size: the number of entries.
      what: what the entries are, for the message ("motor torques (N m)").

    Raises:
      BipedError: for a wrong shape, a complex number, a string, a NaN or an
        infinity (never truncated silently).
    """
    if np.iscomplexobj(action):
        raise BipedError(f"the action must be {size} real {what}, got complex values {np.asarray(action).tolist()}")
    if np.ma.isMaskedArray(action) and np.ma.is_masked(action):  # np.asarray would take the masked entries' data
        raise BipedError(f"the action must be {size} real {what}, got a masked array with masked entries")
    kind = np.asarray(action).dtype.kind if isinstance(action, (np.ndarray, list, tuple)) else ""
    if kind in ("U", "S", "O", "b"):  # "1" parses as a float, True as 1.0: text, objects or flags are not numbers
        raise BipedError(f"the action must be {size} real {what}, got {ascii(action)[:120]}")
    try:
        values = np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError, OverflowError):
        raise BipedError(f"the action must be {size} real {what}, got {ascii(action)[:120]}") from None
    if values.shape != (size,):
        raise BipedError(f"the action must be the {size} {what}, got shape {values.shape}")
    if not np.all(np.isfinite(values)):
        raise BipedError(f"the action's {what} must be finite, got {values.tolist()}")
    return values


def checked_dtype(dtype: Any) -> type:
    """The numpy scalar type of a ``dtype`` argument ("float64", "float32", np.float32 or its np.dtype), or BipedError."""
    try:
        key = np.dtype(dtype).name if isinstance(dtype, np.dtype) or (isinstance(dtype, type) and issubclass(dtype, np.generic)) else dtype
    except TypeError:
        key = None
    if not isinstance(key, str) or key not in DTYPES:
        raise BipedError(f"dtype must be one of {', '.join(DTYPES)}, got {ascii(dtype)}")
    return DTYPES[key]


def checked_reset_options(options: Any, env_id: str) -> None:
    """Refuses reset options: None or an empty dict only (BipedError otherwise)."""
    if options is None:
        return
    if not isinstance(options, dict):
        raise BipedError(f"reset options must be a dict or None, got {ascii(options)[:80]} ({type(options).__name__})")
    if options:
        raise BipedError(f"{env_id} takes no reset options, got {sorted(map(str, options))}")


class PassiveBipedEnv(gymnasium.Env[np.ndarray, np.ndarray]):
    """The passivity-based biped at the torque level (see the module docstring).

    Args:
      sim: the robot, the controller's constants (its control period, fall
        test and contact threshold), the initial condition and the episode
        (duration, slope, push); default ``SimConfig()``, the paper's.  Its
        ``perturbations`` must be empty (they belong to the gains task).
      max_episode_duration: truncate after this many seconds of simulated
        time (default ``sim.episode.duration``, 5.5 s).
      forward_reward_weight: weight of the torso COM's speed, per m/s.
      healthy_reward: reward for each step without a fall.
      ctrl_cost_weight: weight of the summed squared relative torques.
      reset_noise_scale: half-width of the uniform noise on the initial
        condition, in m/s (speed) and rad (angles); 0 for none.
      normalize_action: the action in [-1, 1], each entry a fraction of its
        motor's limit, instead of N m.
      dtype: ``"float64"`` (default) or ``"float32"``, the Boxes' dtype.
      render_mode: ``None`` or ``"rgb_array"``.
      width, height: the rendered image's size in pixels.

    Raises:
      BipedError: on a bad argument.
    """

    # render_fps is one frame per step, 1 / Ts: 333 at the default 3 ms (set per instance from its Ts).
    metadata = {"render_modes": ["rgb_array"], "render_fps": 333}
    _ID = "PassiveBiped-v0"
    _ACTION_WHAT = "motor torques (N m)"

    def __init__(
        self,
        sim: SimConfig | None = None,
        *,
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
        sim = sim if sim is not None else SimConfig()
        if not isinstance(sim, SimConfig):
            raise BipedError(f"sim must be a biped.sim.config.SimConfig, got {type(sim).__name__}")
        if len(sim.perturbations):
            raise BipedError(
                f"{self._ID} simulates one episode; drop sim.perturbations "
                "(they are for biped/PassiveBipedGains-v0)"
            )
        self.sim = sim
        spec, config = sim.robot, sim.controller
        self.period = config.control_period  # s per step
        self.substeps = control_substeps(config, spec)
        check_slope(sim.episode.slope_deg)
        duration = sim.episode.duration if max_episode_duration is None else max_episode_duration
        duration = check_finite_number(duration, "max_episode_duration")
        if duration <= 0:
            raise BipedError(f"max_episode_duration must be > 0 s, got {duration}")
        if duration / self.period > MAX_EPISODE_STEPS:
            raise BipedError(f"max_episode_duration must be at most {MAX_EPISODE_STEPS * self.period:.3g} s "
                             f"({MAX_EPISODE_STEPS} steps of {self.period:g} s, what an int64 counts), got {duration:g}")
        self.max_episode_duration = duration
        self.max_episode_steps = max(1, episode_ticks(duration, self.period))  # as biped.simulate counts ticks
        for name, weight in (("forward_reward_weight", forward_reward_weight), ("healthy_reward", healthy_reward),
                             ("ctrl_cost_weight", ctrl_cost_weight)):  # fmt: skip
            weight = check_finite_number(weight, name)
            if abs(weight) > MAX_REWARD_WEIGHT:
                raise BipedError(f"{name} must be within +-{MAX_REWARD_WEIGHT:g} (a reward term is a few units a "
                                 f"step; larger weights overflow the reward), got {weight:g}")
            setattr(self, name, weight)
        self.reset_noise_scale = check_finite_number(reset_noise_scale, "reset_noise_scale")
        if not 0 <= self.reset_noise_scale <= MAX_RESET_NOISE_SCALE:
            raise BipedError(f"reset_noise_scale must be in [0, {MAX_RESET_NOISE_SCALE:g}] (m/s for the speed, rad for "
                             f"the angles; Walker2d's is {DEFAULT_RESET_NOISE_SCALE:g}), got {self.reset_noise_scale:g}")
        if not isinstance(normalize_action, (bool, np.bool_)):
            raise BipedError(f"normalize_action must be True or False, got {ascii(normalize_action)}")
        self.normalize_action = bool(normalize_action)
        self.dtype = checked_dtype(dtype)
        if not isinstance(render_mode, (str, type(None))) or render_mode not in (None, *self.metadata["render_modes"]):
            raise BipedError(f"render_mode must be None or 'rgb_array', got {ascii(render_mode)}")
        self.render_mode = render_mode
        for name, value, limit in (("width", width, MAX_RENDER_SIZE[0]), ("height", height, MAX_RENDER_SIZE[1])):
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 0 < value <= limit:
                raise BipedError(
                    f"the rendered image's {name} must be a whole number of pixels in 1..{limit} "
                    f"(at most {MAX_RENDER_SIZE[0]} x {MAX_RENDER_SIZE[1]}), got {ascii(value)}"
                )
        self.width, self.height = int(width), int(height)
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / self.period))}

        self._build_world()
        self._task = GaitTask(controller=config, robot=spec, terrain=self._world.terrain)  # when the episode ends: the Task says
        self._limits = np.array([getattr(spec, field) for _, field in ACTION])  # N m
        self._inverse_limits = 1.0 / self._limits
        self.action_space = self._action_box()
        n_obs = len(OBSERVATION) + len(self._extra_entries())
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(n_obs,), dtype=self.dtype)
        self._renderer: gl.Renderer | None = None
        self._camera: mujoco.MjvCamera | None = None
        self._tick = 0
        self._over: str | None = "reset() has not been called yet"  # why step() must wait for a reset
        self._airborne = 0.0  # s, as the controller's S_AIRBORNE
        self._measurement: Measurement | None = None
        self._observation = np.zeros(len(OBSERVATION))

    # --- the Gymnasium API ---------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        """Starts an episode from ``sim.initial`` (plus the seeded noise)."""
        checked_reset_options(options, self._ID)
        super().reset(seed=seed)
        initial = self.sim.initial
        noise = self.np_random.uniform(-self.reset_noise_scale, self.reset_noise_scale, size=len(_NOISY_FIELDS))
        if self.reset_noise_scale > 0:
            changes = {name: getattr(initial, name) + float(dv) for name, dv in zip(_NOISY_FIELDS, noise)}
            initial = dataclasses.replace(initial, **changes)
        self._start(initial)
        self._tick = 0
        self._airborne = 0.0
        self._over = None
        self._measure()
        self._update_airborne()
        self._after_reset()
        return self._observe(), self._info(fall_reason=None)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        """Holds the action's torques for one control period (see the module docstring).

        Raises:
          BipedError: for an action that is not 4 finite real numbers.
          gymnasium.error.ResetNeeded: before the first ``reset`` and after
            the step that ended the episode.
        """
        if self._over is not None:
            raise ResetNeeded(f"{self._ID}: cannot call step(): {self._over}; call reset() first")
        values = checked_action(action, len(ACTION), self._ACTION_WHAT if not self.normalize_action else "fractions of the motor limits")
        torques, cost = self._torques(values)
        x_before = self._measurement.com_x
        diverged = self._advance(torques)
        if diverged:
            fall_reason = "diverged"
        else:
            last = self._measurement, self._observation
            self._measure()
            if not math.isfinite(self._observation.sum()):
                self._measurement, self._observation = last
                fall_reason = "diverged"
            else:
                self._update_airborne()
                fall_reason = self._fall_reason()
        terminated = fall_reason is not None
        truncated = not terminated and self._tick >= self.max_episode_steps
        if terminated or truncated:
            self._over = f"the episode is over ({'terminated: ' + fall_reason if terminated else 'truncated at its duration'})"

        x_velocity = (self._measurement.com_x - x_before) / self.period  # m/s
        rewards = {
            "reward_forward": self.forward_reward_weight * x_velocity,
            "reward_survive": 0.0 if terminated else self.healthy_reward,
            "reward_ctrl": -self.ctrl_cost_weight * cost,
        }
        reward = rewards["reward_forward"] + rewards["reward_survive"] + rewards["reward_ctrl"]
        info = {**self._info(fall_reason), "x_velocity": x_velocity, "torques": torques, **rewards}
        self._after_step(terminated or truncated)
        return self._observe(), reward, terminated, truncated, info

    def render(self) -> np.ndarray | None:
        """The current frame, (height, width, 3) uint8, from the side (``render_mode="rgb_array"``).

        Raises:
          BipedError: where no offscreen OpenGL works (:mod:`biped.robot.gl`).
        """
        if self.render_mode is None:
            gymnasium.logger.warn("render() without a render_mode; make the env with render_mode='rgb_array'")
            return None
        if self._renderer is None:
            self._renderer = gl.Renderer(self.model, self.height, self.width)
            self._camera = mujoco.MjvCamera()
            self._camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
            self._camera.trackbodyid = self._torso_id
            self._camera.distance, self._camera.azimuth, self._camera.elevation = _CAMERA_DISTANCE, 90.0, _CAMERA_ELEVATION
        self._renderer.update_scene(self.data, self._camera)
        return self._renderer.render()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # --- copying ---------------------------------------------------------------------------
    def __getstate__(self) -> dict[str, Any]:
        # The runtime's Physics holds numpy views into its MjData, which a copy would turn into
        # frozen arrays: a copy builds its own world and takes the MjData's state into it
        # instead.  A renderer is OpenGL state: made anew.
        state = dict(self.__dict__)
        for name in ("_world", "model", "data", "physics"):
            del state[name]
        state.update(_renderer=None, _camera=None, _saved_data=self.data, _saved_t0=self._world.t0)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        saved, t0 = state.pop("_saved_data"), state.pop("_saved_t0")
        self.__dict__.update(state)
        self._build_world()
        mujoco.mj_copyData(self.data, self.model, saved)
        self._world.t0 = t0
        if self.sim.episode.push is not None:
            self._world.schedule_push(*self.sim.episode.push)

    # --- the physics: the episode's world (biped.sim.runtime) --------------------------------
    def _build_world(self) -> None:
        """The world as biped.simulate builds it (:class:`~biped.sim.runtime.EpisodeRuntime`, its own)."""
        sim = self.sim
        self._world = EpisodeRuntime(sim.robot, sim.controller, slope_deg=sim.episode.slope_deg, terrain=sim.terrain,
                                     shared=False)  # fmt: skip
        self.model, self.data, self.physics = self._world.model, self._world.data, self._world.physics
        self._torso_id = self._world.torso_id

    def _start(self, initial) -> None:
        """Puts the world in the initial condition ``initial``, with the episode's push scheduled."""
        self._world.reset(initial)
        if self.sim.episode.push is not None:
            self._world.schedule_push(*self.sim.episode.push)

    def _advance(self, torques: np.ndarray) -> bool:
        """Holds ``torques`` (N m) over one control tick, with the episode's push; True if it diverged."""
        self.data.ctrl[:] = torques
        with collect_warnings() as warnings:
            self._world.step(self._tick)
        self._tick += 1
        # MuJoCo resets the data (time back to the start) when the state turns bad, and warns;
        # the warning counters are read only after a warning (reading them costs more than the rest).
        return bool(self._world.reset_by_mujoco(self._tick) or (warnings and self._world.warned_bad_state()))

    # --- what a subclass changes -------------------------------------------------------------
    def _action_box(self) -> spaces.Box:
        """The action space: the motor torques (N m), or fractions of their limits."""
        if self.normalize_action:
            return spaces.Box(-1.0, 1.0, shape=(len(ACTION),), dtype=self.dtype)
        return spaces.Box(-self._limits.astype(self.dtype), self._limits.astype(self.dtype), dtype=self.dtype)

    def _torques(self, action: np.ndarray) -> tuple[np.ndarray, float]:
        """The applied torques (N m) of a checked action, and the control cost's sum of
        squared relative torques."""
        if self.normalize_action:
            torques = np.clip(action, -1.0, 1.0) * self._limits
        else:
            torques = np.clip(action, -self._limits, self._limits)
        relative = torques * self._inverse_limits
        return torques, float(relative @ relative)

    def _extra_entries(self) -> tuple[ObservationEntry, ...]:
        """Observation entries after the 22 measurements (none here)."""
        return ()

    def _extra_observation(self) -> list[float]:
        return []

    def _after_reset(self) -> None:
        """Runs at the end of ``reset``, after the first measurement."""

    def _after_step(self, over: bool) -> None:
        """Runs at the end of ``step``, after the measurement; ``over`` if the episode ended."""

    # --- helpers -------------------------------------------------------------------------
    def _observe(self) -> np.ndarray:
        """The observation returned: the measurements (and a subclass's extra entries), in ``dtype``."""
        extra = self._extra_observation()
        if extra:
            return np.concatenate([self._observation, extra]).astype(self.dtype)
        return self._observation.astype(self.dtype)

    def _measure(self) -> None:
        """Reads the controller's measurement into ``_measurement`` and ``_observation``."""
        self._measurement = self.physics.measure()
        self._observation = np.array(measurement_vector(self._measurement)[: len(OBSERVATION)], dtype=np.float64)

    def _update_airborne(self) -> None:
        """The time both feet are off the ground, updated as the controller's tick does."""
        obs, config = self._observation, self.sim.controller
        force = obs[M.right + L.heel_force] + obs[M.right + L.toe_force] + obs[M.left + L.heel_force] + obs[M.left + L.toe_force]
        self._airborne = 0.0 if force > config.contact_threshold else self._airborne + self.period

    def _fall_reason(self) -> str | None:
        """Robot Falling, as the Task defines it (:meth:`biped.task.GaitTask.terminated`), or None.

        On uneven ground (``sim.terrain``) the torso COM's height counts from
        the floor under it (no controller here says which foot supports).
        """
        m, terrain = self._measurement, self._world.terrain
        height = m.com_z if terrain is None else m.com_z - terrain.height(m.com_x)
        return self._task.terminated(height, self._airborne)

    def _info(self, fall_reason: str | None) -> dict[str, Any]:
        m = self._measurement
        return {
            "x_position": m.com_x,  # m, torso COM along the ground
            "com_height": m.com_z,  # m
            "time": self._tick * self.period,  # s since the reset
            "airborne_time": self._airborne,  # s with both feet off the ground
            "fall_reason": fall_reason,
        }
