r"""``biped/PassiveBipedGains-v0``: the paper's task, learning the 13 gains, as an episodic bandit.

The paper learns the controller's 13 gains (Table II) by simulating one 5.5 s
walk per candidate and scoring it with the fitness F_t (eqs. 6-16).  Here that
is a Gymnasium environment, so any black-box or reinforcement-learning library
that speaks Gymnasium can take the paper's place: one step is one whole
episode simulated by :class:`biped.evaluate.objective.GaitObjective` (the
function ``biped learn`` optimises, the same robot, controller and fitness),
and every episode ends after that one step.  There is no state to observe
between candidates (each walk starts from the same initial condition), so the
problem is a bandit, not a sequential decision.

## Action Space

``Box(low, high, (13,), float64)``: the gains in Table II order
(:data:`biped.control.gains.NAMES`), with the bounds of the automatic start's
search ranges (:data:`biped.experiments.autostart.RANGES`, where each bound's
reason is given).  The automatic start samples most of them log-uniformly;
the Box is a plain box (``action_space.sample()`` is uniform in it).  An
action outside the box is clipped to it unless the env is made with
``clip=False``; ``info["gains"]`` holds the gains simulated.  The shipped
``paper`` and ``learned`` gains lie outside it (their kp3, about 430 N m/rad,
is above the box's 200): evaluate them with ``clip=False``.

| Num | Gain | Low | High | Unit | Duty (Table II) |
| --- | --- | --- | --- | --- | --- |
| 0 | `kp1` | 2 | 100 | N m/rad | swing ankle P: the foot's clearance (eq. 2) |
| 1 | `ki1` | 0.1 | 50 | N m/(rad s) | swing ankle I (eq. 2) |
| 2 | `ka1` | 5 | 200 | N m/rad | support ankle: keeping the support leg vertical (eq. 1) |
| 3 | `kw1` | 1 | 50 | N m s/rad | support ankle: damping the support leg's motion (eq. 1) |
| 4 | `kw2` | 0.2 | 20 | N m s/rad | swing hip: accelerating the swing leg (eq. 4) |
| 5 | `kp2` | 2 | 200 | N m/rad | swing hip P: reaching the gait angle (eq. 4) |
| 6 | `ki2` | 0.1 | 100 | N m/(rad s) | swing hip I (eq. 4) |
| 7 | `theta_sp2` | 0.1 | 0.7 | rad | swing hip: the gait angle setpoint (eq. 4) |
| 8 | `omega_sp2` | 1 | 10 | rad/s | swing hip: the swing speed setpoint (eq. 4) |
| 9 | `kp3` | 8 | 200 | N m/rad | support hip P: the torso's lean (eq. 5) |
| 10 | `ki3` | 0.4 | 100 | N m/(rad s) | support hip I (eq. 5) |
| 11 | `theta_sp3` | 0 | 0.3 | rad | support hip: the torso lean setpoint (eq. 5) |
| 12 | `kpo` | 3 | 100 | N m/rad | push-off ankle (eq. 3) |

(``tests/test_envs_gains.py`` checks this table against ``RANGES``.)

With ``normalize_action=True`` the action is ``Box(-1, 1, (13,))``, mapped
linearly onto the box (-1 the low bound, 1 the high one; clipped to [-1, 1]
unless ``clip=False``).  With ``dtype="float32"`` the action and observation
Boxes are float32.  An action must be 13 finite real numbers: a wrong shape,
a NaN, a complex number or a string is a BipedError.

## Observation Space

``Box(0, 1, (1,), float64)``, always ``[0.0]``.  The bandit has no state; a
constant array keeps the API of any library that expects one.  The Box is
[0, 1] rather than [0, 0] because Gymnasium warns about a Box of zero width.

## Rewards

``reward = F_t`` of the walk, eq. (6) with the weights W (default the paper's
[3 2 1 1]) and the fitness settings of ``fitness`` (default
``FitnessConfig()``).  ``info`` holds every criterion (``F_l``, ``F_b``,
``F_e``, ``F_c``, ``F_f``, ``F_p``, ``F_t``), the walk ``summary`` (steps,
distance, balance time, fall, energy, ...; :func:`biped.simulate`'s) and the
``gains`` simulated.

## Episode End

Every step terminates the episode (``terminated=True``); reset and step
again for the next candidate (a step before ``reset``, or a second one
without it, raises ``gymnasium.error.ResetNeeded``).  Nothing is truncated.

## Arguments

| Argument | Default | Meaning |
| --- | --- | --- |
| `sim` | `SimConfig()` | what one evaluation simulates (robot, controller, initial condition, episode, perturbations) |
| `fitness` | `FitnessConfig()` | the fitness normalisers and gait terms |
| `weights` | (3, 2, 1, 1) | W = (w_l, w_b, w_e, w_c) |
| `clip` | True | clip actions to the Box, or simulate any finite gains as given |
| `normalize_action` | False | action in [-1, 1], mapped linearly onto the box |
| `dtype` | `"float64"` | `"float32"` for float32 Boxes |

## Starting State and seeding

Nothing is random: the physics is deterministic and the walk starts from
``sim.initial`` alone, so the same action gives the same reward and info
bit for bit whatever the seed.  ``reset(seed=...)`` only seeds
``np_random``, as Gymnasium asks; ``reset`` takes no ``options``.  A copied
or pickled env steps as the original (it has no state between walks).

## Version History

* v0: the paper's 13 gains in, one walk per step, F_t out; ``normalize_action``
  and ``dtype`` options.
"""

