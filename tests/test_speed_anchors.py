"""Anchors of a gain schedule named by gain sets, and the schedule's refusal of anchors of another controller."""

import numpy as np
import pytest

from _cli import assert_one_line_error, run_main
from biped.control.config import ControllerConfig
from biped.control.gains import load_gain_set
from biped.control.speed import STRUCTURE, anchor_structure, anchor_table, check_anchors
from biped.errors import BipedError


def _own(name: str) -> tuple[float, ...]:
    gs = load_gain_set(name)
    c = gs.settings["controller"]
    return (*gs.gains.to_vector(), c["balance_cd"], c["balance_cv"])


def test_an_anchor_named_by_a_gain_set_is_its_fifteen_numbers():
    gs = load_gain_set("upright")
    c = gs.settings["controller"]
    named = check_anchors([{"speed": 0.66, "gains": "upright"}])
    assert named == check_anchors([anchor_table(0.66, gs.gains, c["balance_cd"], c["balance_cv"])])
    assert named == ((0.66, *_own("upright")),)
    # in a config, with the controller upright was learned with, the anchor is the same numbers
    config = ControllerConfig.from_mapping({**c, "speed": 0.5, "speed_anchors": [{"speed": 0.66, "gains": "upright"}]})
    assert config.speed_anchors == named


def test_the_structure_of_a_gain_set_and_its_defaults():
    assert anchor_structure(load_gain_set("upright").settings["controller"])["torso_integral"] == "walk"
    sturdy = anchor_structure(load_gain_set("sturdy").settings["controller"])
    assert sturdy["torso_integral"] == "step" and sturdy["balance_feedback"] == "swing-hip"  # step: the default
    assert set(sturdy) <= set(STRUCTURE) and {"balance_feedback", "torso_integral"} <= set(sturdy)


@pytest.mark.parametrize(
    "controller, anchors, words",
    [
        # upright's torso integral runs over the walk; a controller that resets it every step cannot schedule it
        ({"balance_feedback": "swing-hip"}, [{"speed": 0.66, "gains": "upright"}],
         ["speed_anchors[0]", "gain set 'upright'", "torso_integral 'walk'", "this controller 'step'"]),
        # mixed: sturdy (step) beside upright (walk) under a walk controller: the step anchor is named
        ({"balance_feedback": "swing-hip", "torso_integral": "walk"},
         [{"speed": 0.66, "gains": "upright"}, {"speed": 0.64, "gains": "sturdy"}],
         ["speed_anchors[1]", "gain set 'sturdy'", "torso_integral 'step'", "this controller 'walk'"]),
        ({}, [{"speed": 0.64, "gains": "sturdy"}], ["balance_feedback 'swing-hip'", "this controller 'off'"]),
        # the swing timing and the push-off's end change what the gains do, as the laws above do
        ({"balance_feedback": "swing-hip", "swing_timing": "stance-rate"}, [{"speed": 0.64, "gains": "sturdy"}],
         ["speed_anchors[0]", "gain set 'sturdy'", "swing_timing 'off'", "this controller 'stance-rate'"]),
        ({"balance_feedback": "swing-hip", "push_off_end": "toe-off"}, [{"speed": 0.64, "gains": "sturdy"}],
         ["push_off_end 'ready'", "this controller 'toe-off'"]),
        ({"balance_feedback": "swing-hip", "push_off_timing": "stance-rate"}, [{"speed": 0.64, "gains": "sturdy"}],
         ["push_off_timing 'off'", "this controller 'stance-rate'"]),
        ({"balance_feedback": "swing-hip", "loading_ankle": "stance-rate"}, [{"speed": 0.64, "gains": "sturdy"}],
         ["loading_ankle 'off'", "this controller 'stance-rate'"]),
        ({"balance_feedback": "swing-hip", "mirror_step": "stance-lean"}, [{"speed": 0.64, "gains": "sturdy"}],
         ["mirror_step 'off'", "this controller 'stance-lean'"]),
        ({"balance_feedback": "swing-hip", "knee_hold": "loading"}, [{"speed": 0.64, "gains": "sturdy"}],
         ["knee_hold 'off'", "this controller 'loading'"]),
        ({}, [{"gains": "sturdy"}], ["speed_anchors[0] is missing 'speed'"]),
        ({}, [{"speed": 0.6, "gains": "sturdy", "kp1": 3.0}], ["unknown key 'kp1' beside 'gains'"]),
        ({}, [{"speed": 0.6, "gains": "no-such-set"}], ["speed_anchors[0].gains", "no gains named 'no-such-set'"]),
        ({}, [{"speed": 0.6, "gains": 3}], ["speed_anchors[0].gains must be a gain set's name"]),
    ],
)  # fmt: skip
def test_anchors_of_another_controller_are_refused_in_one_line(controller, anchors, words):
    with pytest.raises(BipedError) as e:
        ControllerConfig.from_mapping({**controller, "speed_anchors": anchors})
    assert "\n" not in str(e.value)
    for w in words:
        assert w in str(e.value)


def test_the_command_line_refuses_a_mixed_schedule_with_exit_2(tmp_path, capfd):
    config = tmp_path / "mixed.toml"
    config.write_text('[controller]\nbalance_feedback = "swing-hip"\ntorso_integral = "walk"\n'
                      'speed_anchors = [{speed = 0.66, gains = "upright"}, {speed = 0.64, gains = "sturdy"}]\n')  # fmt: skip
    proc = run_main(capfd, "walk", "--config", str(config), "--gains", "upright", "--duration", "1")
    assert_one_line_error(proc, "(gain set 'sturdy') has torso_integral 'step'")


def test_a_schedule_of_one_named_anchor_walks_like_its_numbers():
    """The named anchor and its numbers give the same walk, bit for bit."""
    from biped.sim.simulate import simulate

    gs = load_gain_set("upright")
    c = dict(gs.settings["controller"])
    named = ControllerConfig.from_mapping({**c, "speed": 0.6, "speed_anchors": [{"speed": 0.66, "gains": "upright"}]})
    numbers = ControllerConfig.from_mapping({**c, "speed": 0.6, "speed_anchors": [[0.66, *_own("upright")]]})
    a = simulate(gs.gains, duration=2.0, controller=named)
    b = simulate(gs.gains, duration=2.0, controller=numbers)
    assert np.array_equal(a.qpos, b.qpos)


def test_a_gain_set_without_balance_feedback_anchors_it_at_zero():
    """walker carries no controller settings: its anchor's balance_cd and balance_cv are the feedback off, 0."""
    gs = load_gain_set("walker")
    assert "controller" not in gs.settings
    (anchor,) = check_anchors([{"speed": 0.5, "gains": "walker"}])
    assert anchor == (0.5, *gs.gains.to_vector(), 0.0, 0.0)
