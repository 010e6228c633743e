"""biped.sim.initial: the initial condition's checks (the posture itself is tested through test_simulate)."""

import re

import pytest

from biped.errors import BipedError
from biped.sim.initial import MAX_START_SPEED, InitialCondition


@pytest.mark.parametrize("speed", [1e6, -1e6, 5.01, -6.0, 1e308])
def test_a_start_speed_beyond_5_m_s_is_refused_naming_it(speed):
    # 1e6 m/s "walked": diverged at the first tick, summarised as a fall like any other
    with pytest.raises(BipedError, match=r"initial.speed must be within \+-5 m/s, got ") as err:
        InitialCondition(speed=speed)
    assert f"{speed:g}" in str(err.value) and "\n" not in str(err.value)


@pytest.mark.parametrize("speed", [MAX_START_SPEED, -MAX_START_SPEED, 0.0, 0.75, -1.0, 1.4])
def test_start_speeds_up_to_5_m_s_either_way_are_kept(speed):
    assert InitialCondition(speed=speed).speed == speed


def test_a_config_s_start_speed_is_refused_naming_the_file():
    from biped.sim.config import SimConfig

    with pytest.raises(BipedError, match=r"initial.speed must be within .* \(in \[initial\] of run.toml\)"):
        SimConfig.from_mapping({"initial": {"speed": 1e6}}, source="run.toml")


@pytest.mark.parametrize("where", ["grid", "sampling"])
def test_the_start_speed_axis_refuses_it_by_its_name(where):
    """robustness --start-speeds 1e6 ran its walks (each fell at once); [sampling] start_speeds too."""
    if where == "grid":
        from biped.experiments.robustness import Grid

        with pytest.raises(BipedError, match=r"start_speeds must be at most 5 m/s, got 1e\+06"):
            Grid(start_speeds=(0.5, 1e6))
    else:
        from biped.experiments.sampling import SamplingConfig

        with pytest.raises(BipedError, match=r"sampling.start_speeds must be at most 5 m/s, got 1e\+06"):
            SamplingConfig(start_speeds=(0.3, 1e6))


@pytest.mark.parametrize("name", ["torso_pitch", "swing_thigh", "swing_knee"])
@pytest.mark.parametrize("angle", [1e6, 3.2, 180.0])
def test_an_initial_angle_beyond_half_a_turn_is_refused(name, angle):
    """1e6 rad diverged at the first tick, 180 (degrees meant) fell at once: both were walked without a word."""
    with pytest.raises(BipedError, match=rf"initial.{name} must be within \+-pi rad .*got {re.escape(f'{angle:g}')}; give the angle in radians"):
        InitialCondition(**{name: angle})
    if name != "swing_knee":
        with pytest.raises(BipedError, match=rf"initial.{name} must be within \+-pi rad"):
            InitialCondition(**{name: -angle})


@pytest.mark.parametrize("name", ["torso_pitch", "swing_thigh", "swing_knee"])
def test_initial_angles_up_to_pi_are_kept(name):
    assert getattr(InitialCondition(**{name: 3.14}), name) == 3.14


@pytest.mark.parametrize("support", ["right", "left"])
def test_the_initial_posture_and_velocity_by_hand(support):
    """Support leg straight at its lean with the foot flat, ankle at x = 0; the hip moving at `speed` along
    its circle about the ankle; the torso at its pitch; the swing thigh and knee at theirs, foot parallel
    to the ground (MuJoCo's own kinematics after mj_forward)."""
    import math

    import mujoco
    import numpy as np

    from biped.robot.mjcf import build_model
    from biped.robot.physics import Physics
    from biped.robot.spec import RobotSpec
    from biped.sim.initial import apply_initial_condition

    spec = RobotSpec()
    ic = InitialCondition(support=support, support_lean=0.1, speed=0.7, torso_pitch=0.05, swing_thigh=-0.2, swing_knee=0.5)
    model = build_model(spec)
    data = mujoco.MjData(model)
    physics = Physics(model, data, spec)
    apply_initial_condition(physics, ic, spec)
    mujoco.mj_forward(model, data)
    swing = "left" if support == "right" else "right"
    L, h = spec.thigh_length + spec.shank_length, spec.ankle_height
    ankle, hip = data.site(f"ankle_{support}").xpos, data.body(f"thigh_{support}").xpos
    assert (ankle[0], ankle[2]) == (pytest.approx(0.0, abs=1e-12), pytest.approx(h))
    for point in ("heel", "toe"):  # the sole flat on the floor: each contact sphere touching z = 0
        assert data.site(f"{point}_{support}").xpos[2] == pytest.approx(spec.contact_radius, abs=1e-12)
    assert (hip[0], hip[2]) == (pytest.approx(L * math.sin(0.1)), pytest.approx(h + L * math.cos(0.1)))
    assert physics.torso_pitch() == pytest.approx(0.05)
    assert physics.thigh_angle(swing) == pytest.approx(-0.2) and physics.knee_angle(swing) == pytest.approx(0.5)
    assert physics.foot_pitch(swing) == pytest.approx(0.0, abs=1e-12)
    swing_ankle_z = h + L * math.cos(0.1) - 0.25 * math.cos(-0.2) - 0.25 * math.cos(-0.2 - 0.5)
    assert data.site(f"ankle_{swing}").xpos[2] == pytest.approx(swing_ankle_z)
    # a moment later: the hip has moved at (speed, -speed tan lean), the support ankle not at all
    before_hip, before_ankle = hip.copy(), ankle.copy()
    qpos = data.qpos.copy()
    mujoco.mj_integratePos(model, qpos, data.qvel, 1e-7)
    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    hip_velocity = (data.body(f"thigh_{support}").xpos - before_hip) / 1e-7
    assert (hip_velocity[0], hip_velocity[2]) == (pytest.approx(0.7, rel=1e-5), pytest.approx(-0.7 * math.tan(0.1), rel=1e-4))
    assert np.allclose((data.site(f"ankle_{support}").xpos - before_ankle) / 1e-7, 0.0, atol=1e-5)


