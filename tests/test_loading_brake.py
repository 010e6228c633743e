"""The opt-in loading brake (controller.loading_brake): the new support ankle brakes a fast leg in LOADING."""

import dataclasses

import numpy as np
import pytest

from biped.control import laws
from biped.control.config import LEARNABLE, ControllerConfig
from biped.control.controller import Controller
from biped.control.fsm import FsmState, LegMode, Phase
from biped.control.gains import load_gains
from biped.robot.spec import RobotSpec
from biped.sim.axes import step_at
from biped.sim.initial import InitialCondition
from biped.sim.simulate import simulate

from _controller import (
    assert_left_out_while_off, assert_one_line_config_error, assert_the_controller_replays, gain_set_parts,
    loading_tick,
)

ON = dict(loading_brake="stance-rate", loading_brake_gain=2.0, loading_brake_ref=1.0, loading_brake_from=3.0)
#: An FSM state in LOADING on the left leg, the walk past its first steps (ON's loading_brake_from)
LOADING_LEFT = dict(support="left", phase=Phase.LOADING, steps=3)


def test_the_law_by_hand():
    # the support leg at 1.8 rad/s against a reference of 1.0, gain 2 N m/(rad/s): 1.6 N m of plantarflexion
    assert laws.loading_brake(1.8, 2.0, 1.0) == pytest.approx(1.6, abs=1e-12)
    assert laws.loading_brake(3.5, 2.0, 1.0) == pytest.approx(5.0, abs=1e-12)  # faster: more
    assert laws.loading_brake(1.0, 2.0, 1.0) == 0.0  # at the reference: passive, the paper's
    assert laws.loading_brake(0.2, 2.0, 1.0) == 0.0  # below it: passive (it never pushes the leg forward)
    assert laws.loading_brake(1.8, -3.0, 1.0) == 0.0  # a negative (learned) gain acts as 0


def step(controller, *, rate=1.8, **kw):
    """One tick in LOADING on the left leg at ``rate`` rad/s (``_controller.loading_tick``); the left ankle's torque."""
    return loading_tick(controller, rate=rate, **kw)


def test_the_support_ankle_torque_in_loading_tick_by_tick():
    """Foot flat (heel 60 N, toe 40 N), leg at 1.8 rad/s: gain (1.8 - 1.0) N m, within the "load" bound's
    plantarflexion room cop_margin x 100 N x toe_lever (0.8 x 100 x 0.095 = 7.6 N m) and the 11.5 N m limit."""
    g = load_gains("walker")
    assert RobotSpec().toe_lever == pytest.approx(0.095)
    c = Controller(g, config=ControllerConfig(**ON))
    c.reset(FsmState(**LOADING_LEFT))
    for _ in range(3):
        assert step(c) == pytest.approx(1.6, rel=1e-12) and not c.saturated
    assert step(c, rate=0.9) == 0.0  # slow enough: passive
    assert step(c, left_toe=0.0) == 0.0  # on its heel only (not flat): passive
    assert step(c, left_heel=0.0) == 0.0  # on its toe only: passive
    strong = Controller(g, config=ControllerConfig(**{**ON, "loading_brake_gain": 20.0}))
    strong.reset(FsmState(**LOADING_LEFT))
    assert step(strong) == pytest.approx(0.8 * 100.0 * 0.095, rel=1e-12) and strong.saturated  # 16 N m -> 7.6
    # the ankle's spring (10 N m/rad) at 0.1 rad of dorsiflexion (ankle -0.1) already pushes the leg back by 1 N m
    # and its damper (2 N m s/rad) at 0.5 rad/s toe-up by another 1: room 5.6
    assert step(strong, ankle=-0.1, ankle_rate=-0.5) == pytest.approx(7.6 - 1.0 - 1.0, rel=1e-12)
    constant = Controller(g, config=ControllerConfig(**{**ON, "loading_brake_gain": 20.0},
                                                     support_ankle_bound="constant"))  # fmt: skip
    constant.reset(FsmState(**LOADING_LEFT))
    assert step(constant) == 11.5  # the constant plantarflexion limit alone
    off = Controller(g, config=ControllerConfig())
    off.reset(FsmState(**LOADING_LEFT))
    assert step(off) == 0.0  # the paper's: passive until Support Ready
    early = Controller(g, config=ControllerConfig(**ON))
    early.reset(FsmState(support="left", phase=Phase.LOADING, steps=2))
    assert step(early) == 0.0  # the walk's third step (2 exchanges so far) is still the launch: passive


def test_with_the_loading_ankle_the_two_add_each_on_its_side_of_its_reference():
    g = load_gains("walker")
    both = ControllerConfig(**ON, loading_ankle="stance-rate", loading_ankle_gain=3.0, loading_ankle_ref=0.5)
    c = Controller(g, config=both)
    c.reset(FsmState(**LOADING_LEFT))
    assert step(c, rate=1.8) == pytest.approx(2.0 * 0.8, rel=1e-12)  # the brake alone: above both references
    assert step(c, rate=0.2) == pytest.approx(-3.0 * 0.3, rel=1e-12)  # the loading ankle alone
    assert step(c, rate=0.7) == 0.0  # between them: passive
    launch = Controller(g, config=both)
    launch.reset(FsmState(support="left", phase=Phase.LOADING, steps=0))
    assert step(launch, rate=0.2) == pytest.approx(-3.0 * 0.3, rel=1e-12)  # the loading ankle acts from the start
    assert step(launch, rate=1.8) == 0.0  # and the brake not before loading_brake_from
    # references crossed (ankle 2.0 above the brake's 1.0): at 1.5 rad/s both act and add
    crossed = Controller(g, config=dataclasses.replace(both, loading_ankle_ref=2.0))
    crossed.reset(FsmState(**LOADING_LEFT))
    assert step(crossed, rate=1.5) == pytest.approx(2.0 * 0.5 - 3.0 * 0.5, rel=1e-12)


