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
  power is the cost of transport times m g v; with ``speed_mode = "floor"``
  the target is a least speed, ``F_v = 1 - max(v* - v, 0) / v*`` (1 at any
  speed above it);
* ``transport_weight`` x F_cot, the cost of transport (eq. 9 work over m g d
  of the scored episode) counted down from 1: ``F_cot = 1 - CoT``, clipped at
  ``criterion_floor`` (and the floor for a walk of no distance): energy per
  metre, where F_e is energy per second;
* ``periodic_weight`` x F_p, the periodicity of the walk's Poincaré return
  map (:func:`periodicity`);
* ``upright_weight`` x F_u, how upright the torso is: ``F_u = 1 - mean
  |torso pitch| / upright_scale`` over the scored episode, clipped at
  ``criterion_floor`` (1 for a torso that never leans, 0 at a mean lean of
  ``upright_scale``).

Every criterion is declared once, with :func:`criterion` (its name, label,
equation, weight and its value at a fall at the start), in :data:`CRITERIA`;
:class:`Fitness`, the weight fields of :class:`FitnessConfig`, the run
journal (criteria stored by name), the report and the CLI iterate it.
Adding a criterion is one declaration (and one test against a hand
computation).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Callable, Mapping, NamedTuple, Sequence

import numpy as np

from biped.errors import BipedError, check_finite_number, check_positive, dataclass_from_mapping
from biped.robot.spec import RobotSpec
from biped.sim.gait import cost_of_transport
from biped.sim.section import SECTION_SCALE, section_vector
from biped.sim.trajectory import Trajectory
from biped.settings import setting

PAPER_WEIGHTS = (3.0, 2.0, 1.0, 1.0)  # W = [w_l w_b w_e w_c], section V's final choice
#: The paper's weight vector W, in order: a criterion whose ``weight`` is one of these is weighted by W.
PAPER_WEIGHT_KEYS = ("w_l", "w_b", "w_e", "w_c")
FLOOR = "floor"  # a criterion's value at a fall at the start: FitnessConfig.criterion_floor
#: FitnessConfig.speed_mode's values: F_v two-sided about target_speed, or one-sided below it.
SPEED_MODES = ("target", "floor")


class Measures(NamedTuple):
    """What the criteria of one episode are computed from, measured once (units in the comments).

    ``t_e`` is the scored episode, ``balance`` the balance time over the whole
    simulation (with ``extra_horizon``), ``t_b`` the balance time within the
    scored episode floored at one control period; ``distance`` and
    ``energy`` (eq. 9) are over the scored episode.
    """

    traj: Trajectory
    simulated: float  # s, the simulated duration (scored episode plus extra_horizon)
    t_e: float  # s, the scored episode T_e
    balance: float  # s, balance time over the simulation
    t_b: float  # s, max(min(balance, t_e), period)
    period: float  # s, the control period
    distance: float  # m, the support ankle's progress in the scored episode
    energy: float  # J, eq. (9) in the scored episode
    theta_sp2: float  # rad, the gait angle setpoint the walk used
    theta_sp3: float  # rad, the torso setpoint the walk used


@dataclasses.dataclass(frozen=True)
class Criterion:
    """One criterion function, declared once (see :func:`criterion`); everything else iterates :data:`CRITERIA`.

    Attributes:
      name: its symbol and its key everywhere (``"F_l"``: Fitness field, journal, report, CLI).
      label: what it measures, a few words ("walked length").
      equation: where it comes from ("eq. (7)"; "beyond the paper").
      doc: one line with its formula.
      weight: how it is weighted: one of :data:`PAPER_WEIGHT_KEYS` (the paper's W)
        or the name of its :class:`FitnessConfig` weight field (0 by default).
      compute: ``compute(measures, config) -> float``.
      at_start: its value for an episode that balanced less than one control
        period (and for an episode not simulated, :func:`fall_at_start`): a
        number or :data:`FLOOR` (``criterion_floor``).
      guarded: True if :func:`fitness` replaces ``compute`` by ``at_start``
        for such an episode (False where ``compute`` already gives it).
      lazy: computed only when its weight is non-zero (0 otherwise).
    """

    name: str
    label: str
    equation: str
    doc: str
    weight: str
    compute: Callable[[Measures, "FitnessConfig"], float]
    at_start: float | str = 0.0
    guarded: bool = False
    lazy: bool = False

    @property
    def paper(self) -> bool:
        """True if the paper's W weights it (eq. 6)."""
        return self.weight in PAPER_WEIGHT_KEYS

    def weight_in(self, weights: Sequence[float], config: "FitnessConfig") -> float:
        """Its weight in a run with paper weights ``weights`` (checked) and ``config``."""
        if self.paper:
            return float(weights[PAPER_WEIGHT_KEYS.index(self.weight)])
        return float(getattr(config, self.weight))

    def start_value(self, config: "FitnessConfig") -> float:
        return config.criterion_floor if self.at_start == FLOOR else float(self.at_start)


