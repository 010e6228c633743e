"""The fitness function of section IV.C, equations (6) to (16).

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
  with the setpoint's sign;
* eqs. (11), (16) divide by T_b, which is near zero when the robot falls at
  once: T_b is floored at one control period;
* F_e and F_c are unbounded below (a robot thrashing while it falls burns more
  than P_max, a torso far from a tiny setpoint gives a huge normalised error):
  both are clipped at ``criterion_floor`` (-1), so a runaway term cannot swamp
  the others.  Each is at most 1 by construction.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Mapping, NamedTuple, Sequence

import numpy as np

from biped.errors import BipedError, check_finite_number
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
    setpoint_floor: float = 0.1  # rad, smallest divisor in eqs. (12)-(13)
    criterion_floor: float = -1.0  # lower bound of F_e and F_c

    def __post_init__(self):
        for field in dataclasses.fields(self):
            value = check_finite_number(getattr(self, field.name), f"fitness.{field.name}")
            object.__setattr__(self, field.name, value)
            if field.name != "criterion_floor" and value <= 0:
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
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(mapping) - names)
        if unknown:
            raise BipedError(f"unknown fitness parameter {unknown[0]!r} in {source}; known: {', '.join(sorted(names))}")
        return cls(**mapping)


class Fitness(NamedTuple):
    """The four criteria and the total (all dimensionless)."""

    F_l: float
    F_b: float
    F_e: float
    F_c: float
    F_t: float

    def to_dict(self) -> dict[str, float]:
        return self._asdict()


def check_weights(weights: Sequence[float]) -> tuple[float, float, float, float]:
    """Returns ``weights`` as four finite floats, or raises BipedError."""
    if isinstance(weights, str) or not isinstance(weights, Sequence) or len(weights) != 4:
        raise BipedError(f"weights must be four numbers w_l,w_b,w_e,w_c (e.g. 3,2,1,1), got {weights!r}")
    return tuple(check_finite_number(w, f"weight {name}") for w, name in zip(weights, ("w_l", "w_b", "w_e", "w_c")))


def _normalised_error(angle: np.ndarray, setpoint: float, floor: float) -> np.ndarray:
    """Eqs. (12)-(13): (theta_sp - theta) / theta_sp = 1 - theta / theta_sp.

    The divisor is ``theta_sp`` with its magnitude floored at ``floor``, so a
    setpoint near zero scores the error in units of ``floor`` instead of
    dividing by (nearly) zero.
    """
    divisor = max(abs(setpoint), floor) * (1.0 if setpoint >= 0 else -1.0)
    return (setpoint - angle) / divisor


def controller_iae(traj: Trajectory, theta_sp2: float, theta_sp3: float, *, floor: float) -> tuple[float, float]:
    """Eqs. (14)-(15): the integrals of the absolute normalised hip errors (s).

    IAE_h1 integrates the swing hip's error over whichever leg is not
    supporting (one at a time, so the sum over L and R is that leg's);
    IAE_h2 the support hip's torso error.  Each tick's error is held for one
    control period.
    """
    n = traj.time.size
    if n == 0:
        return 0.0, 0.0
    period = float(traj.info.get("control_period_s", traj.time[1] - traj.time[0] if n > 1 else 0.003))
    swing_thigh = np.where(traj.support == 0, traj.thigh[:, 1], traj.thigh[:, 0])
    iae_h1 = float(np.abs(_normalised_error(swing_thigh, theta_sp2, floor)).sum() * period)
    iae_h2 = float(np.abs(_normalised_error(traj.torso_pitch, theta_sp3, floor)).sum() * period)
    return iae_h1, iae_h2


def fitness(
    traj: Trajectory, *, weights: Sequence[float] = PAPER_WEIGHTS, config: FitnessConfig | None = None
) -> Fitness:
    """Scores one episode with eqs. (6)-(16).

    Args:
      traj: a trajectory from :func:`biped.simulate` (either record mode).
      weights: W = (w_l, w_b, w_e, w_c).
      config: normalisers and guards (default ``FitnessConfig()``).

    Returns:
      :class:`Fitness`, every field finite.
    """
    w_l, w_b, w_e, w_c = check_weights(weights)
    cfg = config or FitnessConfig()
    s = traj.summary
    t_e = float(s["duration_s"])
    period = float(traj.info.get("control_period_s", 0.003))
    t_b = max(float(s["balance_time_s"]), period)
    f_l = float(s["distance_m"]) / cfg.x_max(t_e)
    f_b = float(s["balance_time_s"]) / t_e
    f_e = 1.0 - float(s["energy_J"]) * t_e / (cfg.e_max(t_e) * t_b)
    gains = traj.info["gains"]
    iae_h1, iae_h2 = controller_iae(traj, gains["theta_sp2"], gains["theta_sp3"], floor=cfg.setpoint_floor)
    f_c = 1.0 - (iae_h1 + iae_h2) / (2.0 * t_b)
    f_e = max(f_e, cfg.criterion_floor)
    f_c = max(f_c, cfg.criterion_floor)
    f_t = w_l * f_l + w_b * f_b + w_e * f_e + w_c * f_c
    return Fitness(f_l, f_b, f_e, f_c, f_t)
