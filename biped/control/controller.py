"""One control tick every Ts: measurement -> events -> FSM -> laws -> torques.

Which law drives which joint follows from the FSM state alone
(:mod:`biped.control.fsm`):

=========  =====================  ========================
phase      support leg            other leg
=========  =====================  ========================
LOADING    hip eq. (5), ankle 0   hip eq. (4), ankle eq. (3)
BALANCE    hip eq. (5), eq. (1)   hip eq. (4), ankle eq. (2)
RELEASE    hip eq. (5), ankle 0   hip eq. (4), ankle eq. (2)
FALLEN     all torques 0
=========  =====================  ========================

The integral terms belong to roles (support hip, swing hip, swing ankle), so
an integrator starts from zero whenever a joint takes a new role: both hips
at Support Exchange, the old support ankle when it starts swinging.

This runs every 3 ms inside every evaluation, so the tick is written for
speed: plain floats, events evaluated only where the current phase can use
them (the others cannot change the state), and the FSM's pure
:func:`~biped.control.fsm.transition` called only when some event fired.
"""

from __future__ import annotations

import dataclasses

from biped.control import events as ev
from biped.control import laws
from biped.control.config import ControllerConfig
from biped.control.fsm import Events, FsmState, Phase, transition
from biped.control.gains import Gains
from biped.robot.physics import LegState, Measurement
from biped.robot.spec import RobotSpec

_LOADING, _BALANCE, _RELEASE, _FALLEN = Phase.LOADING, Phase.BALANCE, Phase.RELEASE, Phase.FALLEN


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


def _clip(value: float, low: float, high: float) -> float:
    return low if value < low else high if value > high else value


