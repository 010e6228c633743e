"""The contact diagnostic (biped.sim.contacts): where each foot sphere touches the ground, and per step."""

import math

import numpy as np
import pytest

from biped.control.gains import load_gain_set
from biped.errors import BipedError
from biped.robot.spec import RobotSpec
from biped.sim.contacts import FACE_ANGLE, POINTS, foot_contacts, swing_steps
from biped.sim.simulate import simulate
from biped.sim.terrain import Terrain

GAINS = "robust-floor-start"


@pytest.fixture(scope="module")
def walk():
    spec = RobotSpec(**load_gain_set(GAINS).settings["robot"])
    return simulate(GAINS, duration=3.0), spec


def test_on_the_plane_the_spheres_touch_tops_and_their_clearance_is_their_height_less_the_radius(walk):
    traj, spec = walk
    fc = foot_contacts(traj, spec)
    r = spec.contact_radius
    assert POINTS == ("heel_right", "toe_right", "heel_left", "toe_left")
    assert np.allclose(fc.clearance, fc.z - r, atol=1e-15)
    touching = fc.touching
    assert touching.any() and (~touching).any()
    assert np.all(fc.angle[touching] == 0.0) and not fc.on_face.any()  # a plane has no face
    assert np.all(np.isnan(fc.angle[~touching])) and np.all(fc.geom[~touching] == -1)
    # a sphere touches where its bottom is below the ground, by that much (MuJoCo's penetration)
    assert np.allclose(fc.depth[touching], -(fc.z[touching] - r), atol=1e-12)
    # each ankle 0.05 m ahead of its heel sphere's centre less the radius, on a flat foot
    flat = touching[:, 0] & touching[:, 1]
    assert np.allclose(fc.ankle_x[flat, 0] - fc.x[flat, 0], spec.heel_offset - r, atol=1e-3)


def test_a_toe_against_a_riser_is_a_face_contact_of_half_a_radius(walk):
    """The walk replayed on ground with a step whose edge lies half a radius ahead of an airborne
    toe's centre and whose top is above the sphere: MuJoCo's normal points back (-x), the
    penetration is 0.5 r, and the clearance is the sphere's bottom below the step's top."""
    traj, spec = walk
    r = spec.contact_radius
    flat = foot_contacts(traj, spec)
    k = POINTS.index("toe_left")
    i = int(np.flatnonzero((flat.clearance[:, k] > 0.02) & (flat.x[:, k] > 0.3))[0])
    x, z = flat.x[i, k], flat.z[i, k]
    dz = z + r + 0.001
    one = traj.__class__(**{**traj.__dict__, "time": traj.time[i:i + 1], "qpos": traj.qpos[i:i + 1]})
    fc = foot_contacts(one, spec, terrain=Terrain.step(x + 0.5 * r, dz))
    assert fc.touching[0, k] and fc.on_face[0, k]
    assert fc.angle[0, k] == pytest.approx(-math.pi / 2, abs=1e-9) and abs(fc.angle[0, k]) > FACE_ANGLE
    assert fc.depth[0, k] == pytest.approx(0.5 * r, abs=1e-9)
    assert fc.clearance[0, k] == pytest.approx(z - r - dz, abs=1e-12)
    assert not fc.touching[0, POINTS.index("heel_left")]  # 0.13 m behind, in the air


def test_swing_steps_on_the_plane_land_on_the_heel_with_the_step_lengths_of_the_walk(walk):
    traj, spec = walk
    steps = swing_steps(traj, spec=spec)
    assert len(steps) == traj.summary["steps"] + 1 and steps[-1]["ended"] == "end"
    exchanges = np.flatnonzero(np.diff(traj.support)) + 1
    jumps = traj.support_ankle_x[exchanges] - traj.support_ankle_x[exchanges - 1]
    for step, jump in zip(steps[:-1], jumps):
        assert step["ended"] == "exchange" and step["support_dz_m"] == 0.0
        td = step["touchdown"]
        assert (td["point"], td["on"], td["ground_dz_m"]) == ("heel", "top", 0.0)
        assert step["step_length_m"] == pytest.approx(jump, abs=1e-4)
        assert not [c for c in step["contacts"] if c["on"] == "face"]
    assert [s["swing"] for s in steps] == ["left", "right", "left", "right", "left"]


