import mujoco
import numpy as np
import pytest

from biped.robot.mjcf import build_model, mjcf
from biped.robot.spec import RobotSpec

TABLE_ONE = {  # body: (mass kg, inertia kg m^2) from the paper's Table I
    "torso": (5.0, 200.305e-3),
    "thigh": (2.45, 34.286e-3),
    "shank": (1.0, 34.286e-3),
    "foot": (0.7, 3.289e-3),
}


@pytest.fixture(scope="module")
def model():
    return build_model()


def test_mjcf_text_loads_in_mujoco():
    m = mujoco.MjModel.from_xml_string(mjcf())
    assert (m.nbody, m.nq, m.nu) == (8, 9, 4)  # world + 7 links; 3 root + 6 joints; 4 motors


@pytest.mark.parametrize("link", sorted(TABLE_ONE))
@pytest.mark.parametrize("side", ["right", "left"])
def test_mass_and_inertia_per_body_match_table_one(model, link, side):
    name = "torso" if link == "torso" else f"{link}_{side}"
    mass, inertia = TABLE_ONE[link]
    body = model.body(name)
    assert body.mass[0] == pytest.approx(mass)
    assert body.inertia[1] == pytest.approx(inertia)  # rotation about y, the walking plane's normal


def test_foot_is_150_mm_from_heel_to_toe(model):
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    r = RobotSpec().contact_radius
    for side in ("right", "left"):
        heel = data.geom(f"heel_{side}").xpos
        toe = data.geom(f"toe_{side}").xpos
        assert (toe[0] + r) - (heel[0] - r) == pytest.approx(0.150)
        assert model.geom(f"heel_{side}").size[0] == pytest.approx(r)


def test_only_heel_and_toe_touch_the_floor(model):
    floor = model.geom("floor").id
    for g in range(model.ngeom):
        collides = (model.geom_contype[g] & model.geom_conaffinity[floor]) or (
            model.geom_contype[floor] & model.geom_conaffinity[g]
        )
        name = model.geom(g).name
        assert bool(collides) == (name.startswith(("heel_", "toe_"))), name


def test_motors_only_on_hips_and_ankles_with_limits(model):
    spec = RobotSpec()
    joints = {model.joint(model.actuator_trnid[a, 0]).name: model.actuator_ctrlrange[a] for a in range(model.nu)}
    assert set(joints) == {"hip_right", "hip_left", "ankle_right", "ankle_left"}
    assert np.allclose(joints["hip_left"], [-spec.hip_torque_limit, spec.hip_torque_limit])
    assert np.allclose(joints["ankle_right"], [-spec.ankle_torque_limit, spec.ankle_torque_limit])


def _hanging(spec=None):
    """The robot floating in the air with gravity off."""
    m = build_model(spec)
    m.opt.gravity[:] = 0
    d = mujoco.MjData(m)
    d.qpos[1] = 2.0
    return m, d


def test_kneecap_stops_reverse_bending():
    m, d = _hanging()
    knee = m.joint("knee_right")
    # Push the shank forward (reverse bending) with 20 N m for half a second.
    d.qfrc_applied[knee.dofadr[0]] = -20.0
    mujoco.mj_step(m, d, 500)
    assert d.qpos[knee.qposadr[0]] > -0.02  # a hard stop, within the contact softness
    d.qfrc_applied[knee.dofadr[0]] = +2.0  # flexion is free
    d.qpos[knee.qposadr[0]] = 0.0
    d.qvel[:] = 0
    mujoco.mj_step(m, d, 200)
    assert d.qpos[knee.qposadr[0]] > 0.1


@pytest.mark.parametrize("joint, stiffness", [("ankle_left", "ankle_stiffness"), ("hip_right", "hip_stiffness")])
def test_springs_exert_the_stated_torque(joint, stiffness):
    spec = RobotSpec()
    m, d = _hanging(spec)
    j = m.joint(joint)
    d.qpos[j.qposadr[0]] = 0.2
    mujoco.mj_forward(m, d)
    assert d.qfrc_spring[j.dofadr[0]] == pytest.approx(-getattr(spec, stiffness) * 0.2)
    assert d.qfrc_damper[j.dofadr[0]] == pytest.approx(0.0)


