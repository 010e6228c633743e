"""When the control tick counts a torque as clipped (biped/control/tick.py, ``saturated``).

A torque is clipped only if clipping changed it: a command beyond a motor
limit or a tipping bound.  A command of 0 under a bound of 0 (a support foot
carrying no load), or one exactly at its limit, passes unchanged and is not
counted; the walk summary's ``saturated_fraction`` is the mean of this flag.
"""

from __future__ import annotations

import pytest

from biped.control.config import ControllerConfig
from biped.control.controller import Controller
from biped.control.fsm import FsmState, Phase
from biped.control.gains import NAMES, Gains, load_gains
from biped.robot.physics import LegState, Measurement
from biped.sim.simulate import simulate

from _controller import leg

ZERO = Gains.from_vector([0.0] * len(NAMES))
#: Zero feedback, and a gait angle the swing thigh (at 0) has not reached, so the tick
#: stays in BALANCE and its support ankle law (1) runs under the tipping bounds.
BASE = ZERO.replace(theta_sp2=0.3)


def step(gains: Gains, support: LegState, *, config: ControllerConfig | None = None, phase=Phase.BALANCE):
    c = Controller(gains, config=config)
    c.reset(FsmState(support="right", phase=phase))
    torques = c.step(Measurement(0.0, 0.0, 0.0, 0.0, 0.65, support, leg()))
    assert c.state.phase == phase
    return torques, c.saturated


@pytest.mark.parametrize("phase", [Phase.BALANCE, Phase.LOADING])
def test_a_zero_command_under_a_zero_bound_is_not_clipped(phase):
    # no load on the support foot: the tipping bounds are both 0, and zero gains command 0
    torques, saturated = step(BASE, leg(), phase=phase)
    assert torques == (0.0, 0.0, 0.0, 0.0)
    assert not saturated


def test_a_command_beyond_a_zero_bound_is_clipped():
    gains = BASE.replace(ka1=10.0)
    (_, ankle, _, _), saturated = step(gains, leg(leg=0.1))  # commands 1 N m on a foot with no load
    assert ankle == 0.0
    assert saturated


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_a_command_exactly_at_the_constant_bound_is_not_clipped_and_one_past_it_is(sign):
    config = ControllerConfig(support_ankle_bound="constant")
    limit = config.support_ankle_plantar_limit if sign > 0 else config.support_ankle_dorsi_limit
    loaded = dict(heel_force=60.0, toe_force=60.0)
    # ka1 * leg is exactly the bound (leg = 1 rad keeps the product exact)
    (_, ankle, _, _), saturated = step(BASE.replace(ka1=limit), leg(leg=sign, **loaded), config=config)
    assert ankle == sign * limit and not saturated
    (_, ankle, _, _), saturated = step(BASE.replace(ka1=2 * limit), leg(leg=sign, **loaded), config=config)
    assert ankle == sign * limit and saturated


def test_zero_gains_report_no_clipped_torque_in_a_walk():
    """Issue 19 item 12: all-zero gains reported "torque clipped 66 %"."""
    summary = simulate(ZERO, duration=1.0).summary
    assert summary["saturated_fraction"] == 0.0


def test_a_walk_that_presses_its_bounds_still_reports_them():
    # walker drives its support ankle into the tipping bounds in most of its balance phases
    assert simulate(load_gains("walker"), duration=2.0).summary["saturated_fraction"] > 0.3


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_a_swing_ankle_command_exactly_at_the_motor_limit_is_not_clipped_and_one_past_it_is(sign):
    """Law (2) with kp1 alone on a swing foot pitched 1 rad the other way commands exactly the ankle motor's
    limit (either sign): it passes unchanged and unflagged; twice the gain is clipped to the limit and flagged."""
    from biped.robot.spec import RobotSpec

    limit = RobotSpec().ankle_torque_limit
    for kp1, clipped in ((limit, False), (2 * limit, True)):
        c = Controller(BASE.replace(kp1=kp1))
        c.reset(FsmState(support="right", phase=Phase.BALANCE))
        _, _, _, ankle_left = c.step(Measurement(0.0, 0.0, 0.0, 0.0, 0.65, leg(), leg(foot=-sign)))
        assert c.state.phase == Phase.BALANCE
        assert ankle_left == sign * limit and c.saturated is clipped


def test_the_filtered_foot_forces_by_hand():
    """Each foot's force is its heel's plus its toe's, low-passed: y += alpha (u - y), alpha = 1 - exp(-Ts / tau),
    from reset's robot weight on the support foot and nothing on the other."""
    import math

    from biped.robot.spec import RobotSpec

    config = ControllerConfig()
    alpha = 1.0 - math.exp(-config.control_period / config.force_filter_tau)
    weight = RobotSpec().total_mass * RobotSpec().gravity
    c = Controller(BASE, config=config)
    c.reset(FsmState(support="right", phase=Phase.BALANCE))
    c.step(Measurement(0.0, 0.0, 0.0, 0.0, 0.65, leg(heel_force=30.0, toe_force=40.0), leg(heel_force=5.0, toe_force=7.0)))
    assert c.filtered_force["right"] == pytest.approx(weight + alpha * (70.0 - weight), rel=1e-14)
    assert c.filtered_force["left"] == pytest.approx(alpha * 12.0, rel=1e-14)


def test_a_swing_foot_pitch_at_its_1_rad_bound_is_the_setpoint_of_law_2():
    c = Controller(BASE.replace(kp1=10.0), config=ControllerConfig(swing_foot_pitch=1.0))
    c.reset(FsmState(support="right", phase=Phase.BALANCE))
    _, _, _, ankle_left = c.step(Measurement(0.0, 0.0, 0.0, 0.0, 0.65, leg(), leg(foot=0.2)))
    assert ankle_left == pytest.approx(10.0 * (1.0 - 0.2), rel=1e-15)  # kp1 (setpoint - foot), ki1 = 0


def test_support_commands_exactly_at_their_motor_limits_are_not_clipped():
    """Law (5) with kp3 alone on a torso pitched 1 rad back commands exactly the hip motor's 40 N m; law (1) with
    ka1 alone on a leg leaning 1 rad back, under constant bounds as wide as an ankle motor of 11.5 N m, exactly
    that motor's limit: both pass unchanged and unflagged."""
    from biped.robot.spec import RobotSpec

    config = ControllerConfig(support_ankle_bound="constant")
    plantar = config.support_ankle_plantar_limit
    spec = RobotSpec(ankle_torque_limit=plantar)
    loaded = leg(heel_force=60.0, toe_force=60.0, leg=1.0)
    for gains, pitch, index, limit in ((BASE.replace(kp3=spec.hip_torque_limit), -1.0, 0, spec.hip_torque_limit),
                                       (BASE.replace(ka1=plantar), 0.0, 1, plantar)):  # fmt: skip
        c = Controller(gains, config=config, spec=spec)
        c.reset(FsmState(support="right", phase=Phase.BALANCE))
        torques = c.step(Measurement(0.0, pitch, 0.0, 0.0, 0.65, loaded, leg()))
        assert c.state.phase == Phase.BALANCE
        assert torques[index] == limit and not c.saturated
