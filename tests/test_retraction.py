"""Swing-leg retraction (controller.retraction): the swing hip's setpoint moved back late in swing."""

import dataclasses

import numpy as np
import pytest

from biped.control import laws
from biped.control.config import ControllerConfig
from biped.control.controller import Controller, ControllerSnapshot
from biped.control.fsm import FsmState, Phase
from biped.control.gains import load_gain_set, load_gains
from biped.robot.physics import Measurement
from biped.robot.spec import RobotSpec
from biped.sim.simulate import simulate

from _controller import assert_left_out_while_off, assert_one_line_config_error, assert_the_controller_replays, leg

ON = dict(retraction="release", retraction_rate=2.0, retraction_delay=0.006)


def test_the_law_holds_the_gait_angle_until_the_onset_then_moves_it_back_at_the_rate():
    assert laws.retraction(0.5, 0.0, 0.0, 2.0) == (0.5, 0.0)  # continuous at the onset: no jump
    assert laws.retraction(0.5, 0.02, 0.03, 2.0) == (0.5, 0.0)  # before the delay
    setpoint, rate = laws.retraction(0.5, 0.1, 0.03, 2.0)
    assert setpoint == pytest.approx(0.5 - 2.0 * 0.07, abs=1e-15) and rate == -2.0
    torque, integral = laws.swing_hip_tracking(0.45, -0.5, 0.01, 3.0, 20.0, 0.6, 0.36, -2.0, 0.003)
    assert integral == pytest.approx(0.01 + (0.36 - 0.45) * 0.003)
    assert torque == pytest.approx(3.0 * (0.36 - 0.45) + 20.0 * integral + 0.6 * (-2.0 + 0.5))


def test_the_swing_hip_torque_in_release_matches_a_hand_computation_tick_by_tick():
    """Started in RELEASE (the swing leg ready), the right leg supporting, the left thigh held at
    0.55 rad moving back at 0.3 rad/s: tick n (from 1) is n Ts after the readiness; law (4) until
    the delay, then PI on theta_sp2 - rate (n Ts - delay) and kw2 on (-rate - thigh rate)."""
    g = load_gains("walker")
    config = ControllerConfig(**ON)
    c = Controller(g, config=config)
    c.reset(FsmState(support="right", phase=Phase.RELEASE))
    dt, rate, delay = config.control_period, ON["retraction_rate"], ON["retraction_delay"]
    thigh, thigh_rate = 0.55, -0.3
    right = leg(heel_force=60.0, toe_force=60.0, leg=0.1, leg_rate=1.0)
    left = leg(thigh=thigh, thigh_rate=thigh_rate)
    integral, elapsed = 0.0, 0.0
    for n in range(1, 30):
        elapsed += dt  # the controller's clock is a running sum, as this one
        if elapsed > delay:
            setpoint, speed = g.theta_sp2 - rate * (elapsed - delay), -rate
        else:  # law (4): past the gait angle its speed term brakes to rest
            setpoint, speed = g.theta_sp2, (g.omega_sp2 if thigh < g.theta_sp2 else 0.0)
        integral += (setpoint - thigh) * dt
        expected = g.kp2 * (setpoint - thigh) + g.ki2 * integral + g.kw2 * (speed - thigh_rate)
        _, _, hip_left, _ = c.step(Measurement(0.0, 0.0, 0.0, 0.0, 0.65, right, left))
        assert c.state.phase == Phase.RELEASE
        assert abs(expected) < RobotSpec().hip_torque_limit  # not clipped
        assert hip_left == pytest.approx(expected, rel=1e-12, abs=1e-12), n
    assert c.snapshot().release_time == pytest.approx(29 * dt)


def _robust(**controller):
    """robust-v1's gains and its own controller table, with ``controller`` on top."""
    gain_set = load_gain_set("robust-v1")
    return gain_set.gains, ControllerConfig(**dict(gain_set.settings["controller"]), **controller)


def test_off_is_the_paper_law_bit_for_bit_whatever_its_rate_and_delay():
    assert ControllerConfig().retraction == "off"
    gains, config = _robust()
    base = simulate(gains, duration=3.0, controller=config)
    same = simulate(gains, duration=3.0, controller=dataclasses.replace(config, retraction_rate=5.0, retraction_delay=0.1))
    assert np.array_equal(base.qpos, same.qpos) and np.array_equal(base.torque, same.torque)
    assert base.summary == same.summary
    on = simulate(gains, duration=3.0, controller=dataclasses.replace(config, **ON))
    assert not np.array_equal(base.torque, on.torque)


