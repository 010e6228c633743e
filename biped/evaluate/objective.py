"""GaitObjective: learned variables in, fitness out; the function every evaluator maps.

One evaluation is one episode (the paper's), or the nominal one plus
perturbed ones (:class:`biped.sim.config.Perturbations`): pushes at clock
times or at phases of a step, slopes, start speeds, mass scales, frictions.
Each episode is :func:`biped.simulate` (recording only what the fitness needs)
scored by :func:`biped.fitness`; the episodes' criteria are combined as the
perturbations say (mean, worst case or CVaR).  The objective is a frozen,
picklable value, so a process pool or a Ray cluster can run it anywhere and
get bit-identical results.

Two ways to evaluate, with identical results:

* ``objective(vector)``: every episode of one candidate in this call (what
  an evaluator maps when each candidate is one item);
* :class:`biped.evaluate.episodes.SpreadEvaluation`: the episodes of every
  candidate spread over the workers (each episode one item), the nominal
  walks first, since pushes at a step phase restart from them.

Both go through :meth:`GaitObjective.episode` and
:meth:`GaitObjective.combine`.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Any, Sequence

import numpy as np

from biped.control.config import LEARNABLE
from biped.control.gains import NAMES, Gains
from biped.criteria import PAPER_WEIGHTS, Fitness, FitnessConfig, check_weights, fall_at_start, with_balance
from biped.errors import BipedError
from biped.sim.axes import Scenario, step_at
from biped.sim.config import SimConfig
from biped.sim.simulate import simulate
from biped.sim.state import SimState
from biped.sim.terrain import Terrain
from biped.task import GaitTask


@dataclasses.dataclass(frozen=True)
class GaitObjective:
    """Scores a vector of learned variables by its simulated episodes.

    Attributes:
      sim: what to simulate (and how to perturb it).
      fitness: the fitness normalisers and gait terms.
      weights: W = (w_l, w_b, w_e, w_c).
      variables: controller constants learned with the 13 gains
        (:data:`biped.control.config.LEARNABLE`); the vector is the 13 gains
        in Table II order, then these.
    """

    sim: SimConfig = dataclasses.field(default_factory=SimConfig)
    fitness: FitnessConfig = dataclasses.field(default_factory=FitnessConfig)
    weights: tuple[float, float, float, float] = PAPER_WEIGHTS
    variables: tuple[str, ...] = ()

    def __post_init__(self):
        for name, kind, example in (("sim", SimConfig, "biped.SimConfig.from_mapping(config)"),
                                    ("fitness", FitnessConfig, "biped.FitnessConfig()")):  # fmt: skip
            if not isinstance(getattr(self, name), kind):
                raise BipedError(f"GaitObjective's {name} must be a {kind.__name__} (e.g. {example}), "
                                 f"got {type(getattr(self, name)).__name__} {getattr(self, name)!r:.40}")  # fmt: skip
        object.__setattr__(self, "weights", check_weights(self.weights))
        if isinstance(self.variables, str) or not isinstance(self.variables, (tuple, list)) or not all(
                isinstance(v, str) for v in self.variables):  # fmt: skip
            raise BipedError(f"GaitObjective's variables must be a tuple of controller constant names "
                             f"(e.g. ('balance_cd',), or () for the 13 gains alone), got {self.variables!r:.60}")  # fmt: skip
        unknown = [v for v in self.variables if v not in LEARNABLE]
        if unknown:
            raise BipedError(f"{unknown[0]!r} is not a learnable controller constant; choose from {', '.join(LEARNABLE)}")
        object.__setattr__(self, "variables", tuple(self.variables))

    @property
    def task(self) -> GaitTask:
        """What an episode scores (:class:`biped.task.GaitTask`)."""
        return GaitTask(self.weights, self.fitness, self.sim.controller, self.sim.robot)

    @property
    def names(self) -> tuple[str, ...]:
        """What each entry of the vector is."""
        return NAMES + self.variables

    def plan(self) -> list[Scenario]:
        """The episodes of one evaluation, the nominal one first."""
        return self.sim.episodes(extra=self.fitness.extra_horizon)

    def configure(self, vector: Sequence[float] | np.ndarray) -> tuple[Gains, Any]:
        """The gains and the controller configuration a vector stands for."""
        values = _check_vector(vector)
        if values.size != len(self.names):
            raise BipedError(f"a vector of {len(self.names)} learned variables ({' '.join(self.names)}) was expected, "
                             f"got {values.size} values")  # fmt: skip
        gains = Gains.from_vector(values[: len(NAMES)])
        controller = self.sim.controller
        if self.variables:
            controller = dataclasses.replace(controller, **dict(zip(self.variables, values[len(NAMES):].tolist())))
        return gains, controller

    # --- one episode ------------------------------------------------------------------

    def episode(
        self, vector: Sequence[float] | np.ndarray, index: int, start: SimState | None = None,
        push: tuple[float, float] | None = None, terrain: Terrain | None = None,
    ) -> dict[str, Any]:  # fmt: skip
        """Simulates and scores episode ``index`` of :meth:`plan` for ``vector``.

        Args:
          vector: the learned variables.
          index: which episode.
          start, push: for a push at a step phase, the state it starts from and
            the push (see :meth:`branch`).
          terrain: for a floor step at a step phase, the ground with its edge
            placed (see :meth:`branch`).

        Returns:
          ``{"fitness": Fitness, "summary": {...}, "wall_s": s}``; for the
          nominal episode also ``"branch"``, what pushes at a step phase need
          (:meth:`branch`), or None.
        """
        t0 = time.perf_counter()
        gains, controller = self.configure(vector)
        plan = self.plan()
        if isinstance(index, bool) or not isinstance(index, (int, np.integer)) or not 0 <= index < len(plan):
            raise BipedError(f"an episode's index must be a whole number from 0 to {len(plan) - 1} (this objective "
                             f"plans {len(plan)} episodes), got {index!r:.40}")  # fmt: skip
        episode = plan[index]
        if push is not None and start is None:  # was ignored without a word (research/hostile api3, s14)
            raise BipedError("an episode's push (time, impulse) goes with the state it starts from (start=, see "
                             "GaitObjective.branch); give both, or neither")  # fmt: skip
        kwargs = {**episode.kwargs, "controller": controller}
        if start is not None:
            kwargs.update(start=start, push=push)
        if terrain is not None:
            kwargs.update(terrain=terrain)
        traj = simulate(gains, record="fitness", **kwargs)
        out: dict[str, Any] = {"fitness": self.task.score(traj), "summary": traj.summary}
        if index == 0:
            out["branch"] = self._branch_point(traj)
        out["wall_s"] = time.perf_counter() - t0
        return out

    def _branch_point(self, traj) -> tuple[SimState, float, float, float, float] | None:
        """The nominal walk's state at exchange ``push_step``, that step's start time and period, and
        its stance ankle's x and length (:func:`biped.sim.axes.step_at`), if it has them."""
        p = self.sim.perturbations
        if not p.push_phases:
            return None
        states, k = traj.exchange_states, p.push_step
        if len(states) < k + 2:
            return None
        step = step_at(traj, k)  # None where the next exchange is the walk's last tick: no floor step there
        x_k, length = (None, None) if step is None else step[2:]
        return states[k], states[k].time, states[k + 1].time - states[k].time, x_k, length

    def branch(self, nominal: dict[str, Any], episode: Scenario) -> tuple | None:
        """What an episode at a step phase starts from, or None if the nominal walk has no such step:
        ``(state, (time, impulse))`` for a push, ``(state, None, terrain)`` for a floor step (its
        edge at the stance ankle's x plus the phase times the step's length)."""
        point = nominal.get("branch")
        if point is None:
            return None
        state, t_k, period, x_k, length = point
        if episode.floor_step is not None:
            return None if x_k is None else (state, None, episode.edge_terrain(x_k, length))
        return state, (t_k + episode.phase * period, episode.impulse)

    def stops_early(self, nominal: dict[str, Any]) -> bool:
        """True if the perturbed episodes are not simulated: early stop is on and the nominal walk fell."""
        return self.sim.perturbations.early_stop and bool(nominal["summary"]["fell"])

    # --- the evaluation ---------------------------------------------------------------

    def combine(self, results: Sequence[dict[str, Any] | None]) -> dict[str, Any]:
        """One candidate's record from its episodes' results (in :meth:`plan` order).

        An episode that was not simulated (None: early stop, or a push at a
        step the nominal walk never reached) scores as a fall at its start
        (:func:`biped.criteria.fall_at_start`), so falling early can never
        spare a candidate its harder episodes.

        Returns:
          ``{"fitness": {F_l ... F_t}, "summary": {...}, "wall_s": s}``; the
          summary is the nominal episode's, with ``episodes`` (label, F_t,
          fell, balance time of each; ``not_run`` for one not simulated) when
          there are perturbed ones.
        """
        plan = self.plan()
        if isinstance(results, (str, dict)) or not isinstance(results, Sequence) or len(results) != len(plan) or \
                not isinstance(results[0], dict) or any(r is not None and not isinstance(r, dict) for r in results):  # fmt: skip
            raise BipedError(f"combine needs one result per planned episode ({len(plan)}, the nominal one first and "
                             f"simulated; None for one not simulated), got {results!r:.60}")  # fmt: skip
        nominal = results[0]
        summary = dict(nominal["summary"])
        if len(plan) == 1:
            combined = nominal["fitness"]
        else:
            missing = fall_at_start(weights=self.weights, config=self.fitness)
            scores = [missing if r is None else r["fitness"] for r in results]
            rule, alpha = self.sim.perturbations.combine, self.sim.perturbations.cvar_alpha
            if self.sim.perturbations.combined == "balance":
                f_b = combine_values([f.F_b for f in scores], rule, alpha)
                combined = with_balance(scores[0], f_b, weights=self.weights, config=self.fitness)
            else:
                combined = combine_fitness(scores, rule, alpha)
            summary["episodes"] = [
                {"label": e.label, "F_t": f.F_t, "fell": True, "balance_time_s": 0.0, "not_run": True} if r is None else
                {"label": e.label, "F_t": f.F_t, "fell": r["summary"]["fell"], "balance_time_s": r["summary"]["balance_time_s"]}
                for e, r, f in zip(plan, results, scores)
            ]  # fmt: skip
        wall = float(sum(r["wall_s"] for r in results if r is not None))
        return {"fitness": combined.to_dict(), "summary": summary, "wall_s": wall}

    def score(self, vector: Sequence[float] | np.ndarray) -> Fitness:
        """The combined :class:`~biped.criteria.Fitness` of one vector (every episode, in this process),
        the type :func:`biped.fitness` returns; ``objective(vector)`` is the evaluators' record around it."""
        return Fitness(**self(vector)["fitness"])

    def __call__(self, vector: Sequence[float] | np.ndarray) -> dict[str, Any]:
        """Evaluates one vector: every episode, in this process (see the module docstring)."""
        plan = self.plan()
        nominal = self.episode(vector, 0)
        results: list[dict[str, Any] | None] = [nominal] + [None] * (len(plan) - 1)
        if not self.stops_early(nominal):
            for index, episode in enumerate(plan[1:], start=1):
                if episode.branches:
                    point = self.branch(nominal, episode)
                    if point is not None:
                        results[index] = self.episode(vector, index, *point)
                else:
                    results[index] = self.episode(vector, index)
        return self.combine(results)