def test_joint_damping_is_the_spec_value():
    spec = RobotSpec()
    m = build_model(spec)
    assert m.dof_damping[m.joint("knee_left").dofadr[0]] == spec.knee_damping
    assert m.dof_damping[m.joint("hip_left").dofadr[0]] == spec.hip_damping
    assert m.dof_damping[m.joint("ankle_left").dofadr[0]] == spec.ankle_damping


def test_build_model_returns_independent_copies():
    a, b = build_model(), build_model()
    a.opt.gravity[:] = 0
    assert b.opt.gravity[2] == pytest.approx(-9.81)


@pytest.mark.parametrize("call", ["mjcf", "build_model"])
@pytest.mark.parametrize("spec", ["p0", 3, {"foot_mass": 1.0}])
def test_a_robot_that_is_not_a_robot_spec_is_one_line(call, spec):
    """Was an AttributeError ('str' object has no attribute 'contact_radius'), or in build_model a TypeError from check_model."""
    from biped.errors import BipedError
    from biped.robot import mjcf as module

    with pytest.raises(BipedError, match=rf"the robot must be a biped.RobotSpec or None, got {type(spec).__name__} "):
        getattr(module, call)(spec)


@pytest.mark.parametrize("call", ["mjcf", "build_model"])
@pytest.mark.parametrize("ground", ["x", 5, {}, (), ((0.0, 1.0),), ((0.0, 1.0, float("nan")),), ([0.0, 1.0, 0.0],),
                                    ((0.0, 1.0, "0"),)])  # fmt: skip
def test_a_ground_that_is_not_runs_is_one_line(call, ground):
    """Each was a ValueError or TypeError from deep in the model's text, an lru_cache's 'unhashable' or MuJoCo's own
    error (research/hostile/probe.py, s13); a Terrain itself is named too (its runs are Terrain.segments())."""
    from biped.errors import BipedError
    from biped.robot import mjcf as module
    from biped.sim.terrain import Terrain

    fragment = r"the ground must be None \(the z = 0 plane\) or a tuple of runs \(\(x_from, x_to, top\), \.\.\.\) of finite "
    with pytest.raises(BipedError, match=fragment + rf"numbers in m, as Terrain.segments\(\) gives them, got {type(ground).__name__} "):
        getattr(module, call)(None, ground)
    with pytest.raises(BipedError, match=fragment + "numbers in m, as Terrain.segments\\(\\) gives them, got Terrain Terrain\\("):
        getattr(module, call)(None, Terrain())
    getattr(module, call)(None, Terrain(rough_height=0.01, rough_extent=1.0).segments())  # its runs: taken


def test_the_bisecting_hip_mechanism_is_one_joint_equality_hip_left_minus_hip_right():
    """MuJoCo's joint equality: joint1 = polycoef[0] + polycoef[1] joint2 + ..., here hip_left = -hip_right,
    as stiff as the kneecap (solref 5 ms, critically damped) with an impedance of 0.99."""
    assert build_model().neq == 0
    m = build_model(RobotSpec(hip_mechanism="bisecting"))
    assert m.neq == 1 and m.eq_type[0] == mujoco.mjtEq.mjEQ_JOINT and m.eq(0).name == "bisecting_hip"
    assert (m.joint(m.eq_obj1id[0]).name, m.joint(m.eq_obj2id[0]).name) == ("hip_left", "hip_right")
    np.testing.assert_array_equal(m.eq_data[0, :5], [0, -1, 0, 0, 0])
    np.testing.assert_array_equal(m.eq_solref[0], [0.005, 1])
    np.testing.assert_array_equal(m.eq_solimp[0, :3], [0.99, 0.99, 0.001])
