"""What a walk did: the one place that decides "did it walk" (the Task role of dm_control).

Everything that judges or measures a gait asks this module, never computes
it again: the simulation's summary, the fitness, the learning's verdicts, the
automatic start, the optimiser comparison, the limit-cycle analysis and the
robustness test.

* :func:`verdict` / :func:`walks`: "walks", "stands" or "falls";
* :func:`forward_steps`: the steps that moved the robot forward;
* :func:`motor_work_terms`: eq. (9)'s integrand, ``|tau dtheta|`` per motor and tick;
* :func:`cost_of_transport`: eq. (9) work over ``m g d``;
* :func:`gait_quality`: the support foot's flat fraction, saturated torques,
  joints out of range;
* :func:`survived`: a long perturbed walk that is still walking at its end.

Each threshold is a named constant with its unit and reason.
"""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

#: What "walks" means (verdict): no fall, at least one step per WALK_STEP_PERIOD
#: seconds and an average speed of at least WALK_MIN_SPEED.  A gait that
#: shuffles 2 steps and half a metre in 5.5 s "stands".
WALK_STEP_PERIOD = 1.5  # s
WALK_MIN_SPEED = 0.1  # m/s
#: The least mean advance per step for a step to count as a forward step
#: (a tenth of the leg), so stepping in place or backwards does not count.
MIN_STEP_LENGTH = 0.05  # m
#: Below this distance the cost of transport is not defined (it would divide by ~0).
MIN_COT_DISTANCE = 0.01  # m
#: MuJoCo's soft joint stops let a joint press this far into its stop; a
#: joint counts as out of range only past its range by more than this.
RANGE_TOLERANCE = 0.02  # rad
#: A perturbed walk survives if it is still stepping in the last quarter of its duration.
SURVIVAL_TAIL = 0.25  # fraction of the duration


def verdict(summary: Mapping[str, Any]) -> str:
    """"walks", "stands" or "falls": what a gait does with its episode."""
    if summary["fell"]:
        return "falls"
    duration = float(summary.get("duration_s", 5.5))
    walking = summary["steps"] >= duration / WALK_STEP_PERIOD and summary["distance_m"] >= WALK_MIN_SPEED * duration
    return "walks" if walking else "stands"


def walks(summary: Mapping[str, Any]) -> bool:
    """True if :func:`verdict` is "walks"."""
    return verdict(summary) == "walks"


def forward_steps(summary: Mapping[str, Any]) -> int:
    """The steps of a walk that count: at most one per :data:`MIN_STEP_LENGTH` of distance."""
    advance = max(float(summary["distance_m"]), 0.0)
    return int(min(int(summary["steps"]), math.floor(advance / MIN_STEP_LENGTH + 1e-9)))


def motor_work_terms(torque: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Eq. (9)'s integrand: ``|tau_i dtheta_i|`` of every motor over every tick, J.

    Args:
      torque: (N, 4) N m, each tick's motor torques, held over the tick.
      angles: (N + 1, 4) rad, the motor joints' angles at each tick's start
        and at the end of the last one.

    Returns:
      (N, 4): the absolute work of each motor in each tick; eq. (9)'s W is the
      sum of all of them.
    """
    return np.abs(torque * np.diff(angles, axis=0))


def cost_of_transport(energy: float, distance: float, mass: float, gravity: float) -> float | None:
    """Eq. (9) work per weight and distance, ``W / (m g d)``; None below :data:`MIN_COT_DISTANCE`."""
    return energy / (mass * gravity * distance) if distance > MIN_COT_DISTANCE else None


def gait_quality(
    support: np.ndarray,
    touch: np.ndarray,
    saturated: np.ndarray,
    joints: Mapping[str, tuple[np.ndarray, tuple[float, float]]],
    contact_threshold: float,
) -> dict[str, object]:
    """The summary's gait-quality entries.

    * ``foot_flat_fraction``: fraction of ticks (each tick has a support foot,
      so: of stance) with both heel and toe of the support foot touching;
    * ``saturated_fraction``: fraction of ticks in which a torque was clipped
      (commanded beyond a motor's limit or the support ankle's tipping bounds;
      a command at its bound, 0 under a bound of 0 included, is not clipped);
    * ``joints_out_of_range``: the joints that left their range by more than
      :data:`RANGE_TOLERANCE`, as names like ``"ankle_left"``.

    Args:
      support: (N,) 0 while the right leg supports, 1 the left.
      touch: (N, 4) N, heel right, toe right, heel left, toe left.
      saturated: (N,) 1 where a torque was clipped.
      joints: name -> (angles (N,), (low, high) range in rad).
      contact_threshold: N, above which a heel or toe touches.
    """
    if support.shape[0] == 0:
        return {"foot_flat_fraction": 0.0, "saturated_fraction": 0.0, "joints_out_of_range": []}
    left_supports = support == 1
    heel = np.where(left_supports, touch[:, 2], touch[:, 0])
    toe = np.where(left_supports, touch[:, 3], touch[:, 1])
    flat = (heel > contact_threshold) & (toe > contact_threshold)
    out = [
        name
        for name, (column, (low, high)) in joints.items()
        if column.min() < low - RANGE_TOLERANCE or column.max() > high + RANGE_TOLERANCE
    ]
    return {
        "foot_flat_fraction": float(flat.mean()),
        "saturated_fraction": float(saturated.mean()),
        "joints_out_of_range": out,
    }


def plain(value: Any) -> Any:
    """``value`` with every NumPy scalar and array made a plain Python one, recursively.

    A walk's summary is computed partly with NumPy; a fallen walk's held
    ``np.float64`` where a standing one held ``float``, which JSON, ``==``
    against literals and type checks all see.  Dicts, lists and tuples are
    rebuilt (a tuple stays a tuple); NumPy floats become ``float``, integers
    ``int``, booleans ``bool``, arrays lists; everything else is returned as is.

    Args:
      value: a summary, or any JSON-like value.

    Returns:
      The same structure of plain Python values.
    """
    if isinstance(value, dict):
        return {key: plain(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        items = [plain(item) for item in value]
        return tuple(items) if isinstance(value, tuple) else items
    if isinstance(value, np.ndarray):
        return plain(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    return value