def _check_vector(vector) -> np.ndarray:
    """``vector`` as a flat float array, or one line for a vector that is not a flat sequence of numbers ("x" was
    "could not convert string to float")."""
    try:
        x = np.asarray(vector, dtype=float)
    except (TypeError, ValueError, OverflowError):  # OverflowError: an integer beyond the float range (10**400)
        raise BipedError(f"an objective's vector must be numbers (the 13 gains, then any [learn] variables), got {vector!r:.60}") from None
    if x.ndim != 1:
        raise BipedError(f"an objective's vector must be one flat sequence of numbers, got shape {x.shape}")
    return x


def _worst_count(n: int, alpha: float) -> int:
    """How many of ``n`` episodes "cvar" averages: the worst ``ceil(alpha n)``, at least one."""
    return max(1, math.ceil(alpha * n))


def combine_values(values: Sequence[float], rule: str, alpha: float) -> float:
    """One criterion's values combined: their mean, their minimum, or the mean of the lowest
    ``ceil(alpha n)`` (``"cvar"``)."""
    if rule == "mean":
        return float(np.mean(values))
    if rule == "min":
        return float(min(values))
    if rule == "cvar":
        return float(np.mean(sorted(values)[: _worst_count(len(values), alpha)]))
    raise BipedError(f"unknown combination rule {rule!r}; choose mean, min or cvar")


def combine_fitness(scores: Sequence[Fitness], rule: str, alpha: float) -> Fitness:
    """The episodes' criteria combined: their ``"mean"``, the worst episode's by F_t (``"min"``),
    or the mean of the worst ``ceil(alpha n)`` episodes by F_t (``"cvar"``; ties keep the plan's order)."""
    if rule == "mean":
        return Fitness(*(float(np.mean(values)) for values in zip(*scores)))
    if rule == "min":
        return min(scores, key=lambda f: f.F_t)
    if rule == "cvar":
        worst = sorted(scores, key=lambda f: f.F_t)[: _worst_count(len(scores), alpha)]
        return Fitness(*(float(np.mean(values)) for values in zip(*worst)))
    raise BipedError(f"unknown combination rule {rule!r}; choose mean, min or cvar")
