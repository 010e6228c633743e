import math

import mujoco
import numpy as np
import pytest

from biped.robot.mjcf import build_model
from biped.robot.physics import Physics
from biped.robot.spec import RobotSpec

QPOS = [0.1, 0.6, 0.2, 0.3, 0.5, 0.1, -0.2, 0.3, -0.1]  # an arbitrary posture


@pytest.fixture
def physics():
    spec = RobotSpec()
    m = build_model(spec)
    d = mujoco.MjData(m)
    d.qpos[:] = QPOS
    d.qvel[:] = np.linspace(-1, 1, m.nv)
    mujoco.mj_forward(m, d)
    return Physics(m, d, spec)


def _angle_from_down(v):
    """Forward angle of a vector pointing down from the vertical."""
    return math.atan2(v[0], -v[2])


@pytest.mark.parametrize("side", ["right", "left"])
def test_geometry_matches_mujoco_kinematics(physics, side):
    d = physics.data
    leg = physics.leg(side)
    ankle = d.site(f"ankle_{side}").xpos
    hip = d.body(f"thigh_{side}").xpos
    knee = d.body(f"shank_{side}").xpos
    heel, toe = d.site(f"heel_{side}").xpos, d.site(f"toe_{side}").xpos
    assert (leg.ankle_x, leg.ankle_z) == pytest.approx((ankle[0], ankle[2]))
    assert leg.thigh == pytest.approx(_angle_from_down(knee - hip))
    assert leg.leg == pytest.approx(math.atan2(hip[0] - ankle[0], hip[2] - ankle[2]))
    assert leg.foot == pytest.approx(math.atan2(-(toe[2] - heel[2]), toe[0] - heel[0]))


def test_torso_pitch_and_com(physics):
    d = physics.data
    assert physics.torso_pitch() == pytest.approx(QPOS[2])
    com = d.site("torso_com").xpos
    assert physics.torso_com() == pytest.approx((com[0], com[2]))


@pytest.mark.parametrize("side", ["right", "left"])
def test_rates_are_time_derivatives(physics, side):
    m, d = physics.model, physics.data
    before = physics.leg(side)
    h = 1e-6
    qpos = d.qpos.copy()
    mujoco.mj_integratePos(m, d.qpos, d.qvel, h)
    after = physics.leg(side)
    d.qpos[:] = qpos
    for name in ("thigh", "leg", "foot"):
        numeric = (getattr(after, name) - getattr(before, name)) / h
        assert getattr(before, name + "_rate") == pytest.approx(numeric, rel=1e-4, abs=1e-6), name


def test_slope_measures_angles_from_true_vertical(physics):
    flat = physics.measure()
    tilted = Physics(physics.model, physics.data, physics.spec, slope=0.1).measure()
    assert tilted.torso_pitch == pytest.approx(flat.torso_pitch - 0.1)
    assert tilted.right.thigh == pytest.approx(flat.right.thigh + 0.1)
    assert tilted.right.leg == pytest.approx(flat.right.leg - 0.1)
    assert tilted.right.foot == pytest.approx(flat.right.foot)  # against the ground, not gravity


def test_torque_signs_are_anatomical():
    spec = RobotSpec()
    m = build_model(spec)
    m.opt.gravity[:] = 0
    d = mujoco.MjData(m)
    p = Physics(m, d, spec)
    d.qpos[1] = 2.0
    p.set_torques(1.0, 1.0, 0.0, 0.0)  # right hip flexion, right ankle plantarflexion
    mujoco.mj_step(m, d, 50)
    right = p.leg("right")
    assert right.thigh > 0.001  # the thigh swings forward
    assert right.foot > 0.001  # the toe goes down
    assert right.hip > 0 and right.ankle > 0


