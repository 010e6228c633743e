"""``biped analyze --design-step-feedback``: design the step-to-step feedback of a gain set from its own limit cycle.

Beyond the paper.  :func:`design_step_feedback` walks the gain set, finds
its limit cycle and the return map's Jacobian ``A`` in the state
(:func:`biped.experiments.cycle.analyze`: along the principal directions
the cycle's section points spread in, in SCALE units), estimates the
Jacobian ``B`` in per-step offsets of a few controller parameters
(:func:`biped.experiments.cycle.parameter_jacobian`: the same directions,
from the same base state), and designs a discrete LQR gain
(:func:`biped.analysis.step_control.dlqr`) with

* ``Q = q I``: every principal direction of the section point (in SCALE
  units: 0.01 m, 0.05 rad, 0.1 m/s, 0.5 rad/s) costs the same;
* ``R = r diag(1 / input_scale^2)``, ``r`` = :data:`R_WEIGHT` = 10: an
  offset of one :data:`INPUT_SCALE` of a parameter costs what ten SCALE
  units of the state do.  The section point jitters by about half a SCALE
  unit from one walk to the next only because events fall on 3 ms ticks;
  with ``r = 1`` the feedback follows that jitter (measured on robust-v1: the
  closed loop's max |Floquet| 0.62 over 30 s and 0.88 over 60 s, open loop
  0.59 and 0.53), with ``r = 10`` it does not (0.39 and 0.43).

The gain, mapped back to the section's physical coordinates, is written
into a copy of the gain set as ``controller.step_feedback``
(:mod:`biped.control.step_feedback`), with the fixed point, the parameter
names and the saturation (:data:`LIMIT_UNITS` input units).  The design and its measurements
are explained in ``docs/explanation/step_feedback.md``.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from biped.analysis.step_control import Dlqr, dlqr
from biped.control.gains import load_gain_set
from biped.control.step_feedback import StepFeedbackConfig
from biped.errors import BipedError, check_finite_number
from biped.experiments.cycle import DURATION, FD_POINTS, TOLERANCE, analyze, parameter_jacobian
from biped.sim.config import SimConfig
from biped.sim.section import N_MECHANICAL, SCALE, SECTION_NAMES

#: The parameters moved by default: the gait angle (where the swing foot lands), the push-off gain
#: (how much energy the step gets) and the torso's setpoint (where the weight sits).
PARAMS_DEFAULT = ("theta_sp2", "kpo", "theta_sp3")
#: A typical per-step offset of each parameter (its unit): the LQR's input unit and the finite-difference
#: step of B.  0.02 rad of gait angle moves the foot about 1 cm (0.5 m leg); 1 N m/rad of kpo is 7 %
#: of robust-v1's 14.3; 0.02 rad of torso setpoint.
INPUT_SCALE = {"theta_sp2": 0.02, "kpo": 1.0, "theta_sp3": 0.02, "omega_sp2": 0.5, "balance_cd": 0.1, "balance_cv": 0.1}
#: The saturation of each offset, in input units: B is measured over +-1..FD_POINTS (4) input units,
#: so a hard push's error cannot move a parameter further than the linear model was measured for.
LIMIT_UNITS = 4.0  # input units
Q_WEIGHT = 1.0  # -, per squared SCALE unit of the state
R_WEIGHT = 10.0  # -, per squared INPUT_SCALE unit of an offset (see the module doc for why not 1)


@dataclasses.dataclass
class StepFeedbackDesign:
    """What :func:`design_step_feedback` found.

    Attributes:
      params: the parameters moved.
      directions: (17, r) the principal directions (SCALE units) the state is reduced to.
      a, b: (r, r) and (r, m), the Jacobians in the reduced state and in the offsets (input units).
      lqr: the design, in those units.
      config: the table shipped with the gain set.
      analysis: the cycle analysis (a :class:`~biped.experiments.cycle.CycleAnalysis`) it started from.
      q, r: the weights.
      input_scale: (m,), each parameter's input unit.
      b_failed: parameters whose column of B could not be estimated.
      tolerance: the cycle's convergence tolerance the design was made with (scaled RMS).
    """

    params: tuple[str, ...]
    directions: np.ndarray
    a: np.ndarray
    b: np.ndarray
    lqr: Dlqr
    config: StepFeedbackConfig
    analysis: Any
    q: float
    r: float
    input_scale: np.ndarray
    b_failed: tuple[str, ...] = ()
    tolerance: float = TOLERANCE

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready record of the design (the Jacobians, weights and multipliers)."""

        def mags(values):
            return [float(abs(v)) for v in values]

        return {
            "params": list(self.params),
            "state_dimension": int(self.a.shape[0]),
            "jacobian_state_shape": list(self.a.shape),
            "jacobian_params_shape": list(self.b.shape),
            "jacobian_state": self.a.tolist(),
            "jacobian_params": self.b.tolist(),
            "q": self.q,
            "r": self.r,
            "input_scale": dict(zip(self.params, self.input_scale.tolist())),
            "lqr_gain_reduced": self.lqr.gain.tolist(),
            "open_loop_magnitudes": mags(self.lqr.open_loop),
            "closed_loop_magnitudes": mags(self.lqr.closed_loop),
            "max_open_loop": self.lqr.max_open_loop,
            "max_closed_loop": self.lqr.max_closed_loop,
            "b_failed": list(self.b_failed),
            "tolerance": self.tolerance,
            "step_feedback": self.config.to_dict(),
        }


