"""The opt-in swing-foot clearance: push_off_end = "toe-off" and swing_foot_pitch (law (2)'s setpoint)."""

import pytest

from biped.control import laws
from biped.control.config import ControllerConfig
from biped.control.controller import Controller
from biped.control.fsm import FsmState, Phase
from biped.control.gains import load_gain_set, load_gains
from biped.errors import BipedError
from biped.robot.physics import Measurement
from biped.robot.spec import RobotSpec
from biped.sim.simulate import simulate

from _controller import assert_the_controller_replays, gain_set_parts, leg


def test_the_pitched_law_by_hand():
    # setpoint -0.1 rad (toe up), foot at +0.2 (toe down): error -0.3; integral 0.01 + (-0.3)(0.003)
    torque, integral = laws.swing_ankle_pitched(0.2, 0.01, 20.0, 2.0, -0.1, 0.003)
    assert integral == pytest.approx(0.01 - 0.0009, abs=1e-15)
    assert torque == pytest.approx(20.0 * -0.3 + 2.0 * (0.01 - 0.0009), abs=1e-12)
    # at setpoint 0 it is eq. (2), bit for bit
    assert laws.swing_ankle_pitched(0.2, 0.01, 20.0, 2.0, 0.0, 0.003) == laws.swing_ankle(0.2, 0.01, 20.0, 2.0, 0.003)


def _loading(config, *, left_force):
    """The left ankle's torques over 10 ticks of LOADING (right leg landed, heel only, 0.3 rad behind
    vertical, so Support Ready cannot fire), the left (push-off) foot at 0.4 rad toe down with
    ``left_force`` N on its toe."""
    g = load_gains("walker")
    c = Controller(g, config=config)
    c.reset(FsmState(support="right", phase=Phase.LOADING))
    right = leg(heel_force=120.0, leg=-0.3)
    left = leg(foot=0.4, toe_force=left_force)
    out = []
    for _ in range(10):
        _, _, _, ankle_left = c.step(Measurement(0.0, 0.0, 0.0, 0.0, 0.65, right, left))
        assert c.state.phase == Phase.LOADING
        out.append(ankle_left)
    return g, out


def test_toe_off_runs_law_2_on_a_push_off_foot_in_the_air_and_pushes_while_it_touches():
    config = ControllerConfig(push_off_end="toe-off", swing_foot_pitch=-0.1)
    g, torques = _loading(config, left_force=0.0)
    dt, integral = config.control_period, 0.0
    for n, torque in enumerate(torques):
        integral += (-0.1 - 0.4) * dt
        assert torque == pytest.approx(g.kp1 * (-0.5) + g.ki1 * integral, rel=1e-12), n
    # on the ground (50 N on the toe, above contact_threshold): law (3), kpo x 0.3, as without the option
    _, touching = _loading(config, left_force=50.0)
    assert touching == pytest.approx([g.kpo * 0.3] * 10, rel=1e-12)
    _, paper = _loading(ControllerConfig(), left_force=0.0)
    assert paper == pytest.approx([g.kpo * 0.3] * 10, rel=1e-12)  # the paper's: pushing in the air too


def test_the_pitch_setpoint_moves_law_2_in_balance():
    g = load_gains("walker")
    config = ControllerConfig(swing_foot_pitch=-0.2)
    c = Controller(g, config=config)
    c.reset(FsmState(support="right", phase=Phase.BALANCE))
    right = leg(heel_force=60.0, toe_force=60.0, leg=-0.3)
    left = leg(foot=0.1, knee=0.5)  # knee bent: the swing leg is not ready
    integral = 0.0
    for n in range(10):
        integral += (-0.2 - 0.1) * config.control_period
        _, _, _, ankle_left = c.step(Measurement(0.0, 0.0, 0.0, 0.0, 0.65, right, left))
        assert c.state.phase == Phase.BALANCE
        assert ankle_left == pytest.approx(g.kp1 * -0.3 + g.ki1 * integral, rel=1e-12), n


def test_off_is_the_default_and_left_out_of_the_config_table():
    assert ControllerConfig().push_off_end == "ready" and ControllerConfig().swing_foot_pitch == 0.0
    table = ControllerConfig().to_dict()
    assert "push_off_end" not in table and "swing_foot_pitch" not in table
    table = ControllerConfig(push_off_end="toe-off", swing_foot_pitch=-0.05).to_dict()
    assert table["push_off_end"] == "toe-off" and table["swing_foot_pitch"] == -0.05
    assert ControllerConfig.from_mapping(table) == ControllerConfig(push_off_end="toe-off", swing_foot_pitch=-0.05)


def test_ready_and_pitch_0_walk_as_the_gain_set_does_bit_for_bit():
    gain_set = load_gain_set("robust-floor-start")
    base = dict(gain_set.settings["controller"])
    spec = RobotSpec(**gain_set.settings["robot"])
    a = simulate(gain_set.gains, duration=3.0, spec=spec, controller=ControllerConfig(**base))
    b = simulate(gain_set.gains, duration=3.0, spec=spec,
                 controller=ControllerConfig(**base, push_off_end="ready", swing_foot_pitch=0.0))  # fmt: skip
    assert (a.qpos == b.qpos).all() and a.summary == b.summary
    c = simulate(gain_set.gains, duration=3.0, spec=spec,
                 controller=ControllerConfig(**base, push_off_end="toe-off", swing_foot_pitch=-0.05))  # fmt: skip
    assert not (a.qpos == c.qpos).all()  # on: another walk


@pytest.mark.parametrize("key, value, words", [
    ("push_off_end", "liftoff", "controller.push_off_end must be one of 'ready', 'toe-off', got 'liftoff'"),
    ("swing_foot_pitch", 1.5, "controller.swing_foot_pitch must be within +-1 rad"),
    ("swing_foot_pitch", float("nan"), "controller.swing_foot_pitch"),
])  # fmt: skip
def test_bad_values_are_one_line_errors(key, value, words):
    with pytest.raises(BipedError, match=words.replace("+", r"\+").replace("(", r"\(")) as e:
        ControllerConfig(**{key: value})
    assert "\n" not in str(e.value)


def test_the_controller_object_and_the_kernel_agree_with_toe_off_and_a_pitch():
    # the start phase off: a modulator, which a bare Controller lacks
    gains, config, spec = gain_set_parts("robust-floor-start", start_phase="off", push_off_end="toe-off",
                                         swing_foot_pitch=-0.05)  # fmt: skip
    traj = simulate(gains, duration=1.5, controller=config, spec=spec)
    assert traj.summary["steps"] >= 2  # a push-off in the air was run
    assert_the_controller_replays(traj, gains, config, spec)