class Controller:
    """The paper's finite-state machine of linear controllers.

    Args:
      gains: the 13 learned parameters.
      config: fixed controller constants (defaults: ``ControllerConfig()``).
      spec: the robot, for its weight, fall height and torque limits.

    Call :meth:`step` once per control period with the current measurement;
    it returns the four motor torques (N m) in ``ctrl`` order
    ``(hip_right, ankle_right, hip_left, ankle_left)``.

    Attributes:
      state: the FSM state (:class:`~biped.control.fsm.FsmState`).
      filtered_force: ``{"right": N, "left": N}``, the filtered foot forces.
      airborne_time: s since either foot last touched the ground.
      saturated: whether the last tick clipped a torque, at a motor's limit
        or at the support ankle's tipping bounds.
    """

    def __init__(self, gains: Gains, *, config: ControllerConfig | None = None, spec: RobotSpec | None = None):
        self.gains = gains
        self.config = config or ControllerConfig()
        self.spec = spec or RobotSpec()
        self.dt = self.config.control_period
        self._alpha = ev.filter_alpha(self.dt, self.config.force_filter_tau)
        self.fall_height = self.config.fall_height_fraction * self.spec.standing_torso_com_height
        self._load_bound = self.config.support_ankle_bound == "load"
        self._toe_lever, self._heel_lever = self.spec.toe_lever, self.spec.heel_lever
        self._ankle_stiffness, self._ankle_damping = self.spec.ankle_stiffness, self.spec.ankle_damping
        self.reset()

    def reset(self, state: FsmState | None = None) -> None:
        """Starts a new episode in ``state`` (default: right foot supporting, balanced)."""
        self.state = state or FsmState()
        # The support foot starts carrying the robot's weight, the swing foot nothing.
        weight = self.spec.total_mass * self.spec.gravity
        self._force_right = weight if self.state.support == "right" else 0.0
        self._force_left = weight - self._force_right
        self._i_support_hip = self._i_swing_hip = self._i_swing_ankle = 0.0  # rad s
        self.airborne_time = 0.0
        self.saturated = False  # did the last tick clip a torque (motor limit or tipping bound)?

    @property
    def filtered_force(self) -> dict[str, float]:
        return {"right": self._force_right, "left": self._force_left}

    @property
    def integral(self) -> dict[tuple[str, str], float]:
        """The integral term of each (joint, side), in rad s (0 for joints without one)."""
        support, swing = self.state.support, self.state.swing
        swing_ankle = self._i_swing_ankle if self.state.phase in (_BALANCE, _RELEASE) else 0.0
        return {
            ("hip", support): self._i_support_hip,
            ("hip", swing): self._i_swing_hip,
            ("ankle", support): 0.0,
            ("ankle", swing): swing_ankle,
        }

    def snapshot(self) -> "ControllerSnapshot":
        """The controller's whole internal state, to restart an episode from."""
        return ControllerSnapshot(
            state=self.state,
            filtered_force=(self._force_right, self._force_left),
            integrals=(self._i_support_hip, self._i_swing_hip, self._i_swing_ankle),
            airborne_time=self.airborne_time,
        )

    def restore(self, snapshot: "ControllerSnapshot") -> None:
        """Puts the controller back in a state taken by :meth:`snapshot`."""
        self.state = snapshot.state
        self._force_right, self._force_left = snapshot.filtered_force
        self._i_support_hip, self._i_swing_hip, self._i_swing_ankle = snapshot.integrals
        self.airborne_time = snapshot.airborne_time
        self.saturated = False

    def _enter(self, new: FsmState) -> None:
        """Resets the integrators of the joints that change role in ``self.state -> new``."""
        if new.support != self.state.support:  # Support Exchange: both hips change role
            self._i_support_hip = self._i_swing_hip = 0.0
        if new.phase == _BALANCE and self.state.phase == _LOADING:  # push-off ankle starts swinging
            self._i_swing_ankle = 0.0
        self.state = new

    def _tipping_bounds(self, sup: LegState, dorsi: float, plantar: float) -> tuple[float, float]:
        """The support ankle's torque bounds that keep the centre of pressure on the sole.

        The foot stays flat while the total ankle torque on it (motor plus the
        ankle's spring and damper) is below ``cop_margin`` times the foot's
        load times the lever to the toe (plantarflexion) or heel
        (dorsiflexion).  Returns the motor's bounds, never above the constant
        ``dorsi``/``plantar`` limits and never below zero.
        """
        load = sup.heel_force + sup.toe_force
        margin = self.config.cop_margin
        passive = -self._ankle_stiffness * sup.ankle - self._ankle_damping * sup.ankle_rate  # plantarflexion +
        plantar = min(plantar, max(0.0, margin * load * self._toe_lever - passive))
        dorsi = min(dorsi, max(0.0, margin * load * self._heel_lever + passive))
        return dorsi, plantar

    def step(self, m: Measurement) -> tuple[float, float, float, float]:
        """Advances the controller by one period and returns the motor torques (N m)."""
        cfg, g, dt = self.config, self.gains, self.dt
        right, left = m.right, m.left
        force_right = right.heel_force + right.toe_force
        force_left = left.heel_force + left.toe_force
        self._force_right += self._alpha * (force_right - self._force_right)
        self._force_left += self._alpha * (force_left - self._force_left)
        self.airborne_time = 0.0 if force_right + force_left > cfg.contact_threshold else self.airborne_time + dt

        # --- events, and the FSM transition they cause -----------------------
        state = self.state
        if state.phase == _FALLEN:
            self.saturated = False
            return 0.0, 0.0, 0.0, 0.0
        if state.support == "right":
            sup, swg, f_sup, f_swg = right, left, self._force_right, self._force_left
        else:
            sup, swg, f_sup, f_swg = left, right, self._force_left, self._force_right
        phase = state.phase
        falling = ev.robot_falling(
            m.com_z, self.airborne_time, fall_height=self.fall_height, max_airborne_time=cfg.max_airborne_time
        )
        exchange = phase != _LOADING and ev.support_exchange(f_sup, f_swg)
        ready = phase == _LOADING and ev.support_ready(
            sup.heel_force,
            sup.toe_force,
            sup.leg,
            contact_threshold=cfg.contact_threshold,
            lean_tolerance=cfg.ready_lean_tolerance,
        )
        swing_ready = (
            phase == _BALANCE
            and ev.gait_angle_reached(swg.thigh, g.theta_sp2)
            and ev.knee_stretched(swg.knee, tolerance=cfg.knee_stretched_tolerance)
        )
        if falling or exchange or ready or swing_ready:
            self._enter(transition(state, Events(exchange, ready, swing_ready, falling)))
            state = self.state
            phase = state.phase
            if phase == _FALLEN:
                self.saturated = False
                return 0.0, 0.0, 0.0, 0.0
            if state.support == "right":
                sup, swg = right, left
            else:
                sup, swg = left, right

        # --- the laws ----------------------------------------------------------
        tipping = False
        hip_sup, self._i_support_hip = laws.support_hip(m.torso_pitch, self._i_support_hip, g.kp3, g.ki3, g.theta_sp3, dt)
        hip_swg, self._i_swing_hip = laws.swing_hip(
            swg.thigh, swg.thigh_rate, self._i_swing_hip, g.kp2, g.ki2, g.kw2, g.theta_sp2, g.omega_sp2, dt
        )
        if phase == _LOADING:
            ankle_sup = 0.0  # landing: passive until Support Ready
            ankle_swg = laws.push_off(sup.leg, g.kpo)
        else:
            if phase == _BALANCE:
                ankle_sup = laws.support_ankle(sup.leg, sup.leg_rate, g.ka1, g.kw1)
                dorsi, plantar = cfg.support_ankle_dorsi_limit, cfg.support_ankle_plantar_limit
                if self._load_bound:
                    dorsi, plantar = self._tipping_bounds(sup, dorsi, plantar)
                tipping = ankle_sup <= -dorsi or ankle_sup >= plantar
                ankle_sup = _clip(ankle_sup, -dorsi, plantar)
            else:
                ankle_sup = 0.0  # released: the robot falls forward onto the swing foot
            ankle_swg, self._i_swing_ankle = laws.swing_ankle(swg.foot, self._i_swing_ankle, g.kp1, g.ki1, dt)

        hip_limit, ankle_limit = self.spec.hip_torque_limit, self.spec.ankle_torque_limit
        self.saturated = (
            tipping
            or not -hip_limit < hip_sup < hip_limit
            or not -hip_limit < hip_swg < hip_limit
            or not -ankle_limit < ankle_sup < ankle_limit
            or not -ankle_limit < ankle_swg < ankle_limit
        )
        hip_sup = _clip(hip_sup, -hip_limit, hip_limit)
        hip_swg = _clip(hip_swg, -hip_limit, hip_limit)
        ankle_sup = _clip(ankle_sup, -ankle_limit, ankle_limit)
        ankle_swg = _clip(ankle_swg, -ankle_limit, ankle_limit)
        if state.support == "right":
            return hip_sup, ankle_sup, hip_swg, ankle_swg
        return hip_swg, ankle_swg, hip_sup, ankle_sup
