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

(``tests/test_envs.py`` checks this table against ``RANGES``.)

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
again for the next candidate.  Nothing is truncated.

## Starting State and seeding

Nothing is random: the physics is deterministic and the walk starts from
``sim.initial`` alone, so the same action gives the same reward and info
bit for bit whatever the seed.  ``reset(seed=...)`` only seeds
``np_random``, as Gymnasium asks.
"""

from __future__ import annotations

from typing import Any, Sequence

import gymnasium
import numpy as np
from gymnasium import spaces

from biped.control.gains import NAMES
from biped.errors import BipedError
from biped.evaluate.objective import GaitObjective
from biped.experiments.autostart import RANGES  # the one place the bounds come from
from biped.criteria import PAPER_WEIGHTS, FitnessConfig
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
        render_mode: str | None = None,
    ):
        sim = sim if sim is not None else SimConfig()
        if not isinstance(sim, SimConfig):
            raise BipedError(f"sim must be a biped.sim.config.SimConfig, got {type(sim).__name__}")
        fitness = fitness if fitness is not None else FitnessConfig()
        if not isinstance(fitness, FitnessConfig):
            raise BipedError(f"fitness must be a biped.criteria.FitnessConfig, got {type(fitness).__name__}")
        if render_mode is not None:
            raise BipedError(f"PassiveBipedGains-v0 renders nothing; make it without render_mode (got {render_mode!r})")
        self.render_mode = None
        if isinstance(weights, (list, np.ndarray)):
            weights = tuple(np.asarray(weights).tolist())  # check_weights takes a sequence of numbers
        self.objective = GaitObjective(sim=sim, fitness=fitness, weights=weights)
        self.clip = bool(clip)
        self.action_space = spaces.Box(LOW, HIGH, dtype=np.float64)
        self.observation_space = spaces.Box(0.0, 1.0, shape=(1,), dtype=np.float64)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        if options:
            raise BipedError(f"PassiveBipedGains-v0 takes no reset options, got {sorted(options)}")
        return np.zeros(1), {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        """Simulates one walk with the action's gains; reward F_t, and the episode ends."""
        gains = np.asarray(action, dtype=np.float64)
        if gains.shape != (len(NAMES),):
            raise BipedError(f"the action must be the {len(NAMES)} gains in the order {' '.join(NAMES)}, got shape {gains.shape}")
        if not np.all(np.isfinite(gains)):
            raise BipedError(f"the action's gains must be finite, got {gains.tolist()}")
        if self.clip:
            gains = np.clip(gains, LOW, HIGH)
        result = self.objective(gains)
        criteria = result["fitness"]
        info = {**criteria, "summary": result["summary"], "gains": dict(zip(NAMES, gains.tolist()))}
        return np.zeros(1), float(criteria["F_t"]), True, False, info
