"""The criterion functions and the fitness function of section IV.C, equations (6) to (16).

:func:`fitness` returns every criterion and their weighted sum together::

    F_t = w_l F_l + w_b F_b + w_e F_e + w_c F_c                        (6)
    F_l = x_ankle^support / x_max                                      (7)
    F_b = T_b / T_e                                                    (8)
    F_e = 1 - (E_sim T_e) / (E_max T_b),  E_max = E_max^step n      (10, 11)
    F_c = 1 - (IAE_h1 + IAE_h2) / (2 T_b)                             (16)

with E_sim the mechanical work of eq. (9) (``summary["energy_J"]``) and the
IAEs of eqs. (12)-(15) integrated over the control ticks.

The constants the paper leaves open are in :class:`FitnessConfig`, with the
measurement or reason behind each.  Three places where the equations are
dangerous get a documented guard, so the fitness is always finite:

* eqs. (12), (13) divide the error theta_sp - theta by the setpoints
  theta_sp2 and theta_sp3, which may be near zero (an upright torso is a
  natural setpoint): the divisor is ``max(|theta_sp|, setpoint_floor)``
  with the setpoint's sign.  The guard acts only near zero: below 0.01 rad
  (0.6 degrees), ten times less than the smallest range the torso's pitch
  sweeps within one step in any shipped gait (0.08 rad, ``learned``), so no
  setpoint a gait can track is affected, the paper's learned theta_sp3 =
  0.07 rad included, and shrinking a setpoint towards 0.01 rad is penalised
  as eqs. (12)-(13) say;
* eqs. (11), (16) divide by T_b, which is near zero when the robot falls at
  once: T_b is floored at one control period.  An episode that balanced not
  even one control period (it diverged or fell at its very start) has no
  power and no controller error to average: its F_e and F_c are the worst
  (``criterion_floor``) and its F_f and F_p 0, so a fall at t = 0 scores below
  any walk instead of "spending no energy";
* F_e and F_c are unbounded below (a robot thrashing while it falls burns more
  than P_max, a torso far from a tiny setpoint gives a huge normalised error):
  both are clipped at ``criterion_floor`` (-1), so a runaway term cannot swamp
  the others.  Each is at most 1 by construction.

Gait terms, beyond the paper and off by default (they make the
``limit-cycle`` experiment, see biped/experiments/limit-cycle.toml):

* ``extra_horizon``: the episode is simulated that much longer than it is
  scored; F_b is the balance time over the whole simulation, the other
  criteria are over the scored episode, so surviving the episode is not
  enough;
* ``flat_weight`` x F_f, the fraction of stance with the support foot flat
  (``summary["foot_flat_fraction"]``);
* ``speed_weight`` x F_v, how close the walk's mean speed v (distance over
  balance time, of the scored episode) is to ``target_speed`` v*:
  ``F_v = 1 - |v - v*| / v*``, clipped at ``criterion_floor`` like F_e and F_c
  (1 at the target, 0 standing still or at twice the target); with F_e (power)
  it makes efficiency at a chosen speed the goal, since at a fixed speed the
  power is the cost of transport times m g v;
* ``transport_weight`` x F_cot, the cost of transport (eq. 9 work over m g d
  of the scored episode) counted down from 1: ``F_cot = 1 - CoT``, clipped at
  ``criterion_floor`` (and the floor for a walk of no distance): energy per
  metre, where F_e is energy per second;
* ``periodic_weight`` x F_p, the periodicity of the walk's Poincaré return
  map (:func:`periodicity`).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Mapping, NamedTuple, Sequence

import numpy as np

from biped.errors import BipedError, check_finite_number, dataclass_from_mapping
from biped.robot.spec import RobotSpec
from biped.sim.gait import cost_of_transport
from biped.sim.section import SECTION_SCALE, section_vector
from biped.sim.trajectory import Trajectory

PAPER_WEIGHTS = (3.0, 2.0, 1.0, 1.0)  # W = [w_l w_b w_e w_c], section V's final choice


@dataclasses.dataclass(frozen=True)
class FitnessConfig:
    """Normalisers and guards of the fitness (units in the comments)."""

    # x_max = max_speed * T_e, "the maximum expected distance that robot could
    # travel during the simulation time": 1.1 m/s is the fastest mean speed
    # of the 5.5 s walks among 300 random gain sets around p0
    # (benchmarks/fitness_constants.py: 1.112 m/s), so x_max = 6.05 m.
    max_speed: float = 1.1  # m/s
    # E_max^step: "the energy consumed in an unstable energy consuming step in
    # which the robot is falling": the median work (eq. 9) from the last
    # support exchange to the fall over the 223 falling episodes of that same
    # sample (benchmarks/fitness_constants.py: 18.2 J, quartiles 12-23 J).
    e_max_step: float = 18.2  # J
    # n: the maximum expected number of steps in T_e: the most in that sample
    # was 15 steps in 5.5 s, so n = 15 at T_e = 5.5 s, scaled with T_e.
    max_step_rate: float = 15 / 5.5  # steps/s
    # The smallest divisor in eqs. (12)-(13): see "Three places ..." above; a
    # tenth of the smallest per-step torso-pitch range of the shipped gaits.
    setpoint_floor: float = 0.01  # rad
    criterion_floor: float = -1.0  # lower bound of F_e and F_c

    # --- beyond the paper (all off by default; see "Gait terms" above) -----------
    # Seconds simulated after the scored episode: balance is scored over the
    # whole horizon, everything else over the episode, so a gait that just
    # survives the episode loses F_b.
    extra_horizon: float = 0.0  # s
    flat_weight: float = 0.0  # weight of F_f, the fraction of stance with the support foot flat
    periodic_weight: float = 0.0  # weight of F_p, the periodicity of the Poincare return map
    speed_weight: float = 0.0  # weight of F_v, the mean speed's closeness to target_speed
    target_speed: float = 0.5  # m/s, the v* of F_v (only used with a speed_weight)
    transport_weight: float = 0.0  # weight of F_cot, 1 - the cost of transport

    def __post_init__(self):
        may_be_zero = ("extra_horizon", "flat_weight", "periodic_weight", "speed_weight", "transport_weight")
        for field in dataclasses.fields(self):
            value = check_finite_number(getattr(self, field.name), f"fitness.{field.name}")
            object.__setattr__(self, field.name, value)
            if field.name == "criterion_floor":
                continue
            if field.name in may_be_zero and value < 0:
                raise BipedError(f"fitness.{field.name} must be >= 0, got {value}")
            if field.name not in may_be_zero and value <= 0:
                raise BipedError(f"fitness.{field.name} must be > 0, got {value}")
        if self.criterion_floor >= 1:
            raise BipedError(f"fitness.criterion_floor must be < 1, got {self.criterion_floor}")

    def x_max(self, duration: float) -> float:
        """m, eq. (7)'s normaliser for an episode of ``duration`` s."""
        return self.max_speed * duration

    def e_max(self, duration: float) -> float:
        """J, eq. (10): E_max^step times the expected number of steps n."""
        return self.e_max_step * self.max_step_rate * duration

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any], *, source: str = "fitness") -> "FitnessConfig":
        return dataclass_from_mapping(cls, mapping, what="fitness parameter", source=source)


