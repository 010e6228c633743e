"""The controller as an object: one control tick every Ts, on named measurements.

:class:`Controller` wraps :func:`biped.control.tick.control_tick` (the
controller itself, written once on plain arrays) with named inputs
(:class:`~biped.robot.physics.Measurement`) and named state
(:class:`~biped.control.fsm.FsmState`, filtered forces, integrals).  The
simulation loop runs the same tick compiled; this class is how a user or a
test drives the controller by hand.
"""

from __future__ import annotations

import dataclasses

from biped.control import events as ev
from biped.control import tick as T
from biped.control.config import (
    KNEE_HOLD_MODES, LOADING_ANKLE_MODES, LOADING_BRAKE_MODES, MIRROR_STEP_MODES, PUSH_OFF_TIMING_MODES,
    SWING_TIMING_MODES, ControllerConfig,
)  # fmt: skip
from biped.control.fsm import FsmState, Phase
from biped.control.gains import Gains
from biped.control.layout import LEG, LEG_FIELDS, MEASUREMENT, PARAMS, STATE
from biped.errors import BipedError
from biped.robot.physics import Measurement
from biped.robot.spec import RobotSpec

M, S, P = MEASUREMENT.at, STATE.at, PARAMS.at


@dataclasses.dataclass(frozen=True)
class ControllerSnapshot:
    """Everything the controller remembers between ticks.

    Attributes:
      state: the FSM state.
      filtered_force: (right, left) filtered foot forces, N.
      integrals: (support hip, swing hip, swing ankle) error integrals, rad s.
      airborne_time: s since a foot last touched the ground.
      release_time: s since the swing leg became ready (RELEASE), the clock of
        retraction (``[controller] retraction``; 0 while it is off).
    """

    state: FsmState
    filtered_force: tuple[float, float]
    integrals: tuple[float, float, float]
    airborne_time: float
    release_time: float = 0.0

    def to_array(self) -> list[float]:
        """The tick's memory vector (layout STATE)."""
        st = [0.0] * STATE.size
        st[S.support] = 0.0 if self.state.support == "right" else 1.0
        st[S.phase] = float(self.state.phase)
        st[S.steps] = float(self.state.steps)
        st[S.force_right], st[S.force_left] = self.filtered_force
        st[S.i_support_hip], st[S.i_swing_hip], st[S.i_swing_ankle] = self.integrals
        st[S.airborne] = self.airborne_time
        st[S.release_time] = self.release_time
        return st

    @classmethod
    def from_array(cls, st) -> "ControllerSnapshot":
        state = FsmState(
            support="right" if st[S.support] == 0 else "left",
            phase=Phase(int(st[S.phase])),
            steps=int(st[S.steps]),
        )
        return cls(
            state=state,
            filtered_force=(float(st[S.force_right]), float(st[S.force_left])),
            integrals=(float(st[S.i_support_hip]), float(st[S.i_swing_hip]), float(st[S.i_swing_ankle])),
            airborne_time=float(st[S.airborne]),
            release_time=float(st[S.release_time]),
        )