@pytest.mark.parametrize("motor, joint", [(0, "hip_right"), (1, "ankle_right"), (2, "hip_left"), (3, "ankle_left")])
def test_each_motor_torque_is_exactly_its_joints_generalised_force(motor, joint):
    """set_torques(hip_r, ankle_r, hip_l, ankle_l) puts tau on that joint alone, gear +1, unclipped within its limit."""
    spec = RobotSpec()
    m = build_model(spec)
    d = mujoco.MjData(m)
    p = Physics(m, d, spec)
    torques = [0.0, 0.0, 0.0, 0.0]
    torques[motor] = -1.25  # N m; negative too, so a sign flip or an abs() shows
    p.set_torques(*torques)
    mujoco.mj_forward(m, d)
    expected = np.zeros(m.nv)
    expected[m.jnt_dofadr[m.joint(joint).id]] = -1.25
    np.testing.assert_array_equal(d.qfrc_actuator, expected)


def test_under_the_elliptic_cone_friction_far_above_need_leaves_a_walk_alone_and_the_pyramid_softens_the_contact():
    """MuJoCo's pyramidal cone mixes the normal and friction directions (issue 1649): robust, 2 s on ground of
    friction 20, falls within its first step under it; under the elliptic cone it walks within 1 % of friction 0.8
    (measured: 1.164 and 1.154 m; pyramid at 0.8 1.155 m, at 20 a fall at 0.03 s)."""
    import dataclasses

    from biped import load_gains, simulate
    from biped.sim.config import SimConfig

    gains = load_gains("robust")
    sim = SimConfig.for_gains(gains)

    def distance(friction, cone):
        spec = dataclasses.replace(sim.robot, friction=friction, friction_cone=cone)
        s = simulate(gains, duration=2.0, spec=spec, controller=sim.controller, initial=sim.initial).summary
        return None if s["fell"] else s["distance_m"]

    assert distance(20.0, "pyramidal") is None
    low, high = distance(0.8, "elliptic"), distance(20.0, "elliptic")
    assert low > 1.0 and high == pytest.approx(low, rel=0.01)


# rad, the most |hip_left + hip_right| may reach with the bisecting hip: measured 2.4e-4 on walker's two steps
# and fall below (robust 7.0e-5, p0 2.1e-4, their first 0.5-0.6 s; 3.3e-4 over the 12 s walk, 17 steps at
# 0.65 m/s, of research/bisect/p1_best.json); MuJoCo's default solimp (0.9 0.95) left 7.8e-4 and a 20 ms
# solref 8.8e-3.
BISECTING_TOLERANCE = 5e-4


def test_the_bisecting_hip_keeps_the_torso_on_the_thighs_bisector_through_steps_and_a_fall():
    """walker with [robot] hip_mechanism = "bisecting" takes 2 steps and falls at 0.59 s (its torso law has no
    torso left to set); through the touchdowns, the knees' stops and the fall, hip_left = -hip_right, so the
    torso pitch is minus the mean of the two thighs' angles from the vertical (forward positive, as
    Physics.angles gives them: the torso points up along the bisector the thighs point down along)."""
    import dataclasses

    from biped import load_gains, simulate
    from biped.sim.config import SimConfig

    gains = load_gains("walker")
    sim = SimConfig.for_gains(gains)
    spec = dataclasses.replace(sim.robot, hip_mechanism="bisecting")
    traj = simulate(gains, duration=2.0, spec=spec, controller=sim.controller, initial=sim.initial, record="full")
    assert traj.summary["steps"] >= 2 and traj.summary["fell"]
    model = build_model(spec)
    physics = Physics(model, mujoco.MjData(model), spec)
    hips = traj.qpos[:, [physics.leg_indices("right")[0], physics.leg_indices("left")[0]]]
    assert np.abs(hips.sum(axis=1)).max() < BISECTING_TOLERANCE
    pitch, thighs = physics.angles(traj.qpos)
    assert np.abs(pitch + thighs.mean(axis=1)).max() < BISECTING_TOLERANCE / 2
    assert np.ptp(pitch) > 0.1  # the torso did move: with the legs


