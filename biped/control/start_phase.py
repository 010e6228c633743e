"""The start phase: the first seconds of a walk that starts at any speed (issue 17, target 4; off by default).

Every walk starts from the same posture (biped.sim.initial: the swing thigh 0.25 rad behind, its
knee bent 0.4 rad) with the whole robot turning about the support ankle at the initial
condition's forward speed v0.  A gait learned around the paper's 0.75 m/s start does not start
much faster or slower (docs/explanation/research/starts.md): from 1.0-1.2 m/s the support leg
falls forward before the swing leg gets ahead; from 0.3 m/s the robot rolls back and sits down;
no motor is near its limit in either.  The start phase, ``[controller] start_phase = "speed"``,
measures the hip's forward speed v0 at the walk's first control tick and, for its first
``start_phase_duration`` s, moves four of the controller's parameters by

* ``theta_sp3`` (the torso's lean setpoint, rad) + ``start_phase_torso`` (v0 - v_ref): the torso
  leans back for a slow start and forward for a fast one;
* ``theta_sp2`` (the gait angle, rad) + ``start_phase_gait`` max(0, v0 - v_ref), ``kw2``
  (N m s/rad) + ``start_phase_kw2`` max(0, v0 - v_ref) and ``kp2`` (N m/rad) + ``start_phase_kp2``
  max(0, v0 - v_ref): a faster start takes a longer first step with a faster, stiffer swing;

v_ref = ``start_phase_ref``; then every offset goes back to 0 (:class:`StartPhaseModulator`, an
:class:`~biped.control.modulation.OffsetModulator`, so nothing of it enters the compiled tick).
At v0 = v_ref every offset is 0.  A walk restarted from a saved state (a push or floor step
replayed from an exchange) has no start phase.  The defaults are robust-v1's, fitted by hand on
the referee's start speeds (research/starts/start_phase_law.py): 0.75 m/s, 0.8 s, 0.8 rad per
m/s, 1.4 rad, 8.5 N m s/rad and 67 N m/rad per m/s above 0.75 m/s.
"""

from __future__ import annotations

import numpy as np

from biped.control.modulation import OffsetModulator

#: The parameters the start phase moves, in the order of :func:`start_offsets`.
NAMES = ("theta_sp3", "theta_sp2", "kw2", "kp2")


def start_offsets(v0: float, *, ref: float, torso: float, gait: float, kw2: float, kp2: float) -> tuple[float, ...]:
    """The start phase's offsets on :data:`NAMES` (rad, rad, N m s/rad, N m/rad) for a start at ``v0`` m/s.

    ``torso (v0 - ref)`` on theta_sp3, and ``gait``, ``kw2``, ``kp2`` times ``max(0, v0 - ref)`` on
    theta_sp2, kw2 and kp2 (each coefficient per m/s).
    """
    dv = float(v0) - ref
    fast = max(0.0, dv)
    return (torso * dv, gait * fast, kw2 * fast, kp2 * fast)


class StartPhaseModulator(OffsetModulator):
    """Applies :func:`start_offsets` of the hip's forward speed at the first tick until ``duration`` s later.

    Args:
      ref, duration, torso, gait, kw2, kp2: the ``[controller] start_phase_*`` settings (m/s, s, the
        coefficients per m/s).
    """

    def __init__(self, *, ref: float, duration: float, torso: float, gait: float, kw2: float, kp2: float):
        super().__init__(NAMES)
        self.ref, self.duration = ref, duration
        self.coefficients = {"torso": torso, "gait": gait, "kw2": kw2, "kp2": kp2}
        self.qvel = None
        self.end = None  # s, when the offsets go back to 0 (None: not started or over)

    def bind(self, qvel: np.ndarray) -> None:
        """Reads the hip's forward speed (m/s) from ``qvel[0]`` (the root's velocity along the ground) at the first tick."""
        self.qvel = qvel

    def reset(self, params0: np.ndarray) -> None:
        super().reset(params0)
        self.end = None

    def at_tick(self, tick: int, time: float, params: np.ndarray) -> None:
        if tick == 0:
            v0 = float(self.qvel[0])
            self.apply(params, np.array(start_offsets(v0, ref=self.ref, **self.coefficients)))
            self.end = time + self.duration
        elif self.end is not None and time >= self.end:
            self.apply(params, np.zeros(len(NAMES)))
            self.end = None


def start_phase_modulator(config) -> StartPhaseModulator | None:
    """The start phase of ``config`` (a :class:`~biped.control.config.ControllerConfig`), None when it is off."""
    if config.start_phase == "off":
        return None
    return StartPhaseModulator(ref=config.start_phase_ref, duration=config.start_phase_duration,
                               torso=config.start_phase_torso, gait=config.start_phase_gait,
                               kw2=config.start_phase_kw2, kp2=config.start_phase_kp2)  # fmt: skip