def controller_params(gains: Gains, config: ControllerConfig, spec: RobotSpec) -> list[float]:
    """The parameter vector of :func:`~biped.control.tick.control_tick` (layout PARAMS)."""
    p = [0.0] * PARAMS.size
    for name, value in gains.to_dict().items():
        p[getattr(P, name)] = value
    p[P.dt] = config.control_period
    p[P.alpha] = ev.filter_alpha(config.control_period, config.force_filter_tau)
    p[P.contact] = config.contact_threshold
    p[P.lean_tol] = config.ready_lean_tolerance
    p[P.knee_tol] = config.knee_stretched_tolerance
    p[P.fall_height] = config.fall_height_fraction * spec.standing_torso_com_height
    p[P.max_airborne] = config.max_airborne_time
    p[P.dorsi] = config.support_ankle_dorsi_limit
    p[P.plantar] = config.support_ankle_plantar_limit
    p[P.load_bound] = 1.0 if config.support_ankle_bound == "load" else 0.0
    p[P.cop_margin] = config.cop_margin
    p[P.hip_limit] = spec.hip_torque_limit
    p[P.ankle_limit] = spec.ankle_torque_limit
    p[P.toe_lever] = spec.toe_lever
    p[P.heel_lever] = spec.heel_lever
    p[P.ankle_stiffness] = spec.ankle_stiffness
    p[P.ankle_damping] = spec.ankle_damping
    p[P.retraction] = 1.0 if config.retraction == "release" else 0.0
    p[P.retraction_rate] = config.retraction_rate
    p[P.retraction_delay] = config.retraction_delay
    p[P.balance] = 1.0 if config.balance_feedback == "swing-hip" else 0.0
    p[P.balance_cd] = config.balance_cd
    p[P.balance_cv] = config.balance_cv
    p[P.leg_length] = spec.thigh_length + spec.shank_length
    p[P.torso_carry] = 1.0 if config.torso_integral == "walk" else 0.0
    p[P.torso_kd] = config.torso_damping
    p[P.swing_timing] = float(SWING_TIMING_MODES.index(config.swing_timing))
    p[P.swing_timing_gain] = config.swing_timing_gain
    p[P.swing_timing_gain_below] = config.swing_timing_gain_below
    p[P.swing_timing_ref] = config.swing_timing_ref
    p[P.g_over_l] = spec.gravity / (spec.thigh_length + spec.shank_length)
    p[P.push_off_toe_off] = 1.0 if config.push_off_end == "toe-off" else 0.0
    p[P.swing_pitch] = config.swing_foot_pitch
    p[P.push_off_timing] = float(PUSH_OFF_TIMING_MODES.index(config.push_off_timing))
    p[P.push_off_timing_gain] = config.push_off_timing_gain
    p[P.push_off_timing_ref] = config.push_off_timing_ref
    p[P.loading_ankle] = float(LOADING_ANKLE_MODES.index(config.loading_ankle))
    p[P.loading_ankle_gain] = config.loading_ankle_gain
    p[P.loading_ankle_ref] = config.loading_ankle_ref
    p[P.loading_brake] = float(LOADING_BRAKE_MODES.index(config.loading_brake))
    p[P.loading_brake_gain] = config.loading_brake_gain
    p[P.loading_brake_ref] = config.loading_brake_ref
    p[P.loading_brake_from] = config.loading_brake_from
    p[P.mirror_step] = float(MIRROR_STEP_MODES.index(config.mirror_step))
    p[P.mirror_step_gain] = config.mirror_step_gain
    p[P.mirror_step_offset] = config.mirror_step_offset
    p[P.mirror_step_ref] = config.mirror_step_ref
    p[P.knee_hold] = float(KNEE_HOLD_MODES.index(config.knee_hold))
    p[P.knee_hold_gain] = config.knee_hold_gain
    p[P.knee_hold_threshold] = config.knee_hold_threshold
    return p


def measurement_vector(m: Measurement) -> list[float]:
    """A Measurement as the tick's measurement vector (layout MEASUREMENT)."""
    out = [0.0] * MEASUREMENT.size
    out[M.torso_pitch], out[M.com_z] = m.torso_pitch, m.com_z
    out[M.torso_rate] = m.torso_rate
    for base, leg in ((M.right, m.right), (M.left, m.left)):
        out[base : base + LEG.size] = [getattr(leg, field) for field in LEG_FIELDS]
    return out