#: Every criterion, in declaration order (the order of :class:`Fitness` and of eq. 6's sum).
CRITERIA: dict[str, Criterion] = {}


def criterion(name: str, *, label: str, equation: str, weight: str, at_start: float | str = 0.0,
              guarded: bool = False, lazy: bool = False):  # fmt: skip
    """Declares a criterion: decorates its ``compute(measures, config) -> float``, whose
    docstring's first line is the criterion's one-line doc.  Adding a criterion is this
    declaration (its weight field, if not the paper's, appears in FitnessConfig by itself)."""

    def register(compute: Callable[[Measures, "FitnessConfig"], float]) -> Callable:
        if name in CRITERIA or name == "F_t":
            raise ValueError(f"criterion {name!r} is declared twice")
        doc = (compute.__doc__ or "").strip().splitlines()[0] if compute.__doc__ else ""
        CRITERIA[name] = Criterion(name, label, equation, doc, weight, compute, at_start, guarded, lazy)
        return compute

    return register


def _clip(value: float, config: "FitnessConfig") -> float:
    return max(value, config.criterion_floor)


@criterion("F_l", label="walked length", equation="eq. (7)", weight="w_l")
def _walked_length(m: Measures, cfg: "FitnessConfig") -> float:
    """F_l = x_ankle^support / x_max, x_max = max_speed T_e."""
    return m.distance / cfg.x_max(m.t_e)


@criterion("F_b", label="balance keeping", equation="eq. (8)", weight="w_b")
def _balance(m: Measures, cfg: "FitnessConfig") -> float:
    """F_b = T_b / T_e, the balance time over the whole simulation (extra_horizon included)."""
    return m.balance / m.simulated


@criterion("F_e", label="energy consumption", equation="eqs. (9)-(11)", weight="w_e", at_start=FLOOR, guarded=True)
def _energy(m: Measures, cfg: "FitnessConfig") -> float:
    """F_e = 1 - E_sim T_e / (E_max T_b), clipped at criterion_floor."""
    return _clip(1.0 - m.energy * m.t_e / (cfg.e_max(m.t_e) * m.t_b), cfg)


@criterion("F_c", label="controller errors", equation="eqs. (12)-(16)", weight="w_c", at_start=FLOOR, guarded=True)
def _controller_errors(m: Measures, cfg: "FitnessConfig") -> float:
    """F_c = 1 - (IAE_h1 + IAE_h2) / (2 T_b), clipped at criterion_floor."""
    iae_h1, iae_h2 = controller_iae(m.traj, m.theta_sp2, m.theta_sp3, floor=cfg.setpoint_floor, until=m.t_e)
    return _clip(1.0 - (iae_h1 + iae_h2) / (2.0 * m.t_b), cfg)


@criterion("F_f", label="foot flat", equation="beyond the paper", weight="flat_weight", guarded=True)
def _foot_flat(m: Measures, cfg: "FitnessConfig") -> float:
    """F_f = the fraction of stance with the support foot flat."""
    return float(m.traj.summary.get("foot_flat_fraction", 0.0))


@criterion("F_p", label="periodicity", equation="beyond the paper", weight="periodic_weight", guarded=True, lazy=True)
def _periodic(m: Measures, cfg: "FitnessConfig") -> float:
    """F_p = exp(-median distance of consecutive Poincare section points), see periodicity()."""
    return periodicity(m.traj)


@criterion("F_v", label="speed", equation="beyond the paper", weight="speed_weight")
def _speed(m: Measures, cfg: "FitnessConfig") -> float:
    """F_v = 1 - |v - v*| / v*, v the mean speed, v* = target_speed, clipped at criterion_floor (speed_mode
    "floor": 1 - max(v* - v, 0) / v*, walking faster is not penalised); an episode
    with a commanded speed is scored against its own command: the mean over the command's segments of
    1 - |v_k - V_k| / V_k, v_k segment k's speed after settling (the criterion floor where it has none)."""
    segments = m.traj.summary.get("speed_segments")
    if segments:
        return float(np.mean([cfg.criterion_floor if s["measured_mps"] is None else
                              _clip(1.0 - abs(s["measured_mps"] - s["command_mps"]) / s["command_mps"], cfg)
                              for s in segments]))  # fmt: skip
    speed = m.distance / m.t_b if m.balance >= m.period else 0.0
    if cfg.speed_mode == "floor":
        return _clip(1.0 - max(cfg.target_speed - speed, 0.0) / cfg.target_speed, cfg)
    return _clip(1.0 - abs(speed - cfg.target_speed) / cfg.target_speed, cfg)