def design_step_feedback(
    gains,
    *,
    params: Sequence[str] = PARAMS_DEFAULT,
    sim: SimConfig | None = None,
    duration: float = DURATION,
    q: float = Q_WEIGHT,
    r: float = R_WEIGHT,
    limit_units: float = LIMIT_UNITS,
    points: int = FD_POINTS,
    tolerance: float = TOLERANCE,
) -> StepFeedbackDesign:
    """Designs the step-to-step feedback of ``gains`` on its own limit cycle (see the module doc).

    Args:
      gains: a gain set name, file or Gains.
      params: PARAMS names to move; each needs an :data:`INPUT_SCALE` entry.
      sim: the robot, controller and slope (default: the gain set's settings,
        with any step feedback it already has taken out: the design is of the open loop).
      duration: s, the walk the limit cycle is found on.
      q, r: the LQR weights (> 0).
      limit_units: each offset's saturation, in input units (> 0).
      points: step multiples per side of each column of B.
      tolerance: how close (scaled RMS, > 0) every section point of the walk's tail must stay to the
        fixed point for it to count as a limit cycle (:func:`biped.experiments.cycle.analyze`'s,
        default 1).  With the swing-foot clearance (``push_off_end = "toe-off"``) robust's tail
        stays near its cycle but a step now and then lands 1.5-1.9 away (the event falls on
        another tick), and the default refuses the design; 2 designs it
        (docs/explanation/step_feedback.md, "On the re-shipped robust").

    Raises:
      BipedError: for bad arguments, or a gain set that does not settle into a limit cycle.
    """
    gains = load_gain_set(gains).gains
    params = tuple(params)
    if not params:
        raise BipedError(f"step feedback needs at least one parameter to move; it can move {', '.join(INPUT_SCALE)}")
    for name in params:
        if name not in INPUT_SCALE:  # every one of them is a PARAMS entry (tests/test_step_feedback.py)
            raise BipedError(f"step feedback cannot move {name!r}; it can move {', '.join(INPUT_SCALE)}")
    q, r, limit_units = (check_finite_number(v, n) for v, n in ((q, "q"), (r, "r"), (limit_units, "limit_units")))
    if min(q, r, limit_units) <= 0:
        raise BipedError(f"q, r and limit_units must be > 0, got {q}, {r}, {limit_units}")
    sim = sim or SimConfig.for_gains(gains)
    sim = dataclasses.replace(sim, controller=dataclasses.replace(sim.controller, step_feedback=None))
    analysis = analyze(gains, duration=duration, sim=sim, local=False, tolerance=tolerance)
    if not analysis.converged or not analysis.fd.get("directions"):
        hint = "" if analysis.converged else "; a larger tolerance (biped analyze --tolerance) accepts a tail that strays further"
        raise BipedError(f"no limit cycle to design step feedback on: {analysis.reason}{hint}")
    directions = np.array([analysis.fd["directions_matrix"][name] for name in SECTION_NAMES])
    a = np.array(analysis.fd["jacobian"], dtype=float)
    scale = np.array([INPUT_SCALE[name] for name in params])
    b, failed = parameter_jacobian(gains, analysis, params, scale, sim=sim, directions=directions, points=points)
    if failed:
        raise BipedError(f"the step map could not be evaluated with {', '.join(params[j] for j in failed)} moved; "
                         "choose other parameters")  # fmt: skip
    b = b * scale  # per input unit
    design = dlqr(a, b, q * np.eye(a.shape[0]), r * np.eye(len(params)))
    # u / scale = -K V^T (x - x*) / SCALE  =>  u = -(diag(scale) K V^T diag(1 / SCALE)) (x - x*)
    physical = (scale[:, None] * design.gain) @ directions.T / SCALE[:N_MECHANICAL]
    center = [analysis.fixed_point[name] for name in SECTION_NAMES]
    config = StepFeedbackConfig(
        params=params, coordinates=tuple(SECTION_NAMES), fixed_point=tuple(center),
        gain=tuple(tuple(float(v) for v in row) for row in physical), limit=tuple(float(v) for v in limit_units * scale),
    )  # fmt: skip
    return StepFeedbackDesign(params, directions, a, b, design, config, analysis, q, r, scale,
                              tuple(params[j] for j in failed), analysis.tolerance)  # fmt: skip