class Fitness(NamedTuple):
    """The criteria and the total (all dimensionless).

    F_f, F_v and F_cot are always computed and F_p with a ``periodic_weight``;
    they count in F_t only with a non-zero ``flat_weight`` /
    ``periodic_weight`` / ``speed_weight`` / ``transport_weight``.
    """

    F_l: float
    F_b: float
    F_e: float
    F_c: float
    F_f: float
    F_p: float
    F_v: float
    F_cot: float
    F_t: float

    def to_dict(self) -> dict[str, float]:
        return self._asdict()


def check_weights(weights: Sequence[float]) -> tuple[float, float, float, float]:
    """Returns ``weights`` as four finite floats, or raises BipedError."""
    if isinstance(weights, str) or not isinstance(weights, Sequence) or len(weights) != 4:
        raise BipedError(f"weights must be four numbers w_l,w_b,w_e,w_c (e.g. 3,2,1,1), got {weights!r}")
    checked = tuple(check_finite_number(w, f"weight {name}") for w, name in zip(weights, ("w_l", "w_b", "w_e", "w_c")))
    if not any(checked):
        raise BipedError("weights 0,0,0,0 make every gait score 0 (nothing to learn); give at least one non-zero weight")
    return checked


def weights_label(weights: Sequence[float]) -> str:
    """``[3 2 1 1]``, as the paper writes a weight vector."""
    return "[" + " ".join(f"{float(w):g}" for w in weights) + "]"


