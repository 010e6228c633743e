"""``biped analyze``: does the gait enter a limit cycle?  Fixed point, convergence, Floquet multipliers.

The paper says the learned robot "enters an optimum limit cycle in a finite
time" but watched it for 5.5 s.  :func:`analyze` walks the robot much longer
(30 s by default) and checks the claim the way a limit cycle is defined: the
walk's Poincaré map (:mod:`biped.sim.section`) has a fixed point, the section
points reach it and stay there, and the map's linearisation there (the
Floquet multipliers, :mod:`biped.analysis.floquet`) contracts.

Every choice (the section, the norm, the tolerance, the fixed point, why
finite-difference steps are delicate on a 3 ms controller, the principal and
the local multipliers, and how to read them) is explained in
``docs/limit_cycle.md``.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from biped.analysis.floquet import (FloquetResult, convergence, floquet, multiplier_interval, principal_floquet,
                                    scaled_distance)
from biped.analysis.step_control import input_jacobian
from biped.control.gains import Gains, load_gains
from biped.control.modulation import OffsetModulator
from biped.errors import BipedError, check_count, check_finite_number
from biped.sim import gait
from biped.sim.config import SimConfig
from biped.sim.section import (COORDINATES, N_MECHANICAL, SCALE, SECTION_NAMES, SECTION_SCALE, StepMap, schedule,
                               section_point, section_vector, state_at)
from biped.sim.state import SimState
from biped.sim.trajectory import QPOS_NAMES, TORQUE_NAMES, Trajectory

DURATION = 30.0  # s, the default walk analysed
TOLERANCE = 1.0  # scaled RMS distance: about 1.5 control ticks of motion at the section
MIN_TAIL = 4  # section points at least in the tail, and after the converged step
FD_STEP = 1.0  # finite-difference step, in the tail's standard deviations along a direction
FD_POINTS = 4  # step multiples per side of each least-squares slope
PINNED = 0.1  # SCALE units: a direction the tail spreads less in is left out
LOCAL_STEP = 1e-4  # local central-difference step, in SCALE units
LOCAL_RETRIES = 4  # times a local step is divided by 4 while an event moves by a tick


def local_floquet(gains: Gains | str, base: SimState, sim: SimConfig | None = None, *, horizon: float = 5.0) -> FloquetResult:
    """The local linearisation of the one-step map at section state ``base``, in SCALE units.

    Central differences with steps of :data:`LOCAL_STEP`, accepted only where
    both perturbed steps keep every event on the base step's tick (else the
    step is divided by 4, up to :data:`LOCAL_RETRIES` times, and a one-sided
    difference is used if one side keeps them).
    """
    gains = load_gains(gains)
    probe = StepMap(gains, base, sim or SimConfig(), horizon, schedule=())
    z0 = section_point(base) / SCALE
    step_map = dataclasses.replace(probe, schedule=schedule(probe.run(z0)))
    return floquet(step_map, z0, np.full(z0.size, LOCAL_STEP), points=1, retries=LOCAL_RETRIES)


# --- the analysis ----------------------------------------------------------------------


@dataclasses.dataclass
class CycleAnalysis:
    """What :func:`analyze` found (distances in the scaled RMS norm of the module doc).

    Attributes:
      converged: the section points reached the fixed point and stayed within ``tolerance``.
      converged_step: the first section index (0 = first exchange) from which they stay, or None.
      reason: one line saying why (or that) the walk converged.
      fixed_point: coordinate name -> value (m, rad, m/s, rad/s, N, rad s); {} without a tail.
      floquet_multipliers: complex, largest magnitude first ([] without a tail).
      max_floquet: their largest magnitude, or None.
      max_floquet_interval: 16-84 % range of max |lambda| within the slopes' errors, or None.
      stable: every multiplier has magnitude below 1.
      dominant_mode: coordinate name -> component of the largest multiplier's mode (max +1).
      local_multipliers, max_local_floquet: the local (one tick pattern) linearisation.
      distances: each section point's distance to the fixed point.
      tolerance: the convergence tolerance.
      band: RMS distance of the tail's points to the fixed point; tick_motion: median
        distance a section point moves in one control tick.
      tail_start: index of the first tail point.
      step_lengths_m, step_periods_s: per step, from the previous exchange (or the start).
      speed_mps, cost_of_transport: over the tail (None without one).
      summary: the walk's trajectory summary.
      fd: how the multipliers were computed.
      trajectory: the walk (full record; not serialised).
    """

    converged: bool
    converged_step: int | None
    reason: str
    summary: dict[str, Any]
    tolerance: float
    step_lengths_m: list[float]
    step_periods_s: list[float]
    fixed_point: dict[str, float] = dataclasses.field(default_factory=dict)
    floquet_multipliers: list[complex] = dataclasses.field(default_factory=list)
    max_floquet: float | None = None
    max_floquet_interval: tuple[float, float] | None = None
    stable: bool = False
    dominant_mode: dict[str, float] = dataclasses.field(default_factory=dict)
    local_multipliers: list[complex] = dataclasses.field(default_factory=list)
    max_local_floquet: float | None = None
    distances: list[float] = dataclasses.field(default_factory=list)
    band: float | None = None
    tick_motion: float | None = None
    tail_start: int | None = None
    speed_mps: float | None = None
    cost_of_transport: float | None = None
    fd: dict[str, Any] = dataclasses.field(default_factory=dict)
    trajectory: Trajectory | None = dataclasses.field(default=None, repr=False)

    @property
    def steps(self) -> int:
        """The steps the analysed walk took (its summary's ``steps``)."""
        return int(self.summary["steps"])

    def cycle_mean(self, per_step: Sequence[float]) -> float | None:
        """The mean of a per-step list over the tail (over every step without a tail)."""
        if isinstance(per_step, (str, bytes, dict)) or np.ndim(per_step) != 1:  # a scalar was an IndexError
            raise BipedError(f"cycle_mean takes a per-step list of numbers (step_lengths_m, step_periods_s), "
                             f"got {type(per_step).__name__} {per_step!r:.40}")
        values = per_step[self.tail_start :] if self.tail_start is not None else per_step
        return float(np.mean(values)) if len(values) else None

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready mapping: multipliers as [re, im] pairs (and magnitudes), NaN as None."""

        def pairs(values):
            return [[_num(v.real), _num(v.imag)] for v in values]

        return {
            "converged": self.converged,
            "converged_step": self.converged_step,
            "reason": self.reason,
            "max_floquet": _num(self.max_floquet),
            "max_floquet_interval": None if self.max_floquet_interval is None else [_num(v) for v in self.max_floquet_interval],
            "stable": self.stable,
            "floquet_multipliers": pairs(self.floquet_multipliers),
            "floquet_magnitudes": [_num(abs(v)) for v in self.floquet_multipliers],
            "dominant_mode": {k: _num(v) for k, v in self.dominant_mode.items()},
            "max_local_floquet": _num(self.max_local_floquet),
            "local_multipliers": pairs(self.local_multipliers),
            "fixed_point": {k: _num(v) for k, v in self.fixed_point.items()},
            "tolerance": self.tolerance,
            "band": _num(self.band),
            "tick_motion": _num(self.tick_motion),
            "distances": [_num(v) for v in self.distances],
            "tail_start": self.tail_start,
            "steps": self.steps,
            "step_length_m": _num(self.cycle_mean(self.step_lengths_m)),
            "step_period_s": _num(self.cycle_mean(self.step_periods_s)),
            "step_lengths_m": [_num(v) for v in self.step_lengths_m],
            "step_periods_s": [_num(v) for v in self.step_periods_s],
            "speed_mps": _num(self.speed_mps),
            "cost_of_transport": _num(self.cost_of_transport),
            "summary": self.summary,
            "fd": self.fd,
        }


def _num(value) -> float | None:
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None


def _energy(traj: Trajectory, t_start: float, t_end: float) -> float:
    """Eq. (9) over the ticks in [t_start, t_end) (at most to the last recorded state): sum |tau dtheta|, J."""
    i0, i1 = np.searchsorted(traj.time, [t_start - 1e-9, t_end - 1e-9])
    i1 = min(int(i1), len(traj.time) - 1)  # a cycle that ends on the last tick: its end angle is that tick's start
    columns = [QPOS_NAMES.index(name) for name in TORQUE_NAMES]
    angles = traj.qpos[i0 : i1 + 1, columns]
    return float(gait.motor_work_terms(traj.torque[i0:i1], angles).sum())


def analyze(
    gains: Gains | str,
    *,
    duration: float = DURATION,
    sim: SimConfig | None = None,
    tolerance: float = TOLERANCE,
    fd_step: float = FD_STEP,
    fd_points: int = FD_POINTS,
    local: bool = True,
    seed: int = 0,
) -> CycleAnalysis:
    """Walks the robot for ``duration`` s and analyses its walking cycle (see the module doc).

    Args:
      gains: the controller's gains, or a name or file for :func:`load_gains`.
      duration: s of walking (the paper's 5.5 s is too short to tell).
      sim: robot, controller, initial condition and slope (its episode
        duration and pushes are not used); default: the gain set's settings
        (:meth:`biped.sim.config.SimConfig.for_gains`), as on the command line.
      tolerance: convergence tolerance, scaled RMS distance (> 0).
      fd_step: finite-difference step, in the tail's standard deviations (> 0).
      fd_points: step multiples per side of each slope (>= 1).
      local: also compute the local multipliers (about 50 more one-step runs).
      seed: for the redrawn Jacobians of ``max_floquet_interval``.

    Returns:
      :class:`CycleAnalysis`.  A walk that falls, or is too short to have a
      tail, gives ``converged=False`` and the reason, never an exception.

    Raises:
      BipedError: for bad arguments (unknown gains, a duration <= 0, ...).
    """
    from biped.sim.simulate import simulate

    gains = load_gains(gains)
    duration = check_finite_number(duration, "duration")
    if duration <= 0:
        raise BipedError(f"duration must be > 0 s, got {duration}")
    tolerance = check_finite_number(tolerance, "tolerance")
    if tolerance <= 0:
        raise BipedError(f"tolerance must be > 0, got {tolerance}")
    fd_step = check_finite_number(fd_step, "fd_step")
    if fd_step <= 0:
        raise BipedError(f"fd_step must be > 0, got {fd_step}")
    # checked before the walk, not where they are used: a walk that does not converge never read them ('x' was taken)
    fd_points = check_count(fd_points, "fd_points")
    seed = check_count(seed, "analyze's seed", minimum=0)
    if not isinstance(local, (bool, np.bool_)):
        raise BipedError(f"analyze's local must be True or False, got {type(local).__name__} {local!r:.40}")
    if sim is not None and not isinstance(sim, SimConfig):  # 'x' was an AttributeError, {} taken as not given
        raise BipedError(f"analyze's sim must be a SimConfig (SimConfig.for_gains(gains)) or None, got {type(sim).__name__} {sim!r:.40}")
    sim = sim or SimConfig.for_gains(gains)  # the gain set's robot, controller and start, as on the command line
    traj = simulate(
        gains, duration=duration, spec=sim.robot, controller=sim.controller, initial=sim.initial,
        slope_deg=sim.episode.slope_deg, record="full",
    )  # fmt: skip
    summary, states = traj.summary, traj.exchange_states
    rows = np.minimum(np.searchsorted(traj.time, [s.time - 1e-9 for s in states]).astype(int), max(0, traj.time.size - 1))
    times = np.array([s.time for s in states])
    ankle_x = traj.support_ankle_x[rows] if states else np.zeros(0)
    start_x = traj.support_ankle_x[0] if traj.time.size else 0.0
    result = CycleAnalysis(
        converged=False, converged_step=None, reason="", summary=summary, tolerance=tolerance,
        step_lengths_m=np.diff(np.concatenate([[start_x], ankle_x])).tolist(),
        step_periods_s=np.diff(np.concatenate([[0.0], times])).tolist(), trajectory=traj,
    )  # fmt: skip
    supports = [s.controller.state.support for s in states]
    repeated = [k for k in range(len(supports) - 1) if supports[k] == supports[k + 1]]
    if repeated:
        result.reason = f"the support did not alternate at exchanges {repeated[0]} and {repeated[0] + 1}"
        return result
    if summary["fell"]:
        result.reason = (
            f"fell at {summary['balance_time_s']:.2f} s ({summary['fall_reason']}) after {summary['steps']} steps, "
            "before settling into a cycle"
        )
        return result
    if len(states) < 2 * MIN_TAIL:
        result.reason = (
            f"only {len(states)} support exchanges in {duration:g} s; {2 * MIN_TAIL} are needed to find a fixed "
            "point and see the walk stay there (walk longer)"
        )
        return result

    points = np.array([section_point(s) for s in states])
    tail_start = len(points) // 2
    tail = points[tail_start:]
    center = tail.mean(axis=0)
    conv = convergence(points[:, :N_MECHANICAL], center[:N_MECHANICAL], SECTION_SCALE, tolerance=tolerance, min_tail=MIN_TAIL)
    band = float(np.sqrt(np.mean(conv.distances[tail_start:] ** 2)))
    moved = [
        scaled_distance(section_vector(s.replace(qpos=traj.qpos[r + 1], qvel=traj.qvel[r + 1])), section_vector(s), SECTION_SCALE)[0]
        for s, r in zip(states, rows)
        if r + 1 < traj.time.size
    ]
    tick_motion = float(np.median(moved)) if moved else None
    t0, t1, x0, x1 = times[tail_start], times[-1], ankle_x[tail_start], ankle_x[-1]
    result.speed_mps = float((x1 - x0) / (t1 - t0))
    energy = _energy(traj, t0, t1)
    result.cost_of_transport = gait.cost_of_transport(energy, x1 - x0, sim.robot.total_mass, sim.robot.gravity)
    result.converged, result.converged_step = conv.converged, conv.converged_step
    result.distances = conv.distances.tolist()
    result.fixed_point = dict(zip(COORDINATES, center.tolist()))
    result.band, result.tick_motion, result.tail_start = band, tick_motion, tail_start
    tick_text = "" if tick_motion is None else f", one tick moves {tick_motion:.2f}"
    if conv.converged:
        result.reason = (
            f"from step {conv.converged_step} of {len(points)} every section point stays within {tolerance:g} of "
            f"the fixed point (tail band {band:.2f}{tick_text})"
        )
    else:
        last = int(np.flatnonzero(~(conv.distances <= tolerance))[-1])
        result.reason = (
            f"the section points do not settle within {tolerance:g} of the fixed point: the tail jitters in a band "
            f"of {band:.2f}{tick_text}; step {last} of {len(points)} is still {conv.distances[last]:.2f} away"
        )

    # --- the Floquet multipliers around the fixed point ---
    nearest = tail_start + int(np.argmin(conv.distances[tail_start:]))
    base = states[nearest]
    horizon = float(5 * max(result.step_periods_s[tail_start:]) + 1.0)
    step_map = StepMap(gains, base, sim, horizon)
    z_center = center / SCALE

    def mechanical_map(zm):
        z = z_center.copy()
        z[:N_MECHANICAL] = zm
        y = step_map(z)
        return None if y is None else y[:N_MECHANICAL]

    principal = principal_floquet(
        mechanical_map, z_center[:N_MECHANICAL], tail[:, :N_MECHANICAL] / SECTION_SCALE,
        min_spread=PINNED, step=fd_step, points=fd_points,
    )  # fmt: skip
    loc = local_floquet(gains, base, sim, horizon=horizon) if local or not principal.spreads.size else None
    if loc is not None:
        result.local_multipliers = loc.multipliers.tolist()
        result.max_local_floquet = _num(loc.max_multiplier)
    if principal.spreads.size:
        lin = principal.result
        result.max_floquet_interval = multiplier_interval(lin, seed=seed)
        result.dominant_mode = dict(zip(SECTION_NAMES, principal.mode(0).tolist())) if not lin.failed else {}
        method = (
            f"least-squares slopes along the tail's {principal.spreads.size} principal directions "
            f"(spread >= {PINNED:g}), at +-1..{fd_points} x {fd_step:g} x the spread"
        )
    else:
        lin = loc
        method = "local central differences (the tail does not spread: the cycle repeats exactly)"
    result.floquet_multipliers = lin.multipliers.tolist()
    result.max_floquet = _num(lin.max_multiplier)
    result.stable = bool(lin.multipliers.size) and bool(np.all(np.abs(lin.multipliers) < 1))
    result.fd = {
        "method": method,
        "directions": principal.spreads.size,
        "pinned_directions": principal.pinned,
        "spreads": principal.spreads.tolist(),
        "evaluations": lin.evaluations,
        "failed": list(lin.failed),
        "residual": _num(np.sqrt(np.mean(lin.residual**2))) if lin.residual.size else None,
        "jacobian": [[_num(v) for v in row] for row in lin.jacobian],
        "directions_matrix": {name: [_num(v) for v in row] for name, row in zip(SECTION_NAMES, principal.directions)},
        "base_time_s": base.time,
        "base_distance": _num(conv.distances[nearest]),
    }
    if loc is not None:
        result.fd["local"] = {
            "method": f"central differences at the base state, steps {LOCAL_STEP:g} SCALE, divided by 4 "
            f"(up to {LOCAL_RETRIES} times) while an event moves by a tick",
            "evaluations": loc.evaluations,
            "failed": [COORDINATES[j] for j in loc.failed],
        }
    return result


# --- the return map's Jacobian in per-step parameter offsets ------------------------------


class ParamOffsets(OffsetModulator):
    """Constant offsets of named PARAMS entries from an episode's first tick (a step held with other parameters)."""

    def __init__(self, names: Sequence[str], offset: Sequence[float]):
        super().__init__(names)
        self.value = np.asarray(offset, dtype=float)

    def at_tick(self, tick: int, time: float, params: np.ndarray) -> None:
        if tick == 0:
            self.apply(params, self.value)


def parameter_jacobian(
    gains: Gains | str,
    analysis: CycleAnalysis,
    names: Sequence[str],
    steps: Sequence[float],
    *,
    sim: SimConfig | None = None,
    directions: np.ndarray | None = None,
    points: int = FD_POINTS,
) -> tuple[np.ndarray, tuple[int, ...]]:
    """The one-step map's Jacobian in per-step offsets of the PARAMS entries ``names``, at the fixed point.

    From the analysis' fixed point (its mechanical coordinates and
    controller memory, on the base state its Floquet multipliers were
    computed from), one step is walked with the parameters moved by ``+-k
    steps[j]`` (k = 1..``points``) over the whole step; column ``j`` is the
    least-squares slope (:func:`biped.analysis.step_control.input_jacobian`)
    of the next section point, in SCALE units and projected on
    ``directions`` (17, r) when given, per unit of the parameter.

    Returns:
      ``(jacobian, failed)``: (r or 17, len(names)), and the columns that could not be estimated.

    Raises:
      BipedError: for an analysis without a fixed point.
    """
    from biped.sim.simulate import simulate

    gains = load_gains(gains)
    sim = sim or SimConfig.for_gains(gains)
    if not analysis.fixed_point or "base_time_s" not in analysis.fd or analysis.trajectory is None:
        raise BipedError(f"no fixed point to differentiate at: {analysis.reason}")
    base = next(s for s in analysis.trajectory.exchange_states if s.time == analysis.fd["base_time_s"])
    center = np.array([analysis.fixed_point[name] for name in COORDINATES])
    start = state_at(center, base)
    z_center = center[:N_MECHANICAL] / SECTION_SCALE
    horizon = float(5 * max(analysis.step_periods_s[analysis.tail_start :]) + 1.0)
    project = np.eye(N_MECHANICAL) if directions is None else np.asarray(directions, dtype=float)

    def response(u):
        traj = simulate(
            gains, start=start, duration=horizon, stop_after_steps=1, spec=sim.robot, controller=sim.controller,
            slope_deg=sim.episode.slope_deg, record="fitness", modulators=ParamOffsets(names, u),
        )  # fmt: skip
        end = traj.final_state
        if traj.summary["fell"] or end is None or end.controller.state.support == base.controller.state.support:
            return None
        return project.T @ (section_vector(end) / SECTION_SCALE - z_center)

    return input_jacobian(response, np.zeros(len(names)), steps, points=points)


# --- files -----------------------------------------------------------------------------

ANALYSIS_NAME = "analysis.json"
FIGURE_NAMES = ("phase_portraits.png", "convergence.png", "steps.png")


def write_analysis(analysis: CycleAnalysis, out: Path, *, title: str = "") -> list[Path]:
    """Writes ``analysis.json`` and the figures (:data:`FIGURE_NAMES`) into the folder ``out``."""
    from biped.experiments.artifacts import write_json
    from biped.viz import cycle_plots

    out = Path(out)
    write_json(out / ANALYSIS_NAME, analysis.to_dict())
    paths = [out / ANALYSIS_NAME]
    traj = analysis.trajectory
    if traj is not None and traj.is_full and traj.time.size:
        since = None
        if analysis.tail_start is not None:
            since = traj.exchange_states[analysis.tail_start].time
        elif traj.exchange_states:
            since = traj.exchange_states[max(0, len(traj.exchange_states) - 4)].time
        section_times = [s.time for s in traj.exchange_states]
        paths.append(cycle_plots.phase_portraits(traj.time, traj.qpos, traj.qvel, out / FIGURE_NAMES[0], since=since,
                                                 section_times=section_times, title=title))  # fmt: skip
    paths.append(cycle_plots.convergence_plot(
        analysis.distances, analysis.tolerance, out / FIGURE_NAMES[1], converged_step=analysis.converged_step,
        tail_start=analysis.tail_start, multipliers=analysis.floquet_multipliers,
        local_multipliers=analysis.local_multipliers, tick_motion=analysis.tick_motion, title=title,
    ))  # fmt: skip
    paths.append(cycle_plots.step_plot(analysis.step_lengths_m, analysis.step_periods_s, out / FIGURE_NAMES[2],
                                       tail_start=analysis.tail_start, title=title))  # fmt: skip
    return paths


def _complex_text(values: Sequence[complex], limit: int = 6) -> str:
    shown, seen = [], set()
    for v in values:
        if not np.isfinite(v):
            return "not computed (a finite difference failed)"
        key = (round(v.real, 3), round(abs(v.imag), 3))
        if key in seen:
            continue
        seen.add(key)
        shown.append(f"{v.real:.3f}" if abs(v.imag) < 5e-4 else f"{v.real:.3f}±{abs(v.imag):.3f}j")
        if len(shown) == limit:
            break
    return ", ".join(shown) if shown else "none"


def format_analysis(analysis: CycleAnalysis, *, title: str = "") -> str:
    """A readable multi-line report of :class:`CycleAnalysis`."""
    a = analysis
    s = a.summary
    lines = [title] if title else []
    verdict = (f"converged from step {a.converged_step} of {len(a.step_periods_s)}" if a.converged else "not converged")
    rows = [("verdict", verdict), ("why", a.reason)]
    if a.max_floquet is not None:
        interval = "" if a.max_floquet_interval is None else (
            f" ({a.max_floquet_interval[0]:.2f}..{a.max_floquet_interval[1]:.2f} within the slopes' errors)"
        )
        rows.append(("max |lambda|", f"{a.max_floquet:.3f}{interval}: {'stable' if a.stable else 'NOT stable'}"))
        rows.append(("Floquet multipliers", _complex_text(a.floquet_multipliers)))
        if a.dominant_mode:
            top = sorted(a.dominant_mode.items(), key=lambda kv: -abs(kv[1]))[:4]
            rows.append(("its mode", ", ".join(f"{k} {v:+.2f}" for k, v in top)))
    if a.max_local_floquet is not None:
        rows.append(("local max |lambda|", f"{a.max_local_floquet:.3f} (inside one tick pattern; see the docs)"))
    if a.band is not None:
        rows.append(("band / one tick", f"{a.band:.2f} / {a.tick_motion:.2f} (tolerance {a.tolerance:g}, scaled RMS)"))
    length, period = a.cycle_mean(a.step_lengths_m), a.cycle_mean(a.step_periods_s)
    if length is not None:
        where = "tail mean" if a.tail_start is not None else "mean"
        rows.append(("step", f"{length:.3f} m, {period:.3f} s ({where})"))
    if a.speed_mps is not None:
        cot = "n/a" if a.cost_of_transport is None else f"{a.cost_of_transport:.3f}"
        rows.append(("cycle", f"{a.speed_mps:.3f} m/s, cost of transport {cot} (tail)"))
    status = f"fell at {s['balance_time_s']:.2f} s ({s['fall_reason']})" if s["fell"] else "walked the whole time"
    rows.append(("walk", f"{s['steps']} steps, {s['distance_m']:.2f} m in {s['duration_s']:g} s, {status}"))
    width = max(len(r[0]) for r in rows)
    lines += [f"  {label:<{width}}  {value}" for label, value in rows]
    return "\n".join(lines)
