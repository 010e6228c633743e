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

The fast start, ``[controller] fast_start = "speed"`` (off by default, independent of the start
phase), is a second such modulator for the upright family (:class:`FastStartModulator`): for the
walk's first ``fast_start_duration`` s it moves the swing hip's speed setpoint ``omega_sp2``, the
gait angle ``theta_sp2`` and the support hip's torso gain ``kp3`` by ``fast_start_omega``,
``fast_start_gait`` and ``fast_start_kp3`` times max(0, v0 - ``fast_start_ref``).  Its defaults
(0.75 m/s, 0.3 s, 30 rad/s, 0.8 rad and -60 N m/rad per m/s) start upright-f from every 0.025 m/s
in 0.2-1.2 m/s (docs/explanation/research/upright.md section 6); at and below the reference the
walk is bit for bit the one without it.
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

    names = NAMES  # the PARAMS entries it moves

    def __init__(self, *, ref: float, duration: float, torso: float, gait: float, kw2: float, kp2: float):
        self._setup(ref, duration, {"torso": torso, "gait": gait, "kw2": kw2, "kp2": kp2})

    def _setup(self, ref: float, duration: float, coefficients: dict[str, float]) -> None:
        OffsetModulator.__init__(self, self.names)
        self.ref, self.duration = ref, duration
        self.coefficients = coefficients
        self.qvel = None
        self.end = None  # s, when the offsets go back to 0 (None: not started or over)

    def offsets(self, v0: float) -> tuple[float, ...]:
        """The offsets on :attr:`names` for a start at ``v0`` m/s."""
        return start_offsets(v0, ref=self.ref, **self.coefficients)

    def bind(self, qvel: np.ndarray) -> None:
        """Reads the hip's forward speed (m/s) from ``qvel[0]`` (the root's velocity along the ground) at the first tick."""
        self.qvel = qvel

    def reset(self, params0: np.ndarray) -> None:
        super().reset(params0)
        self.end = None

    def at_tick(self, tick: int, time: float, params: np.ndarray) -> None:
        if tick == 0:
            v0 = float(self.qvel[0])
            self.apply(params, np.array(self.offsets(v0)))
            self.end = time + self.duration
        elif self.end is not None and time >= self.end:
            self.apply(params, np.zeros(len(self.names)))
            self.end = None


#: The parameters the fast start moves, in the order of :func:`fast_start_offsets`.
FAST_NAMES = ("omega_sp2", "theta_sp2", "kp3")


def fast_start_offsets(v0: float, *, ref: float, omega: float, gait: float, kp3: float) -> tuple[float, ...]:
    """The fast start's offsets on :data:`FAST_NAMES` (rad/s, rad, N m/rad) for a start at ``v0`` m/s:
    ``omega``, ``gait`` and ``kp3`` times ``max(0, v0 - ref)`` (each coefficient per m/s)."""
    fast = max(0.0, float(v0) - ref)
    return (omega * fast, gait * fast, kp3 * fast)


class FastStartModulator(StartPhaseModulator):
    """Applies :func:`fast_start_offsets` of the hip's forward speed at the first tick until ``duration`` s later.

    ``[controller] fast_start = "speed"`` (off by default; issue 17, target 4 for the upright family,
    docs/explanation/research/upright.md section 6).  From 0.85 m/s up, upright-f's first swing leg does
    not get ahead of its support leg: the support hip holds the upright torso back against the whole
    robot's initial rotation about the ankle, the hip slows (1.2 -> 0.69 m/s in 0.135 s at a 1.2 m/s
    start) and the swing foot strikes the ground with its knee bent, or its knee folds.  No start phase
    offset on theta_sp3, theta_sp2, kw2 and kp2 starts it there (research/upright_g/screen_wide.jsonl);
    a faster swing setpoint with a softer torso gain for the first 0.3 s does.

    Args:
      ref, duration, omega, gait, kp3: the ``[controller] fast_start_*`` settings (m/s, s, the
        coefficients per m/s).
    """

    names = FAST_NAMES

    def __init__(self, *, ref: float, duration: float, omega: float, gait: float, kp3: float):
        self._setup(ref, duration, {"omega": omega, "gait": gait, "kp3": kp3})

    def offsets(self, v0: float) -> tuple[float, ...]:
        return fast_start_offsets(v0, ref=self.ref, **self.coefficients)


def fast_start_modulator(config) -> FastStartModulator | None:
    """The fast start of ``config`` (a :class:`~biped.control.config.ControllerConfig`), None when it is off."""
    if config.fast_start == "off":
        return None
    return FastStartModulator(ref=config.fast_start_ref, duration=config.fast_start_duration,
                              omega=config.fast_start_omega, gait=config.fast_start_gait,
                              kp3=config.fast_start_kp3)  # fmt: skip


def start_phase_modulator(config) -> StartPhaseModulator | None:
    """The start phase of ``config`` (a :class:`~biped.control.config.ControllerConfig`), None when it is off."""
    if config.start_phase == "off":
        return None
    return StartPhaseModulator(ref=config.start_phase_ref, duration=config.start_phase_duration,
                               torso=config.start_phase_torso, gait=config.start_phase_gait,
                               kw2=config.start_phase_kw2, kp2=config.start_phase_kp2)  # fmt: skip
