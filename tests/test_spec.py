import dataclasses

import pytest

from biped.errors import BipedError
from biped.robot.spec import RobotSpec


def test_defaults_are_table_one():
    s = RobotSpec()
    assert (s.foot_mass, s.foot_length, s.foot_width, s.foot_inertia) == (0.7, 0.150, 0.070, 3.289e-3)
    assert (s.shank_mass, s.shank_length, s.shank_inertia) == (1.0, 0.250, 34.286e-3)
    assert (s.thigh_mass, s.thigh_length, s.thigh_inertia) == (2.45, 0.250, 34.286e-3)
    assert (s.torso_mass, s.torso_width, s.torso_height, s.torso_inertia) == (5.0, 0.120, 0.220, 200.305e-3)
    assert s.total_mass == pytest.approx(13.3)


def test_geometric_inertia_follows_link_sizes():
    g = RobotSpec().with_geometric_inertia()
    assert g.shank_inertia == pytest.approx(1.0 * 0.25**2 / 12)  # 5.2e-3, not Table I's 34.286e-3
    assert g.thigh_inertia == pytest.approx(2.45 * 0.25**2 / 12)
    assert g.torso_inertia == pytest.approx(5.0 * (0.12**2 + 0.22**2) / 12)
    assert g.foot_inertia == pytest.approx(0.7 * (0.15**2 + 0.05**2) / 12, rel=1e-12)  # a box ankle_height high


def test_the_standing_torso_com_height_by_hand():
    """Thigh, shank and ankle height make the 0.55 m leg; the torso's COM is half its 0.22 m above the hip."""
    s = RobotSpec()
    assert s.leg_length == pytest.approx(0.55, abs=1e-15)
    assert s.standing_torso_com_height == pytest.approx(0.55 + 0.11, abs=1e-15)


def test_the_torque_limit_and_the_contact_time_constant_bounds_are_inclusive():
    """1e4 N m is the largest motor torque allowed, a contact time constant of two timesteps the shortest."""
    s = RobotSpec()
    assert dataclasses.replace(s, hip_torque_limit=1e4, ankle_torque_limit=1e4).hip_torque_limit == 1e4
    with pytest.raises(BipedError, match="RobotSpec.ankle_torque_limit must be at most 10000 N m, got 10001"):
        dataclasses.replace(s, ankle_torque_limit=1e4 + 1.0)
    assert dataclasses.replace(s, contact_timeconst=2 * s.timestep).contact_timeconst == 2 * s.timestep
    with pytest.raises(BipedError, match=r"contact_timeconst \(.*\) must be at least twice the timestep"):
        dataclasses.replace(s, contact_timeconst=1.9 * s.timestep)


def test_to_json_is_to_dict_and_reads_back():
    import json

    s = RobotSpec(knee_damping=1.5, hip_mechanism="bisecting")
    assert json.loads(s.to_json()) == s.to_dict()
    assert RobotSpec.from_mapping(json.loads(s.to_json())) == s


def test_tipping_torques_follow_geometry():
    s = RobotSpec()
    assert s.toe_tipping_torque == pytest.approx(13.3 * 9.81 * (0.100 - 0.005))
    assert s.heel_tipping_torque == pytest.approx(13.3 * 9.81 * (0.050 - 0.005))


@pytest.mark.parametrize(
    "change, fragment",
    [
        (dict(thigh_mass=-1.0), "thigh_mass must be > 0"),
        (dict(knee_damping=float("nan")), "knee_damping must be finite"),
        (dict(shank_length="long"), "shank_length must be a number"),
        (dict(heel_offset=0.2), "heel_offset"),
        (dict(hip_range=(1.0, -1.0)), "low < high"),
        (dict(hip_torque_limit=1e30), "hip_torque_limit must be at most"),
    ],
)
def test_bad_values_name_the_field(change, fragment):
    with pytest.raises(BipedError, match=fragment):
        dataclasses.replace(RobotSpec(), **change)


@pytest.mark.parametrize("name", ["foot_length", "foot_width", "shank_length", "thigh_length", "torso_width",
                                  "torso_height", "heel_offset", "ankle_height", "contact_radius"])
def test_every_length_beyond_10_m_is_refused_naming_the_unit(name):
    """A shank of 250 (mm meant) or 1e6 m was simulated as given: the robot stood on a 1000 km leg."""
    with pytest.raises(BipedError, match=rf"RobotSpec.{name} must be at most 10 m, got 250; lengths are in m \(the default is "):
        dataclasses.replace(RobotSpec(), **{name: 250.0})


def test_lengths_up_to_10_m_are_kept():
    spec = dataclasses.replace(RobotSpec(), shank_length=10.0, thigh_length=10.0, torso_height=10.0, foot_length=10.0)
    assert (spec.shank_length, spec.foot_length) == (10.0, 10.0)


