"""Trajectory: the time series of one simulation and its summary.

Every series is sampled once per control tick (every Ts = 3 ms), at the start
of the tick, before the controller acts; ``torque`` is what the controller
then applied until the next tick.  Row ``i`` is time ``time[i]``.

With ``record="full"`` (the default of :func:`biped.simulate`) every series
is kept.  With ``record="fitness"`` only the series the fitness needs
(``time``, ``torso_pitch``, ``thigh``, ``support``, ``support_ankle_x``,
``work``) are, and the others are ``None``; the summary is the same either
way.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import numpy as np

from biped.errors import BipedError
from biped.inputs import MAX_TRAJECTORY_BYTES, parse_json, read_bytes
from biped.robot.mjcf import SIDES
from biped.robot.physics import actuator_order

#: Names of the columns of ``qpos`` and ``qvel``.
QPOS_NAMES = ("rootx", "rootz", "rooty") + tuple(f"{j}_{s}" for s in SIDES for j in ("hip", "knee", "ankle"))
#: Names of the columns of ``torque``.
TORQUE_NAMES = tuple(f"{joint}_{side}" for joint, side in actuator_order())
#: The summary's keys, in display order.
SUMMARY_KEYS = (
    "steps",
    "distance_m",
    "balance_time_s",
    "fell",
    "fall_reason",
    "energy_J",
    "cost_of_transport",
    "mean_speed_mps",
    "mean_abs_torso_pitch_rad",
    "duration_s",
    "foot_flat_fraction",
    "saturated_fraction",
    "joints_out_of_range",
    "energy_audit",
)

_ARRAYS = (
    "time",
    "torso_pitch",
    "thigh",
    "support",
    "qpos",
    "qvel",
    "torque",
    "contact_force",
    "filtered_force",
    "leg_mode",
    "torso_com",
    "support_ankle_x",
    "work",
)


@dataclasses.dataclass
class Trajectory:
    """One simulated episode.

    Attributes (N ticks; columns of two-leg arrays are (right, left)):
      time: (N,) s.
      torso_pitch: (N,) rad, torso forward lean from vertical.
      thigh: (N, 2) rad, each thigh's angle from vertical, forward positive.
      support: (N,) int, 0 when the right leg supports, 1 the left.
      qpos, qvel: (N, 9) generalised positions and velocities (QPOS_NAMES).
      torque: (N, 4) N m, motor torques (TORQUE_NAMES).
      contact_force: (N, 4) N, heel and toe normal forces (right heel, right
        toe, left heel, left toe).
      filtered_force: (N, 2) N, first-order filtered foot forces.
      leg_mode: (N, 2) int, each leg's :class:`biped.control.fsm.LegMode`.
      torso_com: (N, 2) m, torso COM x and height.
      support_ankle_x: (N,) m, the support leg's ankle x, from where it started.
      work: (N,) J, eq. (9)'s work done by the motors up to the end of each tick.
      summary: steps, distance_m, balance_time_s, fell, fall_reason,
        energy_J, cost_of_transport, mean_speed_mps,
        mean_abs_torso_pitch_rad (rad, the torso's mean lean either way over
        every control tick), duration_s, and the
        gait quality: foot_flat_fraction, saturated_fraction,
        joints_out_of_range (see biped.sim.gait.gait_quality), and
        energy_audit (motor, push, damping, mechanical-energy and remaining
        work in J; see biped.sim.energy).
      info: what produced it (gains, duration_s, control_period_s, push,
        slope_deg), MuJoCo's first warnings (``mujoco_warnings``) and, for a
        diverged episode, what diverged (``divergence``, else None).
      exchange_states: a :class:`biped.sim.state.SimState` at the first tick
        after each support exchange (the walking cycle's Poincaré section).
      final_state: the SimState the episode ended in (None if it diverged).
    """

    time: np.ndarray
    torso_pitch: np.ndarray
    thigh: np.ndarray
    support: np.ndarray
    summary: dict[str, Any]
    support_ankle_x: np.ndarray | None = None
    work: np.ndarray | None = None
    info: dict[str, Any] = dataclasses.field(default_factory=dict)
    qpos: np.ndarray | None = None
    qvel: np.ndarray | None = None
    torque: np.ndarray | None = None
    contact_force: np.ndarray | None = None
    filtered_force: np.ndarray | None = None
    leg_mode: np.ndarray | None = None
    torso_com: np.ndarray | None = None
    # restart points (biped.sim.state.SimState); not saved by save()
    exchange_states: list = dataclasses.field(default_factory=list, repr=False)
    final_state: object | None = dataclasses.field(default=None, repr=False)

    @property
    def is_full(self) -> bool:
        """True if every series was recorded (``record="full"``), False for a fitness-only record."""
        return self.qpos is not None

    def save(self, path: str | Path) -> None:
        """Writes every recorded series and the summary to an ``.npz`` file."""
        from biped.outputs import atomic_open  # a temporary file no link can redirect, then a rename

        path = Path(path)
        if path.suffix != ".npz":  # as numpy.savez names a file
            path = path.with_name(path.name + ".npz")
        arrays = {name: getattr(self, name) for name in _ARRAYS if getattr(self, name) is not None}
        with atomic_open(path, "wb") as stream:
            np.savez_compressed(stream, **arrays, summary=np.array(json.dumps(self.summary)), info=np.array(json.dumps(self.info)))

    @classmethod
    def load(cls, path: str | Path, *, within: str | Path | None = None) -> "Trajectory":
        """Reads a trajectory written by :meth:`save`.

        Args:
          path: the ``.npz`` file.
          within: a folder the file must stay in, links resolved (:func:`biped.inputs.confined`).

        Raises:
          BipedError: if ``path`` is not a regular file, is larger (on disk,
            or as its arrays' headers declare them) than
            :data:`biped.inputs.MAX_TRAJECTORY_BYTES`, or is not a trajectory file.
        """
        from biped.inputs import load_npz

        what = "trajectory file"
        data = read_bytes(path, what=what, max_bytes=MAX_TRAJECTORY_BYTES, within=within)
        files = load_npz(data, source=f"{what} {path}", max_bytes=MAX_TRAJECTORY_BYTES)  # headers checked first
        if "summary" not in files or "info" not in files:
            raise BipedError(f"{path} is not a trajectory written by biped (it has no summary or info)")
        arrays = {name: files[name] for name in _ARRAYS if name in files}
        summary = parse_json(str(files["summary"]), source=f"{path} (its summary)")
        info = parse_json(str(files["info"]), source=f"{path} (its info)")
        return cls(summary=summary, info=info, **arrays)