def _normalised_error(angle: np.ndarray, setpoint: float, floor: float) -> np.ndarray:
    """Eqs. (12)-(13): (theta_sp - theta) / theta_sp = 1 - theta / theta_sp.

    The divisor is ``theta_sp`` with its magnitude floored at ``floor``, so a
    setpoint near zero scores the error in units of ``floor`` instead of
    dividing by (nearly) zero.
    """
    divisor = max(abs(setpoint), floor) * (1.0 if setpoint >= 0 else -1.0)
    return (setpoint - angle) / divisor


def controller_iae(
    traj: Trajectory, theta_sp2: float, theta_sp3: float, *, floor: float, until: float = math.inf
) -> tuple[float, float]:
    """Eqs. (14)-(15): the integrals of the absolute normalised hip errors (s).

    IAE_h1 integrates the swing hip's error over whichever leg is not
    supporting (one at a time, so the sum over L and R is that leg's);
    IAE_h2 the support hip's torso error.  Each tick's error is held for one
    control period; only ticks before ``until`` (s) count.
    """
    n = int(np.searchsorted(traj.time, until - 1e-9)) if math.isfinite(until) else traj.time.size
    if n == 0:
        return 0.0, 0.0
    period = float(traj.info.get("control_period_s", traj.time[1] - traj.time[0] if traj.time.size > 1 else 0.003))
    support, thigh = traj.support[:n], traj.thigh[:n]
    swing_thigh = np.where(support == 0, thigh[:, 1], thigh[:, 0])
    iae_h1 = float(np.abs(_normalised_error(swing_thigh, theta_sp2, floor)).sum() * period)
    iae_h2 = float(np.abs(_normalised_error(traj.torso_pitch[:n], theta_sp3, floor)).sum() * period)
    return iae_h1, iae_h2