@criterion("F_cot", label="cost of transport", equation="beyond the paper", weight="transport_weight", at_start=FLOOR)
def _transport(m: Measures, cfg: "FitnessConfig") -> float:
    """F_cot = 1 - E_sim / (m g d), clipped at criterion_floor (the floor for no distance)."""
    default = RobotSpec()  # a trajectory built by hand, without the robot's numbers in its info
    info = m.traj.info
    cot = cost_of_transport(m.energy, m.distance, float(info.get("total_mass_kg", default.total_mass)),
                            float(info.get("gravity", default.gravity)))  # fmt: skip
    return cfg.criterion_floor if cot is None else _clip(1.0 - cot, cfg)


@criterion("F_u", label="upright torso", equation="beyond the paper", weight="upright_weight", at_start=FLOOR,
           guarded=True)  # fmt: skip
def _upright(m: Measures, cfg: "FitnessConfig") -> float:
    """F_u = 1 - mean |torso pitch| / upright_scale over the scored episode, clipped at criterion_floor."""
    n = int(np.searchsorted(m.traj.time, m.t_e - 1e-9))
    pitch = np.abs(m.traj.torso_pitch[:n])
    return _clip(1.0 - float(pitch.mean()) / cfg.upright_scale, cfg) if n else cfg.criterion_floor


#: The paper's four criteria (eq. 6), the ones its figures 4 and 5 compare.
PAPER_CRITERIA = tuple(c.name for c in CRITERIA.values() if c.paper)
#: The weight fields FitnessConfig gets from the criteria beyond the paper's four.
_WEIGHT_FIELDS = tuple(c for c in CRITERIA.values() if not c.paper)


def _with_criterion_weights(cls):
    """Adds a ``float`` weight field (default 0: off) for every criterion weighted outside W."""
    for c in _WEIGHT_FIELDS:
        cls.__annotations__[c.weight] = "float"
        setattr(cls, c.weight, setting(0.0, unit="-", doc=f"weight of {c.name}, {c.label}: {c.doc} (0: off)"))
    return cls