def test_a_swing_foot_below_5_mm_is_refused_with_its_height_and_the_angles_ends_are_kept():
    import math

    import mujoco

    from biped.robot.mjcf import build_model
    from biped.robot.physics import Physics
    from biped.robot.spec import RobotSpec
    from biped.sim.initial import apply_initial_condition

    spec = RobotSpec()
    model = build_model(spec)
    physics = Physics(model, mujoco.MjData(model), spec)
    # a straight swing leg 0.05 rad forward: 0.5 cos 0.1 - 0.25 cos 0.05 - 0.25 cos 0.05 = -1.9 mm
    straight = InitialCondition(support_lean=0.1, swing_thigh=0.05, swing_knee=0.0)
    with pytest.raises(BipedError, match=r"^the initial swing foot is -1\.9 mm above the ground; bend initial.swing_knee"):
        apply_initial_condition(physics, straight, spec)
    assert InitialCondition(swing_knee=0.0).swing_knee == 0.0  # the kneecap itself
    assert InitialCondition(torso_pitch=math.pi).torso_pitch == math.pi  # half a turn itself
    assert InitialCondition(support_lean=-0.4999).support_lean == -0.4999
    with pytest.raises(BipedError, match=r"initial.support_lean must be within \+-0.5 rad, got 0.5"):
        InitialCondition(support_lean=0.5)
    with pytest.raises(BipedError, match="initial.swing_knee must be >= 0"):
        InitialCondition(swing_knee=-0.01)


@pytest.mark.parametrize("support", ["right", "left"])
def test_with_the_bisecting_hip_the_initial_torso_is_on_the_thighs_bisector_and_stays_there(support):
    """hip_mechanism = "bisecting": the torso starts at pitch = (lean - swing_thigh) / 2 turning at lean_rate / 2
    (not at initial.torso_pitch), so hip_left + hip_right and its rate are 0; the rest of the posture as without."""
    import dataclasses
    import math

    import mujoco
    import numpy as np

    from biped.robot.mjcf import build_model
    from biped.robot.physics import Physics
    from biped.robot.spec import RobotSpec
    from biped.sim.initial import apply_initial_condition

    ic = InitialCondition(support=support, support_lean=0.1, speed=0.7, torso_pitch=0.4, swing_thigh=-0.2, swing_knee=0.5)
    states = {}
    for mechanism in ("none", "bisecting"):
        spec = dataclasses.replace(RobotSpec(), hip_mechanism=mechanism)
        model = build_model(spec)
        data = mujoco.MjData(model)
        physics = Physics(model, data, spec)
        apply_initial_condition(physics, ic, spec)
        mujoco.mj_forward(model, data)
        states[mechanism] = (physics, data.qpos.copy(), data.qvel.copy(), data.site(f"ankle_{support}").xpos.copy())
    physics, qpos, qvel, ankle = states["bisecting"]
    hips = [physics.leg_indices(side)[0] for side in ("right", "left")]
    lean_rate = 0.7 / (0.5 * math.cos(0.1))
    assert physics.torso_pitch() == pytest.approx((0.1 + 0.2) / 2) and qvel[2] == pytest.approx(lean_rate / 2)
    assert qpos[hips].sum() == pytest.approx(0.0, abs=1e-15) and qvel[hips].sum() == pytest.approx(0.0, abs=1e-15)
    swing = "left" if support == "right" else "right"
    assert physics.thigh_angle(swing) == pytest.approx(-0.2) and physics.leg(swing).thigh_rate == pytest.approx(0.0, abs=1e-12)
    assert physics.leg(support).thigh_rate == pytest.approx(-lean_rate) and physics.foot_pitch(swing) == pytest.approx(0.0, abs=1e-12)
    none = states["none"]
    assert none[0].torso_pitch() == pytest.approx(0.4) and none[2][2] == 0.0  # without it, the pitch asked for, still
    np.testing.assert_allclose(ankle, none[3], atol=1e-12)  # the support ankle where it was
    np.testing.assert_array_equal(qvel[:2], none[2][:2])  # the hip moving as it was


def test_an_array_for_the_support_side_is_one_line():
    # "truth value of an array ... is ambiguous" (hostile api3, s14)
    import numpy as np

    with pytest.raises(BipedError, match="initial.support must be a text such as 'right'"):
        InitialCondition(support=np.zeros((2, 3)))