def _setting_tables(sim: SimConfig) -> dict[str, dict[str, Any]]:
    """``sim``'s robot, controller and initial condition as gain-set setting tables (JSON-ready, every key):
    those tables of :meth:`SimConfig.to_dict`."""
    tables = sim.to_dict()
    return {table: tables[table] for table in ("robot", "controller", "initial")}


def gain_set_with(gains, design: StepFeedbackDesign, *, source: str = "", path: str = "FILE.json",
                  sim: SimConfig | None = None, config_source: str | None = None) -> dict[str, Any]:
    """The JSON object of ``gains``' set with ``controller.step_feedback`` = the design's table (written to ``path``).

    With ``sim`` (what the design walked: the gain set's settings with a config's over them),
    every setting where ``sim`` differs from the gain set's own is written too, so the file
    walks the limit cycle the gain was designed on without the config (``config_source``, for
    the provenance line).
    """
    gain_set = load_gain_set(gains)
    out: dict[str, Any] = {"gains": gain_set.gains.to_dict()}
    for table, values in gain_set.settings.items():
        out[table] = dict(values)
    if sim is not None:
        new, own = _setting_tables(sim), _setting_tables(SimConfig.for_gains(gains))
        for table, values in new.items():
            for key, value in values.items():
                if key != "step_feedback" and value != own[table].get(key):
                    out.setdefault(table, {})[key] = value
    out["controller"] = {**out.get("controller", {}), "step_feedback": design.config.to_dict()}
    name = source or gain_set.source
    out["step_feedback_design"] = {
        "from": name,
        "params": list(design.params),
        "q": design.q,
        "r": design.r,
        "jacobian_state_shape": list(design.a.shape),
        "jacobian_params_shape": list(design.b.shape),
        "max_open_loop": design.lqr.max_open_loop,
        "max_closed_loop": design.lqr.max_closed_loop,
    }
    out["provenance"] = [
        f"biped analyze --gains {name} --design-step-feedback {path}"
        + ("" if design.params == PARAMS_DEFAULT else f" --step-feedback-params {','.join(design.params)}")
        + ("" if design.tolerance == TOLERANCE else f" --tolerance {design.tolerance:g}")
        + ("" if config_source is None else f" --config {config_source}")
        + f"  (the gains and settings are {name}'s"
        + ("" if config_source is None else f", with {config_source}'s where they differ")
        + "; controller.step_feedback is designed from its limit cycle)",
        *(f"{name}: {line}" for line in _provenance(name)),
    ]
    return out


def _provenance(source: str) -> list[str]:
    """The provenance lines of the gain set ``source`` (a shipped name or a file), [] if it has none."""
    from importlib import resources

    from biped.control.gains import named_sets

    try:
        path = resources.files("biped") / "gains" / f"{source}.json" if source in named_sets() else Path(source)
        data = json.loads(path.read_text())
        lines = data.get("provenance", []) if isinstance(data, dict) else []
    except (OSError, ValueError):
        return []
    return [line for line in lines if isinstance(line, str)]


def format_design(design: StepFeedbackDesign, *, title: str = "") -> str:
    """A readable report: the Jacobians' sizes, the multipliers open and closed loop, the gain."""
    d = design

    def mags(values):
        return ", ".join(f"{abs(v):.3f}" for v in values)

    lines = [title] if title else []
    rows = [
        ("limit cycle", d.analysis.reason),
        ("state", f"{d.a.shape[0]} principal directions of the section's 17 coordinates (SCALE units)"),
        ("A (state)", f"{d.a.shape[0]} x {d.a.shape[1]}"),
        ("B (params)", f"{d.b.shape[0]} x {d.b.shape[1]}: {', '.join(d.params)}, per "
         + ", ".join(f"{s:g}" for s in d.input_scale)),
        ("weights", f"Q = {d.q:g} I, R = {d.r:g} I (input units)"),
        ("open loop |lambda|", mags(d.lqr.open_loop)),
        ("closed loop |lambda|", mags(d.lqr.closed_loop)),
        ("max |lambda|", f"{d.lqr.max_open_loop:.3f} -> {d.lqr.max_closed_loop:.3f}"),
        ("saturation", ", ".join(f"{n} +-{v:g}" for n, v in zip(d.params, d.config.limit))),
    ]
    width = max(len(k) for k, _ in rows)
    lines += [f"  {k:<{width}}  {v}" for k, v in rows]
    return "\n".join(lines)


def write_gain_set(path: Path, gains, design: StepFeedbackDesign, *, source: str = "", sim: SimConfig | None = None,
                   config_source: str | None = None) -> Path:
    """Writes :func:`gain_set_with` to ``path`` (JSON)."""
    from biped.experiments.artifacts import write_json

    path = Path(path)
    write_json(path, gain_set_with(gains, design, source=source, path=str(path), sim=sim, config_source=config_source))
    return path