@dataclasses.dataclass(frozen=True)
@_with_criterion_weights
class FitnessConfig:
    """Normalisers and guards of the fitness, and the weights of the criteria beyond the paper's four."""

    max_speed: float = setting(1.1, unit="m/s", doc=(
        "x_max = max_speed T_e, eq. (7)'s 'maximum expected distance that robot could travel during the "
        "simulation time': the fastest mean speed of the 5.5 s walks among 300 random gain sets around p0 "
        "(benchmarks/fitness_constants.py: 1.112 m/s), so x_max = 6.05 m."))  # fmt: skip
    e_max_step: float = setting(18.2, unit="J", doc=(
        "E_max^step, eq. (10): 'the energy consumed in an unstable energy consuming step in which the robot is "
        "falling': the median work (eq. 9) from the last support exchange to the fall over the 223 falling "
        "episodes of that sample (quartiles 12-23 J)."))  # fmt: skip
    max_step_rate: float = setting(15 / 5.5, unit="steps/s", doc=(
        "n / T_e, eq. (10)'s maximum expected number of steps: the most in that sample was 15 steps in 5.5 s."))
    setpoint_floor: float = setting(0.01, unit="rad", doc=(
        "the smallest divisor in eqs. (12)-(13), a tenth of the smallest per-step torso-pitch range of the "
        "shipped gaits (see the module docstring)."))  # fmt: skip
    criterion_floor: float = setting(-1.0, unit="-", doc="lower bound of F_e, F_c, F_v, F_cot and F_u (< 1).")
    extra_horizon: float = setting(0.0, unit="s", doc=(
        "seconds simulated after the scored episode: F_b is scored over the whole horizon, everything else "
        "over the episode, so a gait that just survives the episode loses F_b."))  # fmt: skip
    target_speed: float = setting(0.5, unit="m/s", doc="v* of F_v (used only with a speed_weight).")
    speed_mode: str = setting("target", unit="", doc=(
        '"target": F_v = 1 - |v - v*| / v*, walking faster than target_speed costs as much as walking slower; '
        '"floor": target_speed is a least speed, F_v = 1 - max(v* - v, 0) / v* (1 at or above it, the same '
        "fall-off below it), so a gait may trade speed above v* for a lower cost of transport. An episode with "
        "a commanded speed is scored against its command both ways in either mode."))  # fmt: skip
    upright_scale: float = setting(0.5, unit="rad", doc=(
        "the mean |torso pitch| at which F_u reaches 0: 0.5 rad (29 degrees) lies between an upright walk "
        "(a person's torso stays within a few degrees) and the 0.71 rad (41 degrees) lean of robust-v1."))  # fmt: skip

    def __post_init__(self):
        may_be_zero = ("extra_horizon",) + tuple(c.weight for c in _WEIGHT_FIELDS)
        if not isinstance(self.speed_mode, str) or self.speed_mode not in SPEED_MODES:
            raise BipedError(f"fitness.speed_mode must be one of {', '.join(map(repr, SPEED_MODES))}, "
                             f"got {self.speed_mode!r}")  # fmt: skip
        for field in dataclasses.fields(self):
            if field.name == "speed_mode":
                continue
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

    def to_dict(self) -> dict[str, float | str]:
        """Every field by name, as ``[fitness]`` takes them; ``speed_mode`` only when it is not "target" (it
        came after runs were journalled: an older run's settings, and so its journal's identity, are unchanged)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)
                if f.name != "speed_mode" or self.speed_mode != "target"}  # fmt: skip

    def x_max(self, duration: float) -> float:
        """m, eq. (7)'s normaliser for an episode of ``duration`` s."""
        return _finite(self.max_speed * check_positive(duration, "an episode's duration"), "x_max", duration)

    def e_max(self, duration: float) -> float:
        """J, eq. (10): E_max^step times the expected number of steps n."""
        return _finite(self.e_max_step * self.max_step_rate * check_positive(duration, "an episode's duration"), "E_max",
                       duration)

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any], *, source: str = "fitness") -> "FitnessConfig":
        """Builds the config from a ``[fitness]`` table (unknown keys are errors)."""
        return dataclass_from_mapping(cls, mapping, what="fitness parameter", source=source)


def _finite(value: float, name: str, duration: Any) -> float:
    """``value`` if it is finite; else one BipedError line (a duration so long the normaliser overflows)."""
    if not math.isfinite(value):
        raise BipedError(f"{name} of a {duration!r} s episode is beyond the float range; give a shorter duration")
    return value


_FitnessFields = NamedTuple("_FitnessFields", [(name, float) for name in CRITERIA] + [("F_t", float)])


class Fitness(_FitnessFields):
    """Every criterion of :data:`CRITERIA` (in its order) and the total F_t, all dimensionless.

    A criterion beyond the paper's four counts in F_t only with a non-zero
    weight (its FitnessConfig field); F_p is computed only then.
    """

    __slots__ = ()

    def to_dict(self) -> dict[str, float]:
        """``{name: value}``, the criteria then F_t."""
        return self._asdict()

    def criteria(self) -> dict[str, float]:
        """``{name: value}`` of the criteria alone (no F_t)."""
        return {name: getattr(self, name) for name in CRITERIA}


def check_weights(weights: Sequence[float]) -> tuple[float, float, float, float]:
    """Returns ``weights`` as four finite floats, or raises BipedError."""
    if isinstance(weights, str) or not isinstance(weights, Sequence) or len(weights) != 4:
        raise BipedError(f"weights must be four numbers w_l,w_b,w_e,w_c (e.g. 3,2,1,1), got {weights!r}")
    checked = tuple(check_finite_number(w, f"weight {name}") for w, name in zip(weights, PAPER_WEIGHT_KEYS))
    for w, name in zip(checked, PAPER_WEIGHT_KEYS):  # as the extra criteria's weights: each F_i is higher-is-better
        if w < 0:
            raise BipedError(f"weight {name} is {w:g}: a weight must be >= 0 (a negative one rewards the gait for doing "
                             f"worse on its criterion); give 0 to leave the criterion out")  # fmt: skip
    if not any(checked):
        raise BipedError("weights 0,0,0,0 make every gait score 0 (nothing to learn); give at least one non-zero weight")
    return checked


def weights_label(weights: Sequence[float]) -> str:
    """``[3 2 1 1]``, as the paper writes a weight vector."""
    return "[" + " ".join(f"{float(w):g}" for w in weights) + "]"