def test_each_steps_timings_speed_slide_and_swing_clearance_on_the_plane(walk):
    """Support Ready and Release come inside the step at the support leg's first BALANCE and RELEASED
    ticks; the speed is the hip's advance over the step's span (0.44-0.68 m/s here); a support sphere
    slides a little on the plane (0.3-1.9 mm, not 0) and the swinging foot clears the plane before its
    touchdown (0.1-11 mm)."""
    from biped.control.fsm import LegMode

    traj, spec = walk
    steps = swing_steps(traj, spec=spec)
    slides = []
    for s in steps:
        a = int(np.searchsorted(traj.time, s["start_s"]))
        b = a + round(s["duration_s"] / traj.info["control_period_s"])
        sup = 1 if s["swing"] == "right" else 0
        for key, mode in (("ready_s", LegMode.BALANCE), ("release_s", LegMode.RELEASED)):
            first = np.flatnonzero(traj.leg_mode[a:b, sup] == mode)
            assert s[key] == (None if not first.size else pytest.approx(traj.time[a + first[0]] - traj.time[a])), key
            assert s[key] is None or 0.0 <= s[key] < s["duration_s"], key
        advance = traj.qpos[b - 1, 0] - traj.qpos[a, 0]
        assert s["speed_mps"] * (traj.time[b - 1] - traj.time[a]) == pytest.approx(advance, rel=1e-12)
        assert 0.3 < s["speed_mps"] < 1.0
        assert 0.0 < s["swing_clearance_m"] < 0.05
        slides.append(s["support_slide_m"])
    assert 0.0 < max(slides) < 0.005 and min(slides) >= 0.0
    assert [s["ready_s"] is not None for s in steps] == [True] * len(steps) and steps[-1]["release_s"] is not None


def test_a_one_tick_record_is_one_step_of_one_control_period(walk):
    traj, spec = walk
    i = 10
    one = traj.__class__(**{**traj.__dict__, **{k: getattr(traj, k)[i:i + 1] for k in ("time", "qpos", "support", "leg_mode")}})
    (step,) = swing_steps(one, spec=spec)
    assert step["ended"] == "end" and step["duration_s"] == traj.info["control_period_s"] and step["step_length_m"] is None


def test_the_clearance_over_a_bump_narrower_than_the_sphere_is_to_its_top():
    """A bump 4 mm long, 1 cm then 1.5 cm high, under a 5 mm sphere centred on it: both ends of the sphere's
    span are on the floor, the bump's highest piece between them counts."""
    from biped.sim.contacts import _ground_clearance

    bump = Terrain(floor_steps=((1.0, 0.01), (1.002, 0.005), (1.004, -0.015)))
    clearance = _ground_clearance(bump, np.array([1.002, 1.2]), np.array([0.1, 0.1]), 0.005)
    np.testing.assert_allclose(clearance, [0.1 - 0.005 - 0.015, 0.1 - 0.005], atol=1e-15)


def test_a_step_up_is_the_touchdown_onto_it():
    """A 1.5 cm step up at x = 1 m: the step that lands on it lands 0.015 m above its support foot."""
    spec = RobotSpec(**load_gain_set(GAINS).settings["robot"])
    traj = simulate(GAINS, duration=4.0, terrain=Terrain.step(1.0, 0.015))
    fc = foot_contacts(traj, spec)
    steps = swing_steps(traj, fc)
    ups = [s for s in steps if s["touchdown"] and s["touchdown"]["ground_dz_m"] != 0.0]
    assert len(ups) == 1 and ups[0]["touchdown"]["ground_dz_m"] == pytest.approx(0.015, abs=1e-12)
    td, support = ups[0]["touchdown"], 0 if ups[0]["swing"] == "left" else 1
    i = int(np.searchsorted(traj.time, td["time_s"]))
    assert fc.ankle_x[i, support] < 1.0 <= fc.ankle_x[i, support] + td["x_ahead_m"]  # support behind the edge, sphere past it


def test_a_fitness_only_trajectory_is_refused():
    traj = simulate(GAINS, duration=0.1, record="fitness")
    with pytest.raises(BipedError, match="full trajectory"):
        foot_contacts(traj)
    with pytest.raises(BipedError, match="full trajectory"):
        swing_steps(traj)