def test_a_foots_force_is_its_heel_and_toe_forces_together():
    from biped.robot.physics import LegState

    leg = LegState(**{**dict.fromkeys(LegState._fields, 0.0), "heel_force": 3.0, "toe_force": 2.5})
    assert leg.force == 5.5


def test_the_record_columns_are_the_motor_joints_and_the_knees():
    m = build_model()
    p = Physics(m, mujoco.MjData(m), RobotSpec())
    adr = lambda name: int(m.jnt_qposadr[m.joint(name).id])  # noqa: E731
    assert p.motor_qpos == [adr("hip_right"), adr("ankle_right"), adr("hip_left"), adr("ankle_left")]
    assert p.knee_qpos == [adr("knee_right"), adr("knee_left")]


def test_a_model_with_a_joint_of_more_than_one_dof_is_refused():
    """measure() reads qpos and qvel at the same addresses: a ball joint (4 qpos, 3 qvel) breaks that."""
    xml = """<mujoco><worldbody><body name="torso">
      <joint name="rootx" type="slide" axis="1 0 0"/><joint name="rootz" type="slide" axis="0 0 1"/>
      <joint name="rooty" type="hinge" axis="0 1 0"/><geom size="0.1" mass="1"/>
      <body name="arm"><joint name="shoulder" type="ball"/><geom size="0.05" mass="1"/></body>
    </body></worldbody></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    with pytest.raises(RuntimeError, match="the robot model must have only 1-dof joints, the root's first"):
        Physics(m, mujoco.MjData(m), RobotSpec())


def _tilted(slope=0.1):
    m = build_model()
    d = mujoco.MjData(m)
    p = Physics(m, d, RobotSpec(), slope=slope)
    d.qpos[:] = 0.3  # every joint off zero, so a joint set_state leaves out shows
    p.set_state((0.1, 0.9, 0.2), (0.5, 0.0, 0.3), {("hip", "right"): (0.4, 1.0), ("knee", "left"): (0.2, -1.0),
                                                    ("ankle", "left"): (-0.1, 0.5)})  # fmt: skip
    mujoco.mj_forward(m, d)
    return m, d, p


def test_set_state_puts_every_joint_it_is_not_given_at_zero():
    m, d, p = _tilted()
    adr = lambda name: int(m.jnt_qposadr[m.joint(name).id])  # noqa: E731
    assert d.qpos[adr("hip_right")] == 0.4 and d.qvel[adr("knee_left")] == -1.0
    for name in ("knee_right", "ankle_right", "hip_left"):
        assert d.qpos[adr(name)] == 0.0 and d.qvel[adr(name)] == 0.0


def test_the_recorded_angles_are_the_measured_ones_on_a_slope():
    """angles() of a qpos record gives measure()'s torso pitch and thighs, both relative to the ground's normal."""
    m, d, p = _tilted(slope=0.1)
    pitch, thighs = p.angles(d.qpos[None, :].copy())
    meas = p.measure()
    assert pitch[0] == pytest.approx(meas.torso_pitch, abs=1e-12)
    assert thighs[0] == pytest.approx([meas.right.thigh, meas.left.thigh], abs=1e-12)


def test_the_named_accessors_read_the_measurement():
    m, d, p = _tilted()
    meas = p.measure()
    for side in ("right", "left"):
        leg = meas.leg_state(side)
        got = (p.hip_angle(side), p.knee_angle(side), p.ankle_angle(side), p.thigh_angle(side), p.leg_angle(side),
               p.foot_pitch(side), p.foot_force(side), p.ankle_x(side))  # fmt: skip
        assert got == (leg.hip, leg.knee, leg.ankle, leg.thigh, leg.leg, leg.foot, leg.force, leg.ankle_x)
    assert p.torso_pitch() == meas.torso_pitch and p.torso_com() == (meas.com_x, meas.com_z)
