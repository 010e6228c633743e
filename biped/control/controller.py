"""One control tick every Ts: measurement -> events -> FSM -> laws -> torques."""

from __future__ import annotations

from biped.control import events as ev
from biped.control import laws
from biped.control.config import ControllerConfig
from biped.control.fsm import Events, FsmState, LegMode, transition
from biped.control.gains import Gains
from biped.robot.mjcf import SIDES
from biped.robot.physics import LegState, Measurement
from biped.robot.spec import RobotSpec

_HIP_LAW = {
    LegMode.SWING: "swing",
    LegMode.PUSH_OFF: "swing",
    LegMode.LANDING: "support",
    LegMode.BALANCE: "support",
    LegMode.RELEASED: "support",
    LegMode.FALLEN: "off",
}
_ANKLE_LAW = {
    LegMode.SWING: "swing",
    LegMode.PUSH_OFF: "push_off",
    LegMode.LANDING: "passive",
    LegMode.BALANCE: "balance",
    LegMode.RELEASED: "passive",
    LegMode.FALLEN: "off",
}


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
    """

    def __init__(self, gains: Gains, *, config: ControllerConfig | None = None, spec: RobotSpec | None = None):
        self.gains = gains
        self.config = config or ControllerConfig()
        self.spec = spec or RobotSpec()
        self.dt = self.config.control_period
        self._alpha = ev.filter_alpha(self.dt, self.config.force_filter_tau)
        self.fall_height = self.config.fall_height_fraction * self.spec.standing_torso_com_height
        self.reset()

    def reset(self, state: FsmState | None = None) -> None:
        """Starts a new episode in ``state`` (default: right foot supporting, balanced)."""
        self.state = state or FsmState()
        # The support foot starts carrying the robot's weight, the swing foot nothing.
        weight = self.spec.total_mass * self.spec.gravity
        self.filtered_force = {side: (weight if side == self.state.support else 0.0) for side in SIDES}
        self.integral = {(joint, side): 0.0 for side in SIDES for joint in ("hip", "ankle")}
        self._law = {(joint, side): None for side in SIDES for joint in ("hip", "ankle")}
        self.airborne_time = 0.0

    # --- events --------------------------------------------------------------
    def _events(self, m: Measurement) -> Events:
        cfg, state = self.config, self.state
        support = m.leg_state(state.support)
        swing = m.leg_state(state.swing)
        touching = support.force + swing.force > cfg.contact_threshold
        self.airborne_time = 0.0 if touching else self.airborne_time + self.dt
        return Events(
            support_exchange=ev.support_exchange(
                self.filtered_force[state.support], self.filtered_force[state.swing]
            ),
            support_ready=ev.support_ready(
                support.heel_force,
                support.toe_force,
                support.leg,
                contact_threshold=cfg.contact_threshold,
                lean_tolerance=cfg.ready_lean_tolerance,
            ),
            swing_leg_ready=ev.gait_angle_reached(swing.thigh, self.gains.theta_sp2)
            and ev.knee_stretched(swing.knee, tolerance=cfg.knee_stretched_tolerance),
            falling=ev.robot_falling(
                m.com_z,
                self.airborne_time,
                fall_height=self.fall_height,
                max_airborne_time=cfg.max_airborne_time,
            ),
        )

    # --- laws ----------------------------------------------------------------
    def _integral(self, key: tuple[str, str], law: str) -> float:
        """The joint's integral, reset to 0 when the joint changes role."""
        if self._law[key] != law:
            self._law[key] = law
            self.integral[key] = 0.0
        return self.integral[key]

    def _hip(self, side: str, mode: LegMode, leg: LegState, m: Measurement) -> float:
        g, key, law = self.gains, ("hip", side), _HIP_LAW[mode]
        integral = self._integral(key, law)
        if law == "swing":
            torque, self.integral[key] = laws.swing_hip(
                leg.thigh, leg.thigh_rate, integral, g.kp2, g.ki2, g.kw2, g.theta_sp2, g.omega_sp2, self.dt
            )
        elif law == "support":
            torque, self.integral[key] = laws.support_hip(m.torso_pitch, integral, g.kp3, g.ki3, g.theta_sp3, self.dt)
        else:
            torque = 0.0
        limit = self.spec.hip_torque_limit
        return _clip(torque, -limit, limit)

    def _ankle(self, side: str, mode: LegMode, leg: LegState, m: Measurement) -> float:
        g, key, law = self.gains, ("ankle", side), _ANKLE_LAW[mode]
        integral = self._integral(key, law)
        if law == "swing":
            torque, self.integral[key] = laws.swing_ankle(leg.foot, integral, g.kp1, g.ki1, self.dt)
        elif law == "push_off":
            torque = laws.push_off(m.leg_state(self.state.support).leg, g.kpo)
        elif law == "balance":
            torque = _clip(
                laws.support_ankle(leg.leg, leg.leg_rate, g.ka1, g.kw1),
                -self.config.support_ankle_dorsi_limit,
                self.config.support_ankle_plantar_limit,
            )
        else:
            torque = 0.0
        limit = self.spec.ankle_torque_limit
        return _clip(torque, -limit, limit)

    # --- the tick ------------------------------------------------------------
    def step(self, m: Measurement) -> tuple[float, float, float, float]:
        """Advances the controller by one period and returns the motor torques (N m)."""
        alpha, filtered = self._alpha, self.filtered_force
        filtered["right"] += alpha * (m.right.force - filtered["right"])
        filtered["left"] += alpha * (m.left.force - filtered["left"])
        self.state = state = transition(self.state, self._events(m))
        mode_r, mode_l = state.leg_mode("right"), state.leg_mode("left")
        return (
            self._hip("right", mode_r, m.right, m),
            self._ankle("right", mode_r, m.right, m),
            self._hip("left", mode_l, m.left, m),
            self._ankle("left", mode_l, m.left, m),
        )