class Controller:
    """The paper's finite-state machine of linear controllers.

    Args:
      gains: the 13 learned parameters.
      config: fixed controller constants (defaults: ``ControllerConfig()``).
      spec: the robot, for its weight, fall height, levers and torque limits.

    Call :meth:`step` once per control period with the current measurement;
    it returns the four motor torques (N m) in ``ctrl`` order
    ``(hip_right, ankle_right, hip_left, ankle_left)``.
    """

    def __init__(self, gains: Gains, *, config: ControllerConfig | None = None, spec: RobotSpec | None = None):
        # a name, a dict, {} or None were AttributeErrors from deep in controller_params ({} was the default config)
        for name, value, kind, fix in (("gains", gains, Gains, "biped.load_gains(name) gives them"),
                                       ("config", config, ControllerConfig, "or None for the defaults"),
                                       ("spec", spec, RobotSpec, "or None for the default robot")):  # fmt: skip
            if not isinstance(value, kind) and not (name != "gains" and value is None):
                raise BipedError(f"the Controller's {name} must be a biped.{kind.__name__} ({fix}), got "
                                 f"{type(value).__name__} {value!r:.60}")
        self.gains = gains
        self.config = config or ControllerConfig()
        self.spec = spec or RobotSpec()
        self.params = controller_params(gains, self.config, self.spec)
        self.fall_height = self.params[P.fall_height]
        self.reset()

    def reset(self, state: FsmState | None = None) -> None:
        """Starts a new episode in ``state`` (default: right foot supporting, balanced)."""
        if state is not None and not isinstance(state, FsmState):  # 'x' was an AttributeError, {} and 0 the default
            raise BipedError(f"Controller.reset takes a biped FsmState or None, got {type(state).__name__} {state!r:.40}")
        state = state or FsmState()
        # The support foot starts carrying the robot's weight, the swing foot nothing.
        weight = self.spec.total_mass * self.spec.gravity
        forces = (weight, 0.0) if state.support == "right" else (0.0, weight)
        self.restore(ControllerSnapshot(state, forces, (0.0, 0.0, 0.0), 0.0))

    def snapshot(self) -> ControllerSnapshot:
        """The controller's whole memory, to restart an episode from."""
        return ControllerSnapshot.from_array(self.memory)

    def restore(self, snapshot: ControllerSnapshot) -> None:
        """Puts the controller back in a state taken by :meth:`snapshot`."""
        if not isinstance(snapshot, ControllerSnapshot):  # was an AttributeError
            raise BipedError(f"Controller.restore takes what Controller.snapshot() returned, got {type(snapshot).__name__} "
                             f"{snapshot!r:.40}")
        self.memory = snapshot.to_array()

    def step(self, m: Measurement) -> tuple[float, float, float, float]:
        """Advances the controller by one period and returns the motor torques (N m)."""
        if not isinstance(m, Measurement):  # was an AttributeError
            raise BipedError(f"Controller.step takes a biped Measurement (biped.robot.physics.measure), got "
                             f"{type(m).__name__} {m!r:.40}")
        return T.control_tick(measurement_vector(m), self.memory, self.params)

    # --- named views of the memory ---------------------------------------------------
    @property
    def state(self) -> FsmState:
        """The FSM state after the last tick: phase, support leg and step count."""
        return self.snapshot().state

    @property
    def filtered_force(self) -> dict[str, float]:
        """N, the filtered foot forces."""
        return {"right": self.memory[S.force_right], "left": self.memory[S.force_left]}

    @property
    def airborne_time(self) -> float:
        """s since either foot last touched the ground."""
        return self.memory[S.airborne]

    @property
    def saturated(self) -> bool:
        """Whether the last tick clipped a torque (a motor limit or the tipping bounds)."""
        return self.memory[S.saturated] > 0.0

    @property
    def integral(self) -> dict[tuple[str, str], float]:
        """The integral term of each (joint, side), in rad s (0 for joints without one)."""
        state = self.state
        swing_ankle = self.memory[S.i_swing_ankle] if state.phase in (Phase.BALANCE, Phase.RELEASE) else 0.0
        return {
            ("hip", state.support): self.memory[S.i_support_hip],
            ("hip", state.swing): self.memory[S.i_swing_hip],
            ("ankle", state.support): 0.0,
            ("ankle", state.swing): swing_ankle,
        }
