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
