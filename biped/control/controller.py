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
from biped.control.config import ControllerConfig
from biped.control.fsm import FsmState, Phase
from biped.control.gains import Gains
from biped.robot.physics import Measurement
from biped.robot.spec import RobotSpec


@dataclasses.dataclass(frozen=True)
class ControllerSnapshot:
    """Everything the controller remembers between ticks.

    Attributes:
      state: the FSM state.
      filtered_force: (right, left) filtered foot forces, N.
      integrals: (support hip, swing hip, swing ankle) error integrals, rad s.
      airborne_time: s since a foot last touched the ground.
    """

    state: FsmState
    filtered_force: tuple[float, float]
    integrals: tuple[float, float, float]
    airborne_time: float

    def to_array(self) -> list[float]:
        """The tick's memory vector (biped.control.tick S_* layout)."""
        st = [0.0] * T.STATE_SIZE
        st[T.S_SUPPORT] = 0.0 if self.state.support == "right" else 1.0
        st[T.S_PHASE] = float(self.state.phase)
        st[T.S_STEPS] = float(self.state.steps)
        st[T.S_FORCE_RIGHT], st[T.S_FORCE_LEFT] = self.filtered_force
        st[T.S_I_SUPPORT_HIP], st[T.S_I_SWING_HIP], st[T.S_I_SWING_ANKLE] = self.integrals
        st[T.S_AIRBORNE] = self.airborne_time
        return st

    @classmethod
    def from_array(cls, st) -> "ControllerSnapshot":
        state = FsmState(
            support="right" if st[T.S_SUPPORT] == 0 else "left",
            phase=Phase(int(st[T.S_PHASE])),
            steps=int(st[T.S_STEPS]),
        )
        return cls(
            state=state,
            filtered_force=(float(st[T.S_FORCE_RIGHT]), float(st[T.S_FORCE_LEFT])),
            integrals=(float(st[T.S_I_SUPPORT_HIP]), float(st[T.S_I_SWING_HIP]), float(st[T.S_I_SWING_ANKLE])),
            airborne_time=float(st[T.S_AIRBORNE]),
        )


def controller_params(gains: Gains, config: ControllerConfig, spec: RobotSpec) -> list[float]:
    """The parameter vector of :func:`~biped.control.tick.control_tick` (P_* layout)."""
    p = [0.0] * T.PARAMS_SIZE
    p[: len(gains.to_vector())] = gains.to_vector().tolist()
    p[T.P_DT] = config.control_period
    p[T.P_ALPHA] = ev.filter_alpha(config.control_period, config.force_filter_tau)
    p[T.P_CONTACT] = config.contact_threshold
    p[T.P_LEAN_TOL] = config.ready_lean_tolerance
    p[T.P_KNEE_TOL] = config.knee_stretched_tolerance
    p[T.P_FALL_HEIGHT] = config.fall_height_fraction * spec.standing_torso_com_height
    p[T.P_MAX_AIRBORNE] = config.max_airborne_time
    p[T.P_DORSI] = config.support_ankle_dorsi_limit
    p[T.P_PLANTAR] = config.support_ankle_plantar_limit
    p[T.P_LOAD_BOUND] = 1.0 if config.support_ankle_bound == "load" else 0.0
    p[T.P_COP_MARGIN] = config.cop_margin
    p[T.P_HIP_LIMIT] = spec.hip_torque_limit
    p[T.P_ANKLE_LIMIT] = spec.ankle_torque_limit
    p[T.P_TOE_LEVER] = spec.toe_lever
    p[T.P_HEEL_LEVER] = spec.heel_lever
    p[T.P_ANKLE_STIFFNESS] = spec.ankle_stiffness
    p[T.P_ANKLE_DAMPING] = spec.ankle_damping
    p[T.P_BALANCE] = 1.0 if config.balance_feedback == "swing-hip" else 0.0
    p[T.P_BALANCE_CD] = config.balance_cd
    p[T.P_BALANCE_CV] = config.balance_cv
    p[T.P_LEG_LENGTH] = spec.thigh_length + spec.shank_length
    return p


def measurement_vector(m: Measurement) -> list[float]:
    """A Measurement as the tick's measurement vector (M_* and L_* layout)."""
    out = [m.torso_pitch, m.com_z]
    for leg in (m.right, m.left):
        out += [
            leg.thigh, leg.thigh_rate, leg.knee, leg.foot, leg.leg, leg.leg_rate,
            leg.ankle, leg.ankle_rate, leg.heel_force, leg.toe_force,
        ]  # fmt: skip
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
        self.gains = gains
        self.config = config or ControllerConfig()
        self.spec = spec or RobotSpec()
        self.params = controller_params(gains, self.config, self.spec)
        self.fall_height = self.params[T.P_FALL_HEIGHT]
        self.reset()

    def reset(self, state: FsmState | None = None) -> None:
        """Starts a new episode in ``state`` (default: right foot supporting, balanced)."""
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
        self.memory = snapshot.to_array()

    def step(self, m: Measurement) -> tuple[float, float, float, float]:
        """Advances the controller by one period and returns the motor torques (N m)."""
        return T.control_tick(measurement_vector(m), self.memory, self.params)

    # --- named views of the memory ---------------------------------------------------
    @property
    def state(self) -> FsmState:
        return self.snapshot().state

    @property
    def filtered_force(self) -> dict[str, float]:
        """N, the filtered foot forces."""
        return {"right": self.memory[T.S_FORCE_RIGHT], "left": self.memory[T.S_FORCE_LEFT]}

    @property
    def airborne_time(self) -> float:
        """s since either foot last touched the ground."""
        return self.memory[T.S_AIRBORNE]

    @property
    def saturated(self) -> bool:
        """Whether the last tick clipped a torque (a motor limit or the tipping bounds)."""
        return self.memory[T.S_SATURATED] > 0.0

    @property
    def integral(self) -> dict[tuple[str, str], float]:
        """The integral term of each (joint, side), in rad s (0 for joints without one)."""
        state = self.state
        swing_ankle = self.memory[T.S_I_SWING_ANKLE] if state.phase in (Phase.BALANCE, Phase.RELEASE) else 0.0
        return {
            ("hip", state.support): self.memory[T.S_I_SUPPORT_HIP],
            ("hip", state.swing): self.memory[T.S_I_SWING_HIP],
            ("ankle", state.support): 0.0,
            ("ankle", state.swing): swing_ankle,
        }