from __future__ import annotations

from typing import Any, Sequence

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.error import ResetNeeded

from biped.control.gains import NAMES
from biped.errors import BipedError
from biped.evaluate.objective import GaitObjective
from biped.experiments.autostart import RANGES  # the one place the bounds come from
from biped.criteria import PAPER_WEIGHTS, FitnessConfig
from biped.envs.torque import checked_action, checked_dtype, checked_reset_options
from biped.sim.config import SimConfig

#: The action Box's bounds, Table II order.
LOW = np.array([r.low for r in RANGES], dtype=np.float64)
HIGH = np.array([r.high for r in RANGES], dtype=np.float64)
assert tuple(r.name for r in RANGES) == NAMES


class PassiveBipedGainsEnv(gymnasium.Env[np.ndarray, np.ndarray]):
    """The paper's gain learning as an episodic bandit (see the module docstring).

    Args:
      sim: what one evaluation simulates (robot, controller, initial
        condition, episode, perturbations); default ``SimConfig()``, the
        paper's 5.5 s walk.
      fitness: the fitness normalisers and gait terms (default ``FitnessConfig()``).
      weights: W = (w_l, w_b, w_e, w_c), default the paper's (3, 2, 1, 1).
      clip: clip actions to the Box (True) or simulate any finite gains as given.
      normalize_action: the action in [-1, 1], mapped linearly onto the Box.
      dtype: ``"float64"`` (default) or ``"float32"``, the Boxes' dtype.

    Raises:
      BipedError: on a bad argument.
    """

    # One step is one whole walk: there are no frames to render, and one step per second
    # is what a video recorder would play.
    metadata = {"render_modes": [], "render_fps": 1}

    def __init__(
        self,
        sim: SimConfig | None = None,
        *,
        fitness: FitnessConfig | None = None,
        weights: Sequence[float] = PAPER_WEIGHTS,
        clip: bool = True,
        normalize_action: bool = False,
        dtype: str = "float64",
        render_mode: str | None = None,
    ):
        sim = sim if sim is not None else SimConfig()
        if not isinstance(sim, SimConfig):
            raise BipedError(f"sim must be a biped.sim.config.SimConfig, got {type(sim).__name__}")
        fitness = fitness if fitness is not None else FitnessConfig()
        if not isinstance(fitness, FitnessConfig):
            raise BipedError(f"fitness must be a biped.criteria.FitnessConfig, got {type(fitness).__name__}")
        if render_mode is not None:
            raise BipedError(f"PassiveBipedGains-v0 renders nothing; make it without render_mode (got {ascii(render_mode)})")
        self.render_mode = None
        if isinstance(weights, (list, np.ndarray)):
            weights = tuple(np.asarray(weights).tolist())  # check_weights takes a sequence of numbers
        self.objective = GaitObjective(sim=sim, fitness=fitness, weights=weights)
        self.clip = bool(clip)
        if not isinstance(normalize_action, (bool, np.bool_)):
            raise BipedError(f"normalize_action must be True or False, got {ascii(normalize_action)}")
        self.normalize_action = bool(normalize_action)
        self.dtype = checked_dtype(dtype)
        if self.normalize_action:
            self.action_space = spaces.Box(-1.0, 1.0, shape=(len(NAMES),), dtype=self.dtype)
        else:
            self.action_space = spaces.Box(LOW.astype(self.dtype), HIGH.astype(self.dtype), dtype=self.dtype)
        self.observation_space = spaces.Box(0.0, 1.0, shape=(1,), dtype=self.dtype)
        self._ready = False  # reset() was called and no walk simulated since

    def render(self) -> None:
        """Nothing: one step is one whole walk (Gymnasium's ``render`` with no render mode returns None, as the
        torque and residual environments' do; ``Env.render`` itself raises NotImplementedError)."""
        return None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        checked_reset_options(options, "PassiveBipedGains-v0")
        super().reset(seed=seed)
        self._ready = True
        return np.zeros(1, dtype=self.dtype), {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        """Simulates one walk with the action's gains; reward F_t, and the episode ends."""
        if not self._ready:
            raise ResetNeeded("PassiveBipedGains-v0: cannot call step(): every step is one whole episode; call reset() first")
        gains = checked_action(action, len(NAMES), f"gains in the order {' '.join(NAMES)}")
        if self.normalize_action:
            if self.clip:
                gains = np.clip(gains, -1.0, 1.0)
            gains = LOW + (gains + 1.0) * 0.5 * (HIGH - LOW)
        elif self.clip:
            gains = np.clip(gains, LOW, HIGH)
        self._ready = False
        result = self.objective(gains)
        criteria = result["fitness"]
        info = {**criteria, "summary": result["summary"], "gains": dict(zip(NAMES, gains.tolist()))}
        return np.zeros(1, dtype=self.dtype), float(criteria["F_t"]), True, False, info
