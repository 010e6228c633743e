"""biped.control.config: every value ControllerConfig refuses is refused with a message naming it, the edges
it takes are taken, and to_dict leaves out exactly what an older run's identity never held."""

from __future__ import annotations

import numpy as np
import pytest

from biped.control.config import ControllerConfig
from biped.control.step_feedback import StepFeedbackConfig
from biped.errors import BipedError

#: (keys, the message's start): each refused, with the value shown.
REFUSED = [
    ({"fall_height_fraction": 1.0}, r"controller.fall_height_fraction is a fraction .* in \(0, 1\), got 1;"),
    ({"fall_height_fraction": 1.5}, r"controller.fall_height_fraction is a fraction .* got 1.5;"),
    ({"swing_foot_pitch": 1.01}, r"controller.swing_foot_pitch must be within \+-1 rad \(toe down positive\), got 1.01"),
    ({"swing_foot_pitch": -1.5}, r"controller.swing_foot_pitch must be within \+-1 rad .*got -1.5"),
    ({"start_phase": "speed", "start_phase_ref": 0.0}, r"controller.start_phase_ref must be > 0, got 0$"),
    ({"start_phase": "speed", "start_phase_duration": 0.0}, r"controller.start_phase_duration must be > 0, got 0$"),
    ({"fast_start": "speed", "fast_start_ref": 0.0}, r"controller.fast_start_ref must be > 0, got 0$"),
    ({"fast_start": "speed", "fast_start_duration": -0.5}, r"controller.fast_start_duration must be > 0, got -0.5$"),
]


@pytest.mark.parametrize("keys, message", REFUSED, ids=[" ".join(f"{k}={v}" for k, v in t.items()) for t, _ in REFUSED])
def test_a_refused_value_is_refused_with_its_message(keys, message):
    with pytest.raises(BipedError, match=message):
        ControllerConfig(**keys)


def test_the_edges_of_the_ranges_are_taken():
    assert ControllerConfig(fall_height_fraction=0.99).fall_height_fraction == 0.99
    for pitch in (1.0, -1.0):  # MAX_FOOT_PITCH itself
        assert ControllerConfig(swing_foot_pitch=pitch).swing_foot_pitch == pitch
    c = ControllerConfig(start_phase="speed", start_phase_ref=0.01, start_phase_duration=0.5)
    assert (c.start_phase_ref, c.start_phase_duration) == (0.01, 0.5)


def test_a_speed_number_becomes_a_float_and_a_schedule_stays_its_text():
    number = ControllerConfig(speed=1)
    assert number.speed == 1.0 and type(number.speed) is float
    assert ControllerConfig(speed="0.6").speed == "0.6"


TABLE = {"params": ["theta_sp2", "kpo"], "coordinates": ["hip_vx", "pitch"], "fixed_point": [0.7, 0.1],
         "gain": [[0.5, -1.0], [10.0, 0.0]], "limit": [0.05, 2.0]}  # fmt: skip


def test_step_feedback_is_a_table_or_its_config_and_to_dict_gives_it_back_as_a_table():
    design = StepFeedbackConfig.from_mapping(TABLE)
    from_table = ControllerConfig(step_feedback=TABLE)
    assert from_table.step_feedback == design
    assert ControllerConfig(step_feedback=design).step_feedback is design
    assert from_table.to_dict()["step_feedback"] == design.to_dict()
    assert "step_feedback" not in ControllerConfig().to_dict()


def test_from_mapping_builds_the_config_and_names_the_source():
    c = ControllerConfig.from_mapping({"cop_margin": 0.9}, source="mine.toml")
    assert isinstance(c, ControllerConfig) and c.cop_margin == 0.9
    with pytest.raises(BipedError, match="unknown controller parameter 'copmargin' in mine.toml"):
        ControllerConfig.from_mapping({"copmargin": 0.9}, source="mine.toml")


def test_to_dict_leaves_out_the_laws_that_are_off_and_the_foot_fields_at_their_defaults():
    plain = ControllerConfig().to_dict()
    assert "control_period" in plain and "cop_margin" in plain
    for left_out in ("retraction", "retraction_rate", "start_phase_ref", "swing_timing_gain", "swing_foot_pitch",
                     "push_off_end"):  # fmt: skip
        assert left_out not in plain
    on = ControllerConfig(retraction="release", swing_foot_pitch=-0.1).to_dict()
    assert on["retraction"] == "release" and "retraction_rate" in on and on["swing_foot_pitch"] == -0.1
    assert "start_phase_ref" not in on and "push_off_end" not in on
    assert ControllerConfig.from_mapping(on) == ControllerConfig(retraction="release", swing_foot_pitch=-0.1)


@pytest.mark.parametrize("key", ["support_ankle_bound", "loading_brake", "swing_timing", "torso_integral", "retraction"])
def test_an_array_for_a_mode_is_one_line_naming_the_key(key):
    # "truth value of an array ... is ambiguous" for every mode text (hostile api3, s14)
    import numpy as np

    with pytest.raises(BipedError, match=f"controller.{key} must be a text such as"):
        ControllerConfig(**{key: np.zeros((2, 3))})


@pytest.mark.parametrize("kwargs, fragment", [
    (dict(speed_anchors=np.zeros((2, 3))), "controller.speed_anchors must be a list of anchor tables"),
    (dict(speed_anchors=np.zeros(3, dtype=int)), "controller.speed_anchors must be a list of anchor tables"),
    (dict(speed_anchors=0), "controller.speed_anchors must be a list of anchor tables"),
    (dict(step_feedback=np.zeros((2, 3))), "controller.step_feedback must be a table with keys"),
])  # fmt: skip
def test_an_array_where_a_table_belongs_is_one_line(kwargs, fragment):
    """An array's truth value was NumPy's 'ambiguous' ValueError (research/hostile api3, s14)."""
    with pytest.raises(BipedError, match=fragment):
        ControllerConfig(**kwargs)
    assert ControllerConfig(speed_anchors=()).speed_anchors == () and ControllerConfig(speed_anchors=None).speed_anchors == ()