def test_from_mapping():
    s = RobotSpec.from_mapping({"knee_damping": 1.5, "inertia": "geometric", "hip_range": [-0.5, 1.0]})
    assert s.knee_damping == 1.5 and s.hip_range == (-0.5, 1.0)
    assert s.shank_inertia == pytest.approx(1.0 * 0.25**2 / 12)
    with pytest.raises(BipedError, match="unknown robot parameter 'knee_dampign'"):
        RobotSpec.from_mapping({"knee_dampign": 1.0})
    with pytest.raises(BipedError, match="inertia must be"):
        RobotSpec.from_mapping({"inertia": "cad"})


def test_the_friction_cone_is_mujocos_and_the_default_leaves_the_model_and_the_spec_as_they_were():
    from biped.robot.mjcf import build_model, mjcf

    with pytest.raises(BipedError, match="RobotSpec.friction_cone must be one of 'pyramidal', 'elliptic', got 'round'"):
        RobotSpec(friction_cone="round")
    with pytest.raises(BipedError, match="friction_cone must be one of .* got 1"):
        RobotSpec.from_mapping({"friction_cone": 1})
    default, elliptic = RobotSpec(), RobotSpec.from_mapping({"friction_cone": "elliptic"})
    assert "cone=" not in mjcf(default) and "friction_cone" not in default.to_dict()  # journals keep their identity
    assert ' cone="elliptic"' in mjcf(elliptic) and elliptic.to_dict()["friction_cone"] == "elliptic"
    import mujoco

    assert build_model(elliptic).opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert build_model(default).opt.cone == mujoco.mjtCone.mjCONE_PYRAMIDAL
    assert RobotSpec.from_mapping(elliptic.to_dict()) == elliptic


def test_the_hip_mechanism_is_none_or_bisecting_and_the_default_leaves_the_model_and_the_spec_as_they_were():
    from biped.robot.mjcf import mjcf

    with pytest.raises(BipedError, match="^RobotSpec.hip_mechanism must be one of 'none', 'bisecting', got 'bisect'$"):
        RobotSpec(hip_mechanism="bisect")
    with pytest.raises(BipedError, match="hip_mechanism must be one of .* got True"):
        RobotSpec.from_mapping({"hip_mechanism": True})
    default, bisecting = RobotSpec(), RobotSpec.from_mapping({"hip_mechanism": "bisecting"})
    assert "<equality>" not in mjcf(default) and "hip_mechanism" not in default.to_dict()  # journals keep their identity
    assert "<equality>" in mjcf(bisecting) and bisecting.to_dict()["hip_mechanism"] == "bisecting"
    assert RobotSpec.from_mapping(bisecting.to_dict()) == bisecting
    text = mjcf(bisecting)  # the equality block is all it adds
    assert text[: text.index("\n  <equality>")] + text[text.index("</equality>") + len("</equality>"):] == mjcf(default)


def test_zero_is_a_damping_or_a_stiffness_but_no_mass_and_the_sphere_must_be_below_the_ankle():
    """Dampers and springs may be absent (0 allowed, below refused); a mass, a length or a time of 0 is refused,
    and a contact sphere as large as the ankle's height above the sole is refused as one larger."""
    s = RobotSpec()
    assert dataclasses.replace(s, knee_damping=0.0, ankle_stiffness=0.0).knee_damping == 0.0
    with pytest.raises(BipedError, match="RobotSpec.knee_damping must be >= 0, got -0.1"):
        dataclasses.replace(s, knee_damping=-0.1)
    with pytest.raises(BipedError, match="RobotSpec.thigh_mass must be > 0, got 0.0"):
        dataclasses.replace(s, thigh_mass=0.0)
    with pytest.raises(BipedError, match="contact_radius must be smaller than ankle_height"):
        dataclasses.replace(s, contact_radius=s.ankle_height)
    assert dataclasses.replace(s, contact_radius=0.9 * s.ankle_height).contact_radius == 0.9 * s.ankle_height


def test_the_reporting_ranges_by_default():
    """The ranges a walk's summary checks its joints against (not stops): hip -1.0 to 1.5 rad, ankle +-0.7 rad."""
    s = RobotSpec()
    assert (s.hip_range, s.ankle_range) == ((-1.0, 1.5), (-0.7, 0.7))


def test_from_mapping_of_no_table_and_an_array_for_a_choice_are_one_line():
    # None was "'NoneType' object is not iterable" (the other tables said what), an array NumPy's "truth value of an
    # array ... is ambiguous" (hostile api3, s14)
    import numpy as np

    with pytest.raises(BipedError, match="the robot parameters in robot must be a table"):
        RobotSpec.from_mapping(None)
    with pytest.raises(BipedError, match="robot.hip_mechanism must be a text"):
        RobotSpec(hip_mechanism=np.zeros((2, 3)))
