"""biped.robot.mjcf: what the model draws, where the ground boxes lie, what MuJoCo objects to (mutation sample s13)."""

import re

import mujoco
import numpy as np
import pytest

from biped.robot.mjcf import build_model
from biped.robot.spec import RobotSpec


def test_ground_boxes_span_their_runs_from_a_fixed_bottom_in_alternating_shades():
    runs = ((-1.0, 0.5, 0.0), (0.5, 1.25, 0.03), (1.25, 3.0, -0.02))
    m = build_model(ground=runs)
    colours = []
    for k, (x0, x1, top) in enumerate(runs):
        g = m.geom(f"floor_{k}")
        (cx, _, cz), (hx, hy, hz) = g.pos, g.size
        assert (cx - hx, cx + hx) == pytest.approx((x0, x1), abs=1e-12)  # the run's extent
        assert (cz + hz, cz - hz) == pytest.approx((top, -0.5), abs=1e-12)  # its top, the fixed bottom
        assert hy == 0.5
        colours.append(tuple(np.round(g.rgba, 6)))
    assert colours[0] == colours[2] == (0.85, 0.85, 0.8, 1.0) != colours[1]  # the plane's shade first


def test_a_ground_at_or_below_the_boxes_bottom_is_refused():
    from biped.errors import BipedError

    with pytest.raises(BipedError, match=r"the ground must stay above -0.5 m \(the ground boxes' bottom\)"):
        build_model(ground=((0.0, 1.0, 0.0), (1.0, 2.0, -0.5)))
    assert build_model(ground=((0.0, 1.0, -0.49),)).geom("floor_0").size[2] == pytest.approx(0.005)


def test_the_legs_are_drawn_either_side_of_the_torso_alike():
    m = build_model()
    right, left = m.body("thigh_right").pos[1], m.body("thigh_left").pos[1]
    assert right == -left == -0.06  # display only: the joints' axes are along y


def test_the_drawn_foot_is_the_sole_heel_to_toe_and_as_wide_as_the_foot():
    s = RobotSpec()
    m = build_model(s)
    for side in ("right", "left"):
        body = m.body(f"foot_{side}").id
        (box,) = [g for g in range(m.ngeom) if m.geom_bodyid[g] == body and m.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX]
        (cx, _, _), (hx, hy, _) = m.geom_pos[box], m.geom_size[box]
        assert (cx - hx, cx + hx) == pytest.approx((-s.heel_offset, s.toe_offset), abs=1e-12)
        assert 2 * hx == pytest.approx(s.foot_length) and 2 * hy == pytest.approx(s.foot_width)
        assert m.geom_contype[box] == 0 and m.geom_conaffinity[box] == 0  # drawn only: the spheres touch the ground


@pytest.mark.parametrize("field, value, problem", [
    ("thigh_inertia", 1e-20, "mass and inertia of moving bodies must be larger than mjMINVAL"),  # a compile error
    ("torso_mass", 1e300, "Inertia matrix is too close to singular, or the effective-metric solve failed to converge, "
                          "at DOF 0"),  # a warning of the first forward pass
])  # fmt: skip
def test_what_mujoco_objects_to_is_its_first_sentence_and_names_the_field(field, value, problem):
    import dataclasses

    from biped.errors import BipedError
    from biped.robot.mjcf import check_model, model_problem

    spec = dataclasses.replace(RobotSpec(), **{field: value})
    assert model_problem(spec) == problem and model_problem(RobotSpec()) is None
    with pytest.raises(BipedError, match=re.escape(f"the robot cannot be simulated (MuJoCo: {problem}); "
                                                   f"RobotSpec.{field} = {value!r} is the cause: give a physically possible value")):
        check_model(spec)
    check_model(RobotSpec())  # a robot MuJoCo takes: nothing raised


def test_a_robot_that_no_one_field_reset_mends_names_every_changed_field():
    import dataclasses

    from biped.errors import BipedError
    from biped.robot.mjcf import check_model

    spec = dataclasses.replace(RobotSpec(), thigh_inertia=1e-20, shank_inertia=1e-20, hip_damping=0.3)
    with pytest.raises(BipedError, match=r"^mine cannot be simulated \(MuJoCo: mass and inertia .*\); no one field is the "
                                         r"cause: change some of RobotSpec.shank_inertia, RobotSpec.thigh_inertia, "
                                         r"RobotSpec.hip_damping$"):  # each field that differs, in field order
        check_model(spec, what="mine")
