"""The opt-in knee hold (controller.knee_hold): in LOADING the support hip's torque is lowered in proportion to the
support knee's flexion, holding the passive stance knee straight through a stall."""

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

ON = dict(knee_hold="loading", knee_hold_gain=20.0, knee_hold_threshold=0.02)


def test_the_law_by_hand():
    # knee bent 0.3 rad (> 0.02): 1.5 - 20 x 0.3 = -4.5 N m
    assert laws.knee_hold(1.5, 0.3, 20.0, 0.02) == pytest.approx(-4.5, abs=1e-12)
    assert laws.knee_hold(1.5, 0.3, 10.0, 0.02) == pytest.approx(-1.5, abs=1e-12)
    assert laws.knee_hold(1.5, 0.02, 20.0, 0.02) == 1.5  # at the threshold: the kneecap's, no hold
    assert laws.knee_hold(1.5, 0.0, 20.0, 0.02) == 1.5  # straight
    assert laws.knee_hold(1.5, 0.3, -20.0, 0.02) == 1.5  # a negative gain acts as 0


def tick(controller, *, knee, phase_check=Phase.LOADING):
    """One tick with the left leg the support (foot flat, 0.2 rad behind vertical, slow, its knee bent ``knee`` rad),
    the right swinging, the torso upright; returns the left (support) hip's torque."""
    left = leg(heel_force=60.0, toe_force=40.0, leg=-0.2, leg_rate=0.2, knee=knee)
    right = leg(thigh=0.3, knee=0.2)  # in the air
    torques = controller.step(Measurement(0.0, 0.0, 0.0, 0.0, 0.65, right, left))
    assert controller.state.phase == phase_check
    return torques[2]


def test_the_support_hip_torque_tick_by_tick():
    """walker's eq. (5) on an upright torso, the same with and without the hold but for 20 x knee in LOADING."""
    g = load_gains("walker")
    torques = {}
    for name, config in (("on", ControllerConfig(**ON)), ("off", ControllerConfig())):
        c = Controller(g, config=config)
        c.reset(FsmState(support="left", phase=Phase.LOADING))
        torques[name] = [tick(c, knee=0.4), tick(c, knee=0.01)]
    assert torques["on"][0] == pytest.approx(torques["off"][0] - 20.0 * 0.4, abs=1e-12)
    assert torques["on"][1] == torques["off"][1]  # under the threshold: eq. (5) alone, the integral the same
    # in BALANCE (leg ahead of its foot: Support Ready fired) the hold does not act
    for name, config in (("on", ControllerConfig(**ON)), ("off", ControllerConfig())):
        c = Controller(g, config=config)
        c.reset(FsmState(support="left", phase=Phase.BALANCE))
        left = leg(heel_force=60.0, toe_force=40.0, leg=0.05, leg_rate=0.5, knee=0.4)
        torques[name + " balance"] = c.step(Measurement(0.0, 0.0, 0.0, 0.0, 0.65, leg(thigh=0.3, knee=0.2), left))[2]
        assert c.state.phase == Phase.BALANCE
    assert torques["on balance"] == torques["off balance"]
    c = Controller(g, config=ControllerConfig(**{**ON, "knee_hold": "support"}))  # "support": in BALANCE too
    c.reset(FsmState(support="left", phase=Phase.BALANCE))
    left = leg(heel_force=60.0, toe_force=40.0, leg=0.05, leg_rate=0.5, knee=0.4)
    support = c.step(Measurement(0.0, 0.0, 0.0, 0.0, 0.65, leg(thigh=0.3, knee=0.2), left))[2]
    assert c.state.phase == Phase.BALANCE
    assert support == pytest.approx(torques["off balance"] - 20.0 * 0.4, abs=1e-12)


def test_off_is_the_paper_law_bit_for_bit_and_a_zero_gain_changes_nothing():
    assert ControllerConfig().knee_hold == "off"
    gains, config, spec = gain_set_parts("robust-floor-start")
    base = simulate(gains, duration=3.0, controller=config, spec=spec)
    same_configs = (dataclasses.replace(config, knee_hold_gain=-5.0, knee_hold_threshold=-1.0),  # off: unused
                    dataclasses.replace(config, knee_hold="loading", knee_hold_gain=0.0))  # fmt: skip
    for same_config in same_configs:
        same = simulate(gains, duration=3.0, controller=same_config, spec=spec)
        assert np.array_equal(base.qpos, same.qpos) and np.array_equal(base.torque, same.torque)
        assert base.summary == same.summary


def test_the_controller_object_and_the_kernel_agree_with_the_knee_hold_on():
    # the start phase off: it is a modulator of the simulation, which a bare Controller does not run;
    # threshold 0: the hold acts on any flexion in LOADING, so it shows in 1.5 s
    gains, config, spec = gain_set_parts("robust-floor-start", start_phase="off", **{**ON, "knee_hold_threshold": 0.0})
    traj = simulate(gains, duration=1.5, controller=config, spec=spec)
    plain = simulate(gains, duration=1.5, controller=dataclasses.replace(config, knee_hold="off"), spec=spec)
    assert not np.array_equal(traj.torque, plain.torque)  # it did act
    assert_the_controller_replays(traj, gains, config, spec)
    support = dataclasses.replace(config, knee_hold="support")
    traj = simulate(gains, duration=1.5, controller=support, spec=spec)
    assert_the_controller_replays(traj, gains, support, spec)


def test_the_settings_are_left_out_of_the_config_table_while_off_and_the_gain_is_learnable():
    """A run journalled before the knee hold existed keeps its identity."""
    assert_left_out_while_off("knee_hold", ON)
    assert "knee_hold_gain" in LEARNABLE and "knee_hold_threshold" not in LEARNABLE


@pytest.mark.parametrize(
    "table, message",
    [
        ({"knee_hold": "on"}, "controller.knee_hold must be one of 'off', 'loading', 'support', got 'on'"),
        ({"knee_hold_gain": float("inf")}, "controller.knee_hold_gain must be finite"),
        ({"knee_hold_threshold": "small"}, "controller.knee_hold_threshold must be a number, got 'small'"),
    ],
)  # fmt: skip
def test_bad_settings_are_one_line_errors(table, message):
    assert_one_line_config_error(table, message)
