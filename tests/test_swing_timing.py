"""The opt-in swing timing (controller.swing_timing): law (4)'s swing-speed setpoint moved by the support leg's rate."""

import dataclasses
import math

import numpy as np
import pytest

from biped.control import laws
from biped.control.config import LEARNABLE, ControllerConfig
from biped.control.controller import Controller
from biped.control.fsm import FsmState, Phase
from biped.control.gains import load_gains
from biped.robot.physics import Measurement
from biped.robot.spec import RobotSpec
from biped.sim.simulate import simulate

from _controller import (
    assert_left_out_while_off, assert_one_line_config_error, assert_the_controller_replays, gain_set_parts, leg,
)

ON = dict(swing_timing="stance-rate", swing_timing_gain=4.0, swing_timing_gain_below=-2.0, swing_timing_ref=1.2)


def test_the_laws_by_hand():
    # omega_sp2 8 rad/s, the support leg at 1.5 rad/s against a reference of 1.2, gain 4: 8 + 4 x 0.3
    assert laws.swing_timing(8.0, 1.5, 4.0, -2.0, 1.2) == pytest.approx(9.2, abs=1e-12)
    # below the reference the other gain: 8 + (-2) x (0.7 - 1.2) = 9; at it, omega_sp2 whatever the gains
    assert laws.swing_timing(8.0, 0.7, 4.0, -2.0, 1.2) == pytest.approx(9.0, abs=1e-12)
    assert laws.swing_timing(8.0, 1.2, 4.0, -2.0, 1.2) == 8.0
    assert laws.stance_rate(-0.3, 1.9, False, 17.8) == 1.9  # the rate as it is
    # the pendulum's rate at vertical: 1.9^2 - 2 x 17.8 x (1 - cos 0.3) = 3.61 - 1.5931... = 2.0069
    r2 = 1.9**2 - 2 * 17.8 * (1 - math.cos(0.3))
    assert laws.stance_rate(-0.3, 1.9, True, 17.8) == pytest.approx(math.sqrt(r2), rel=1e-12)
    assert laws.stance_rate(0.3, 1.9, True, 17.8) == laws.stance_rate(-0.3, 1.9, True, 17.8)  # conserved: symmetric
    # too slow to reach vertical (a stall): negative, -sqrt(2 x 17.8 x (1 - cos 0.3) - 0.5^2)
    assert laws.stance_rate(-0.3, 0.5, True, 17.8) == pytest.approx(-math.sqrt(2 * 17.8 * (1 - math.cos(0.3)) - 0.25))


@pytest.mark.parametrize("mode, energy", [("stance-rate", False), ("stance-energy", True)])
def test_the_swing_hip_torque_is_law_4_with_the_moved_speed_setpoint_tick_by_tick(mode, energy):
    """In BALANCE, the right leg supporting at lean 0.05 rad and 1.4 rad/s, the left thigh held below
    the gait angle: law (4) with omega_sp2 + gain (r - ref), r the support leg's rate (or its
    pendulum's rate at vertical, g/L = 9.81 / 0.5 for the default robot); r above the reference
    for the rate (1.4 rad/s), below it for the pendulum's (0.475 rad/s), so each gain is checked once."""
    g = load_gains("walker")
    config = ControllerConfig(**{**ON, "swing_timing": mode})
    spec = RobotSpec()
    c = Controller(g, config=config)
    c.reset(FsmState(support="right", phase=Phase.BALANCE))
    dt = config.control_period
    lean, rate = 0.3, 1.4
    r = rate
    if energy:
        r = math.sqrt(rate**2 - 2 * spec.gravity / (spec.thigh_length + spec.shank_length) * (1 - math.cos(lean)))
    speed = g.omega_sp2 + (4.0 if r >= 1.2 else -2.0) * (r - 1.2)
    assert (r >= 1.2) != energy
    thigh, thigh_rate = 0.1, 3.0  # below the gait angle: the speed term drives towards the setpoint
    right = leg(heel_force=60.0, toe_force=60.0, leg=lean, leg_rate=rate)
    left = leg(thigh=thigh, thigh_rate=thigh_rate, knee=0.5)  # knee bent: the swing leg is not ready
    integral = 0.0
    for n in range(1, 20):
        integral += (g.theta_sp2 - thigh) * dt
        expected = g.kp2 * (g.theta_sp2 - thigh) + g.ki2 * integral + g.kw2 * (speed - thigh_rate)
        _, _, hip_left, _ = c.step(Measurement(0.0, 0.0, 0.0, 0.0, 0.65, right, left))
        assert c.state.phase == Phase.BALANCE
        assert abs(expected) < spec.hip_torque_limit  # not clipped
        assert hip_left == pytest.approx(expected, rel=1e-12, abs=1e-12), n


def test_off_and_a_zero_gain_are_the_paper_law_bit_for_bit():
    assert ControllerConfig().swing_timing == "off"
    gains, config, spec = gain_set_parts("robust-floor-start")
    base = simulate(gains, duration=3.0, controller=config, spec=spec)
    for same_config in (dataclasses.replace(config, swing_timing_gain=5.0, swing_timing_gain_below=1.0, swing_timing_ref=0.3),  # off: unused
                        dataclasses.replace(config, swing_timing="stance-rate", swing_timing_gain=0.0)):  # fmt: skip
        same = simulate(gains, duration=3.0, controller=same_config, spec=spec)
        assert np.array_equal(base.qpos, same.qpos) and np.array_equal(base.torque, same.torque)
        assert base.summary == same.summary
    on = simulate(gains, duration=3.0, controller=dataclasses.replace(config, **ON), spec=spec)
    assert not np.array_equal(base.torque, on.torque)


def test_the_controller_object_and_the_kernel_agree_with_the_swing_timing_on():
    # the start phase off: it is a modulator of the simulation, which a bare Controller does not run
    gains, config, spec = gain_set_parts("robust-floor-start", swing_timing="stance-energy", swing_timing_gain=3.0,
                                         swing_timing_gain_below=-1.0, start_phase="off")
    traj = simulate(gains, duration=1.5, controller=config, spec=spec)
    assert_the_controller_replays(traj, gains, config, spec)


def test_the_settings_are_left_out_of_the_config_table_while_off_and_the_gain_is_learnable():
    """A run journalled before the swing timing existed keeps its identity."""
    assert_left_out_while_off("swing_timing", ON)
    assert {"swing_timing_gain", "swing_timing_gain_below"} <= set(LEARNABLE) and "swing_timing_ref" not in LEARNABLE


@pytest.mark.parametrize(
    "table, message",
    [
        ({"swing_timing": "on"}, "controller.swing_timing must be one of 'off', 'stance-rate', 'stance-energy', got 'on'"),
        ({"swing_timing_gain": float("nan")}, "controller.swing_timing_gain must be finite"),
        ({"swing_timing_ref": "fast"}, "controller.swing_timing_ref must be a number, got 'fast'"),
    ],
)  # fmt: skip
def test_bad_settings_are_one_line_errors(table, message):
    assert_one_line_config_error(table, message)