def weighted(weights: Sequence[float], config: "FitnessConfig") -> dict[str, float]:
    """``{criterion name: weight}`` of the criteria that carry weight in a run (non-zero only)."""
    w = check_weights(weights)
    return {c.name: c.weight_in(w, config) for c in CRITERIA.values() if c.weight_in(w, config)}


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


def measures(traj: Trajectory, config: FitnessConfig) -> Measures:
    """The :class:`Measures` of one episode's trajectory (see :func:`fitness`)."""
    s = traj.summary
    simulated = float(s["duration_s"])
    t_e = simulated - config.extra_horizon  # the scored episode
    if t_e <= 0:
        raise BipedError(
            f"the episode ({simulated} s) is no longer than fitness.extra_horizon ({config.extra_horizon} s); "
            "simulate the scored duration plus the horizon"
        )
    period = float(traj.info.get("control_period_s", 0.003))
    balance = float(s["balance_time_s"])
    distance, energy = float(s["distance_m"]), float(s["energy_J"])
    if balance > t_e:  # it walked past the scored episode: score its first t_e seconds
        k = int(np.searchsorted(traj.time, t_e - 1e-9))
        distance, energy = float(traj.support_ankle_x[k - 1]), float(traj.work[k - 1])
    gains = traj.info["gains"]
    return Measures(traj, simulated, t_e, balance, max(min(balance, t_e), period), period, distance, energy,
                    gains["theta_sp2"], gains["theta_sp3"])  # fmt: skip


def fitness(
    traj: Trajectory, *, weights: Sequence[float] = PAPER_WEIGHTS, config: FitnessConfig | None = None
) -> Fitness:
    """Scores one episode with eqs. (6)-(16), and the criteria beyond the paper.

    Args:
      traj: a trajectory from :func:`biped.simulate` (either record mode).
        With ``config.extra_horizon`` it must have been simulated for the
        scored episode plus that horizon.
      weights: W = (w_l, w_b, w_e, w_c).
      config: normalisers, guards and gait terms (default ``FitnessConfig()``).

    Returns:
      :class:`Fitness`, every field finite.
    """
    if not isinstance(traj, Trajectory):  # None was "'NoneType' object has no attribute 'summary'"
        raise BipedError(f"fitness scores a biped.simulate trajectory, got {type(traj).__name__} {traj!r:.40}")
    if config is not None and not isinstance(config, FitnessConfig):
        raise BipedError(f"fitness's config must be a FitnessConfig (FitnessConfig.from_mapping(table)) or None, "
                         f"got {type(config).__name__} {config!r:.40}")
    w = check_weights(weights)
    cfg = config or FitnessConfig()
    m = measures(traj, cfg)
    started = m.balance >= m.period  # balanced at least one control period (see the module docstring)
    values = {}
    for c in CRITERIA.values():
        if c.guarded and not started:
            values[c.name] = c.start_value(cfg)
        elif c.lazy and not c.weight_in(w, cfg):
            values[c.name] = 0.0
        else:
            values[c.name] = float(c.compute(m, cfg))
    return _scored(values, w, cfg)


def _scored(values: Mapping[str, float], weights: Sequence[float], cfg: FitnessConfig) -> Fitness:
    """The criteria with their weighted sum, eq. (6) plus the criteria beyond the paper, summed in
    :data:`CRITERIA` order over the non-zero weights."""
    total = 0.0
    for c in CRITERIA.values():
        w = c.weight_in(weights, cfg)
        if w:
            total += w * values[c.name]
    return Fitness(*(float(values[name]) for name in CRITERIA), total)


def with_balance(
    fit: Fitness, f_b: float, *, weights: Sequence[float] = PAPER_WEIGHTS, config: FitnessConfig | None = None
) -> Fitness:
    """``fit`` with its balance criterion F_b replaced by ``f_b`` and F_t summed again (eq. 6)."""
    return _scored({**fit.criteria(), "F_b": float(f_b)}, check_weights(weights), config or FitnessConfig())


def fall_at_start(*, weights: Sequence[float] = PAPER_WEIGHTS, config: FitnessConfig | None = None) -> Fitness:
    """The score of an episode that falls at its very start: every criterion at its ``at_start``
    value (F_e, F_c, F_cot and F_u at ``criterion_floor``, the rest 0), what :func:`fitness`
    gives one that balanced less than one control period and went nowhere.  The objective
    scores an episode it did not simulate with this (biped.sim.config.Perturbations, early stop)."""
    cfg = config or FitnessConfig()
    return _scored({c.name: c.start_value(cfg) for c in CRITERIA.values()}, check_weights(weights), cfg)
