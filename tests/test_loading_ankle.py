"""The opt-in loading ankle (controller.loading_ankle): the new support ankle pushes a stalling leg forward in LOADING."""

import dataclasses

import numpy as np
import pytest

from biped.control import laws
from biped.control.config import LEARNABLE, ControllerConfig
from biped.control.controller import Controller
from biped.control.fsm import FsmState, LegMode, Phase
from biped.control.gains import load_gains
from biped.robot.spec import RobotSpec
from biped.sim.simulate import simulate

from _controller import (
    assert_left_out_while_off, assert_one_line_config_error, assert_the_controller_replays, gain_set_parts,
    loading_tick,
)

ON = dict(loading_ankle="stance-rate", loading_ankle_gain=2.0, loading_ankle_ref=1.0)


def test_the_law_by_hand():
    # the support leg at 0.2 rad/s against a reference of 1.0, gain 2 N m/(rad/s): 1.6 N m of dorsiflexion
    assert laws.loading_ankle(0.2, 2.0, 1.0) == pytest.approx(-1.6, abs=1e-12)
    assert laws.loading_ankle(-0.5, 2.0, 1.0) == pytest.approx(-3.0, abs=1e-12)  # rolling back: more
    assert laws.loading_ankle(1.0, 2.0, 1.0) == 0.0  # at the reference: passive, the paper's
    assert laws.loading_ankle(1.7, 2.0, 1.0) == 0.0  # above it: passive (it never brakes the leg)
    assert laws.loading_ankle(0.2, -3.0, 1.0) == 0.0  # a negative (learned) gain acts as 0: never pushes back


def step(controller, *, rate=0.2, **kw):
    """One tick in LOADING on the left leg at ``rate`` rad/s (``_controller.loading_tick``); the left ankle's torque."""
    return loading_tick(controller, rate=rate, **kw)


def test_the_support_ankle_torque_in_loading_tick_by_tick():
    """Foot flat (heel 60 N, toe 40 N), leg at 0.2 rad/s: -gain (1.0 - 0.2) N m, within the "load" bound's
    dorsiflexion room cop_margin x 100 N x heel_lever (0.8 x 100 x 0.045 = 3.6 N m) and the 5.5 N m limit."""
    g = load_gains("walker")
    assert RobotSpec().heel_lever == pytest.approx(0.045)
    c = Controller(g, config=ControllerConfig(**ON))
    c.reset(FsmState(support="left", phase=Phase.LOADING))
    for _ in range(3):
        assert step(c) == pytest.approx(-1.6, rel=1e-12) and not c.saturated
    assert step(c, rate=1.3) == 0.0  # fast enough: passive
    assert step(c, left_toe=0.0) == 0.0  # on its heel only (not flat): passive
    strong = Controller(g, config=ControllerConfig(**{**ON, "loading_ankle_gain": 10.0}))
    strong.reset(FsmState(support="left", phase=Phase.LOADING))
    assert step(strong) == pytest.approx(-0.8 * 100.0 * 0.045, rel=1e-12) and strong.saturated  # 8 N m -> 3.6
    # the ankle's spring (10 N m/rad) at 0.1 rad of plantarflexion already pushes the leg forward by 1 N m: room 2.6
    assert step(strong, ankle=0.1) == pytest.approx(-(3.6 - 1.0), rel=1e-12)
    constant = Controller(g, config=ControllerConfig(**{**ON, "loading_ankle_gain": 10.0}, support_ankle_bound="constant"))
    constant.reset(FsmState(support="left", phase=Phase.LOADING))
    assert step(constant) == -5.5  # the constant dorsiflexion limit alone
    off = Controller(g, config=ControllerConfig())
    off.reset(FsmState(support="left", phase=Phase.LOADING))
    assert step(off) == 0.0  # the paper's: passive until Support Ready


def test_off_and_a_zero_gain_are_the_paper_law_bit_for_bit():
    assert ControllerConfig().loading_ankle == "off"
    gains, config, spec = gain_set_parts("robust-floor-start")
    base = simulate(gains, duration=3.0, controller=config, spec=spec)
    for same_config in (dataclasses.replace(config, loading_ankle_gain=5.0, loading_ankle_ref=3.0),  # off: unused
                        dataclasses.replace(config, loading_ankle="stance-rate", loading_ankle_gain=0.0)):  # fmt: skip
        same = simulate(gains, duration=3.0, controller=same_config, spec=spec)
        assert np.array_equal(base.qpos, same.qpos) and np.array_equal(base.torque, same.torque)
        assert base.summary == same.summary
    on = simulate(gains, duration=3.0, controller=dataclasses.replace(config, **ON), spec=spec)
    assert not np.array_equal(base.torque, on.torque)


def test_the_controller_object_and_the_kernel_agree_with_the_loading_ankle_on():
    # the start phase off: it is a modulator of the simulation, which a bare Controller does not run
    gains, config, spec = gain_set_parts("robust-floor-start", loading_ankle="stance-rate", loading_ankle_gain=5.0,
                                         start_phase="off")
    traj = simulate(gains, duration=1.5, controller=config, spec=spec)
    landing = traj.leg_mode == int(LegMode.LANDING)
    ankles = np.where(landing[:, 0], traj.torque[:, 1], 0.0) + np.where(landing[:, 1], traj.torque[:, 3], 0.0)
    assert ankles.min() < -0.1  # it did act (dorsiflexion in LOADING)
    assert_the_controller_replays(traj, gains, config, spec)


def test_the_settings_are_left_out_of_the_config_table_while_off_and_the_gain_is_learnable():
    """A run journalled before the loading ankle existed keeps its identity."""
    assert_left_out_while_off("loading_ankle", ON)
    assert "loading_ankle_gain" in LEARNABLE and "loading_ankle_ref" not in LEARNABLE


@pytest.mark.parametrize(
    "table, message",
    [
        ({"loading_ankle": "on"}, "controller.loading_ankle must be one of 'off', 'stance-rate', got 'on'"),
        ({"loading_ankle_gain": float("nan")}, "controller.loading_ankle_gain must be finite"),
        ({"loading_ankle_ref": "fast"}, "controller.loading_ankle_ref must be a number, got 'fast'"),
    ],
)  # fmt: skip
def test_bad_settings_are_one_line_errors(table, message):
    assert_one_line_config_error(table, message)
