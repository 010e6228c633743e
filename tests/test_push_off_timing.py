"""The opt-in push-off timing (controller.push_off_timing): law (3)'s gain moved by the support leg's rate."""

import dataclasses

import numpy as np
import pytest

from biped.control import laws
from biped.control.config import LEARNABLE, ControllerConfig
from biped.control.controller import Controller
from biped.control.fsm import FsmState, Phase
from biped.control.gains import load_gains
from biped.robot.physics import Measurement
from biped.sim.simulate import simulate

from _controller import (
    assert_left_out_while_off, assert_one_line_config_error, assert_the_controller_replays, gain_set_parts, leg,
)

ON = dict(push_off_timing="stance-rate", push_off_timing_gain=1.5, push_off_timing_ref=1.2)


def test_the_law_by_hand():
    # kpo 14 N m/rad, the support leg at 0.2 rad/s against a reference of 1.2, gain 1.5: 14 x (1 + 1.5 x 1.0)
    assert laws.push_off_gain(14.0, 0.2, 1.5, 1.2) == pytest.approx(35.0, abs=1e-12)
    assert laws.push_off_gain(14.0, -0.3, 1.0, 1.2) == pytest.approx(14.0 * 2.5, abs=1e-12)  # rolling back
    assert laws.push_off_gain(14.0, 1.2, 1.5, 1.2) == 14.0  # at the reference: the paper's
    assert laws.push_off_gain(14.0, 2.0, 1.5, 1.2) == 14.0  # above it: the paper's (no weaker push)
    assert laws.push_off_gain(14.0, 0.7, -1.0, 1.2) == pytest.approx(7.0, abs=1e-12)  # a negative gain weakens it
    assert laws.push_off_gain(14.0, -1.0, -1.0, 1.2) == 0.0  # ... but never below 0: law (3) never pulls


def test_the_push_off_torque_is_law_3_with_the_moved_gain_tick_by_tick():
    """In LOADING, the left leg the new support at lean -0.1 rad (behind vertical) and 0.3 rad/s, the right
    ankle pushes with kpo (1 + 1.5 (1.2 - 0.3)) x 0.1 as long as the rate holds."""
    g = load_gains("walker")
    config = ControllerConfig(**ON)
    c = Controller(g, config=config)
    c.reset(FsmState(support="left", phase=Phase.LOADING))
    expected = g.kpo * (1 + 1.5 * (1.2 - 0.3)) * 0.1
    for rate in (0.3, 0.3, 0.3):
        left = leg(heel_force=60.0, toe_force=10.0, leg=-0.1, leg_rate=rate, knee=0.3)
        right = leg(heel_force=0.0, toe_force=30.0, leg=0.3, knee=0.5)
        _, ankle_right, _, _ = c.step(Measurement(0.0, 0.0, 0.0, 0.0, 0.65, right, left))
        assert c.state.phase == Phase.LOADING
        assert ankle_right == pytest.approx(expected, rel=1e-12)
    off = Controller(g, config=ControllerConfig())
    off.reset(FsmState(support="left", phase=Phase.LOADING))
    _, ankle_right, _, _ = off.step(Measurement(0.0, 0.0, 0.0, 0.0, 0.65, right, left))
    assert ankle_right == pytest.approx(g.kpo * 0.1, rel=1e-12)


def test_off_and_a_zero_gain_are_the_paper_law_bit_for_bit():
    assert ControllerConfig().push_off_timing == "off"
    gains, config, spec = gain_set_parts("robust-floor-start")
    base = simulate(gains, duration=3.0, controller=config, spec=spec)
    for same_config in (dataclasses.replace(config, push_off_timing_gain=5.0, push_off_timing_ref=0.3),  # off: unused
                        dataclasses.replace(config, push_off_timing="stance-rate", push_off_timing_gain=0.0)):  # fmt: skip
        same = simulate(gains, duration=3.0, controller=same_config, spec=spec)
        assert np.array_equal(base.qpos, same.qpos) and np.array_equal(base.torque, same.torque)
        assert base.summary == same.summary
    on = simulate(gains, duration=3.0, controller=dataclasses.replace(config, **ON), spec=spec)
    assert not np.array_equal(base.torque, on.torque)


def test_the_controller_object_and_the_kernel_agree_with_the_push_off_timing_on():
    # the start phase off: it is a modulator of the simulation, which a bare Controller does not run
    gains, config, spec = gain_set_parts("robust-floor-start", push_off_timing="stance-rate", push_off_timing_gain=2.0,
                                         start_phase="off")
    traj = simulate(gains, duration=1.5, controller=config, spec=spec)
    assert_the_controller_replays(traj, gains, config, spec)


def test_the_settings_are_left_out_of_the_config_table_while_off_and_the_gain_is_learnable():
    """A run journalled before the push-off timing existed keeps its identity."""
    assert_left_out_while_off("push_off_timing", ON)
    assert "push_off_timing_gain" in LEARNABLE and "push_off_timing_ref" not in LEARNABLE


@pytest.mark.parametrize(
    "table, message",
    [
        ({"push_off_timing": "on"}, "controller.push_off_timing must be one of 'off', 'stance-rate', got 'on'"),
        ({"push_off_timing_gain": float("inf")}, "controller.push_off_timing_gain must be finite"),
        ({"push_off_timing_ref": "fast"}, "controller.push_off_timing_ref must be a number, got 'fast'"),
    ],
)  # fmt: skip
def test_bad_settings_are_one_line_errors(table, message):
    assert_one_line_config_error(table, message)