def test_off_and_a_zero_gain_are_the_paper_law_bit_for_bit():
    assert ControllerConfig().loading_brake == "off"
    gains, config, spec = gain_set_parts("robust")
    base = simulate(gains, duration=3.0, controller=config, spec=spec)
    for same_config in (dataclasses.replace(config, loading_brake_gain=5.0, loading_brake_ref=0.0),  # off: unused
                        dataclasses.replace(config, loading_brake="stance-rate", loading_brake_gain=0.0)):  # fmt: skip
        same = simulate(gains, duration=3.0, controller=same_config, spec=spec)
        assert np.array_equal(base.qpos, same.qpos) and np.array_equal(base.torque, same.torque)
        assert base.summary == same.summary
    on = simulate(gains, duration=3.0, controller=dataclasses.replace(config, loading_brake="stance-rate",
                                                                      loading_brake_ref=1.0), spec=spec)  # fmt: skip
    assert not np.array_equal(base.torque, on.torque)


def test_the_controller_object_and_the_kernel_agree_with_the_brake_on():
    # the start phase off: it is a modulator of the simulation, which a bare Controller does not run
    gains, config, spec = gain_set_parts("robust", loading_brake="stance-rate", loading_brake_ref=1.0,
                                         loading_brake_from=1.0, start_phase="off")
    traj = simulate(gains, duration=1.5, controller=config, spec=spec)
    landing = traj.leg_mode == int(LegMode.LANDING)
    ankles = np.where(landing[:, 0], traj.torque[:, 1], 0.0) + np.where(landing[:, 1], traj.torque[:, 3], 0.0)
    assert ankles.max() > 0.1  # it did act (plantarflexion in LOADING)
    assert_the_controller_replays(traj, gains, config, spec)


def test_a_forward_push_early_in_the_step_that_fells_robust_is_survived_with_the_brake():
    """The law's reason to exist, on the shipped gait: +3 N s at phase 1/4 of the step from exchange 5 fells
    `robust` (its swing knee lands bent, docs/explanation/research/loading_brake.md) and not with the brake."""
    gains, config, spec = gain_set_parts("robust")
    t5, period, _, _ = step_at(simulate(gains, duration=8.0, controller=config, spec=spec), 5)  # the referee's
    push = (t5 + 0.25 * period, 3.0)
    assert simulate(gains, duration=8.0, controller=config, spec=spec, push=push).summary["fell"]
    braked = dataclasses.replace(config, loading_brake="stance-rate")
    assert not simulate(gains, duration=8.0, controller=braked, spec=spec, push=push).summary["fell"]


def test_the_first_steps_launch_unbraked_by_default():
    """loading_brake_from's reason: braked from its first LOADING, `robust` falls from a 1.2 m/s start it walks
    without the brake; from the default (the walk's third step) on, it walks it."""
    gains, config, spec = gain_set_parts("robust")
    fast = InitialCondition(speed=1.2)
    assert not simulate(gains, duration=4.0, controller=config, spec=spec, initial=fast).summary["fell"]
    braked = dataclasses.replace(config, loading_brake="stance-rate")
    assert braked.loading_brake_from == 2.0
    assert not simulate(gains, duration=4.0, controller=braked, spec=spec, initial=fast).summary["fell"]
    at_once = dataclasses.replace(braked, loading_brake_from=0.0)
    assert simulate(gains, duration=4.0, controller=at_once, spec=spec, initial=fast).summary["fell"]


def test_the_settings_are_left_out_of_the_config_table_while_off_and_the_gain_is_learnable():
    """A run journalled before the loading brake existed keeps its identity."""
    assert_left_out_while_off("loading_brake", ON)
    assert "loading_brake_gain" in LEARNABLE and "loading_brake_ref" not in LEARNABLE


@pytest.mark.parametrize(
    "table, message",
    [
        ({"loading_brake": "on"}, "controller.loading_brake must be one of 'off', 'stance-rate', got 'on'"),
        ({"loading_brake_gain": float("inf")}, "controller.loading_brake_gain must be finite"),
        ({"loading_brake_ref": "fast"}, "controller.loading_brake_ref must be a number, got 'fast'"),
        ({"loading_brake_from": 1.5}, "controller.loading_brake_from must be a whole number of support exchanges >= 0"),
        ({"loading_brake_from": -1}, "controller.loading_brake_from must be a whole number of support exchanges >= 0"),
        ({"loading_brake_from": True}, "controller.loading_brake_from must be a whole number of support exchanges >= 0, "
                                       "got True; e.g. 2"),
        ({"loading_brake_from": "2"}, "controller.loading_brake_from must be a whole number of support exchanges >= 0"),
        ({"loading_brake_from": float("nan")}, "controller.loading_brake_from must be a whole number"),
    ],
)  # fmt: skip
def test_bad_settings_are_one_line_errors(table, message):
    assert_one_line_config_error(table, message)