def test_a_gait_whose_foot_lands_before_the_swing_leg_is_ready_never_retracts():
    """walker's swing foot strikes in BALANCE, before its thigh reaches the gait angle with the knee
    stretched: it never enters RELEASE, so the onset never comes."""
    base = simulate("walker", duration=3.0)
    on = simulate("walker", duration=3.0, controller=ControllerConfig(**ON))
    assert not (np.asarray(base.leg_mode) == 4).any()  # LegMode.RELEASED
    assert np.array_equal(base.torque, on.torque)


def test_the_settings_are_left_out_of_the_config_table_while_off():
    """A run journalled before retraction existed keeps its identity."""
    assert_left_out_while_off("retraction", ON)


@pytest.mark.parametrize(
    "table, message",
    [
        ({"retraction": "on"}, "controller.retraction must be 'off' or 'release', got 'on'"),
        ({"retraction_rate": -1.0}, "controller.retraction_rate must be >= 0 (the setpoint moves back, never forward), got -1"),
        ({"retraction_delay": -0.1}, "controller.retraction_delay must be >= 0 (a time after the swing leg is ready), got -0.1"),
        ({"retraction_rate": float("nan")}, "controller.retraction_rate must be finite"),
        ({"retraction_delay": "soon"}, "controller.retraction_delay must be a number, got 'soon'"),
    ],
)  # fmt: skip
def test_bad_settings_are_one_line_errors(table, message):
    assert_one_line_config_error(table, message)


def test_the_snapshot_carries_the_retraction_clock():
    snap = ControllerSnapshot(FsmState(phase=Phase.RELEASE), (100.0, 0.0), (0.1, 0.2, 0.3), 0.0, 0.042)
    assert ControllerSnapshot.from_array(snap.to_array()) == snap
    assert ControllerSnapshot(FsmState(), (1.0, 0.0), (0.0, 0.0, 0.0), 0.0).release_time == 0.0


def test_the_controller_object_and_the_kernel_agree_with_retraction_on():
    gains, config = _robust(**ON)
    traj = simulate(gains, duration=2.0, controller=config)
    assert (np.asarray(traj.leg_mode) == 4).any()  # it retracted
    spec = RobotSpec(**load_gain_set("robust-v1").settings.get("robot", {}))
    assert_the_controller_replays(traj, gains, config, spec)


def _touchdowns(traj):
    """The swing thigh's angle (rad from vertical) at each heel strike from the fourth support exchange
    on (the first tick the new support foot touches), and the step lengths (m) between the exchanges."""
    force = traj.contact_force
    touch = np.stack([force[:, 0] + force[:, 1], force[:, 2] + force[:, 3]], axis=1) > 1.0
    exchanges = np.flatnonzero(np.diff(traj.support) != 0) + 1
    angles = []
    for k in exchanges[3:]:
        new, j = int(traj.support[k]), k
        while touch[j - 1, new]:
            j -= 1
        angles.append(traj.thigh[j, new])
    return np.array(angles), np.diff(traj.support_ankle_x[exchanges])[3:]


def test_retraction_lands_the_swing_foot_with_a_steeper_leg_and_a_shorter_step():
    """robust-v1 over 10 s: retraction at 4 rad/s lands the swing leg 0.05 rad steeper (thigh 0.453
    against 0.506 rad, medians) and shortens the step (0.434 against 0.482 m); its swing leg already
    falls back under gravity in RELEASE (thigh rate about -2.4 rad/s at heel strike), which retraction
    speeds up, so the foot lands sooner."""
    (gains, config_off), (_, config_on) = _robust(), _robust(retraction="release", retraction_rate=4.0)
    off = simulate(gains, duration=10.0, controller=config_off)
    on = simulate(gains, duration=10.0, controller=config_on)
    assert not off.summary["fell"] and not on.summary["fell"]
    (angle_off, step_off), (angle_on, step_on) = _touchdowns(off), _touchdowns(on)
    assert np.median(angle_on) < np.median(angle_off) - 0.03
    assert angle_on.max() < angle_off.min()
    assert np.median(step_on) < np.median(step_off) - 0.03