def periodicity(traj: Trajectory) -> float:
    """F_p: how closely the Poincaré return map repeats itself, in (0, 1].

    Over the second half of the support exchanges, the distance between
    consecutive section points (biped.sim.section.section_vector, each
    coordinate divided by its SECTION_SCALE, root mean square) is d; F_p =
    exp(-median d).  A walk that repeats each step exactly scores 1; fewer
    than 6 exchanges score 0.
    """
    states = traj.exchange_states
    if len(states) < 6:
        return 0.0
    points = np.array([section_vector(s) for s in states[len(states) // 2 :]]) / SECTION_SCALE
    d = np.sqrt(np.mean(np.diff(points, axis=0) ** 2, axis=1))
    return float(np.exp(-np.median(d)))


def fitness(
    traj: Trajectory, *, weights: Sequence[float] = PAPER_WEIGHTS, config: FitnessConfig | None = None
) -> Fitness:
    """Scores one episode with eqs. (6)-(16), and the optional gait terms.

    Args:
      traj: a trajectory from :func:`biped.simulate` (either record mode).
        With ``config.extra_horizon`` it must have been simulated for the
        scored episode plus that horizon.
      weights: W = (w_l, w_b, w_e, w_c).
      config: normalisers, guards and gait terms (default ``FitnessConfig()``).

    Returns:
      :class:`Fitness`, every field finite.
    """
    w_l, w_b, w_e, w_c = check_weights(weights)
    cfg = config or FitnessConfig()
    s = traj.summary
    simulated = float(s["duration_s"])
    t_e = simulated - cfg.extra_horizon  # the scored episode
    if t_e <= 0:
        raise BipedError(
            f"the episode ({simulated} s) is no longer than fitness.extra_horizon ({cfg.extra_horizon} s); "
            "simulate the scored duration plus the horizon"
        )
    period = float(traj.info.get("control_period_s", 0.003))
    balance = float(s["balance_time_s"])
    distance, energy = float(s["distance_m"]), float(s["energy_J"])
    if balance > t_e:  # it walked past the scored episode: score its first t_e seconds
        k = int(np.searchsorted(traj.time, t_e - 1e-9))
        distance, energy = float(traj.support_ankle_x[k - 1]), float(traj.work[k - 1])
    t_b = max(min(balance, t_e), period)
    f_l = distance / cfg.x_max(t_e)
    f_b = balance / simulated
    f_e = 1.0 - energy * t_e / (cfg.e_max(t_e) * t_b)
    gains = traj.info["gains"]
    iae_h1, iae_h2 = controller_iae(traj, gains["theta_sp2"], gains["theta_sp3"], floor=cfg.setpoint_floor, until=t_e)
    f_c = 1.0 - (iae_h1 + iae_h2) / (2.0 * t_b)
    f_e = max(f_e, cfg.criterion_floor)
    f_c = max(f_c, cfg.criterion_floor)
    f_f = float(s.get("foot_flat_fraction", 0.0))
    f_p = periodicity(traj) if cfg.periodic_weight else 0.0
    if balance < period:  # not one control period balanced: nothing to average (see the module docstring)
        f_e = f_c = cfg.criterion_floor
        f_f = f_p = 0.0
    speed = distance / t_b if balance >= period else 0.0
    f_v = max(1.0 - abs(speed - cfg.target_speed) / cfg.target_speed, cfg.criterion_floor)
    default = RobotSpec()  # a trajectory built by hand, without the robot's numbers in its info
    cot = cost_of_transport(energy, distance, float(traj.info.get("total_mass_kg", default.total_mass)),
                            float(traj.info.get("gravity", default.gravity)))  # fmt: skip
    f_cot = cfg.criterion_floor if cot is None else max(1.0 - cot, cfg.criterion_floor)
    return _scored(w_l, w_b, w_e, w_c, cfg, f_l, f_b, f_e, f_c, f_f, f_p, f_v, f_cot)


def _scored(w_l, w_b, w_e, w_c, cfg: FitnessConfig, f_l, f_b, f_e, f_c, f_f, f_p, f_v, f_cot) -> Fitness:
    """The criteria with their weighted sum, eq. (6) plus the gait terms."""
    f_t = w_l * f_l + w_b * f_b + w_e * f_e + w_c * f_c + cfg.flat_weight * f_f + cfg.periodic_weight * f_p
    if cfg.speed_weight:
        f_t += cfg.speed_weight * f_v
    if cfg.transport_weight:
        f_t += cfg.transport_weight * f_cot
    return Fitness(f_l, f_b, f_e, f_c, f_f, f_p, f_v, f_cot, f_t)


def with_balance(
    fit: Fitness, f_b: float, *, weights: Sequence[float] = PAPER_WEIGHTS, config: FitnessConfig | None = None
) -> Fitness:
    """``fit`` with its balance criterion F_b replaced by ``f_b`` and F_t summed again (eq. 6)."""
    cfg = config or FitnessConfig()
    return _scored(*check_weights(weights), cfg, fit.F_l, float(f_b), fit.F_e, fit.F_c, fit.F_f, fit.F_p, fit.F_v, fit.F_cot)


def fall_at_start(*, weights: Sequence[float] = PAPER_WEIGHTS, config: FitnessConfig | None = None) -> Fitness:
    """The score of an episode that falls at its very start: what :func:`fitness` gives one
    that balanced less than one control period and went nowhere (F_e, F_c and F_cot at
    ``criterion_floor``, F_l, F_b, F_f, F_p and F_v 0).  The objective scores an episode it
    did not simulate with this (biped.sim.config.Perturbations, early stop)."""
    cfg = config or FitnessConfig()
    floor = cfg.criterion_floor
    return _scored(*check_weights(weights), cfg, 0.0, 0.0, floor, floor, 0.0, 0.0, 0.0, floor)
