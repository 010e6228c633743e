"""The contact diagnostic (biped.sim.contacts): where each foot sphere touches the ground, and per step."""

import dataclasses
import math

import numpy as np
import pytest

from biped.control.gains import load_gain_set
from biped.errors import BipedError
from biped.robot.spec import RobotSpec
from biped.sim.contacts import BOUNCE_GAP, FACE_ANGLE, POINTS, foot_contacts, swing_steps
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
    # no support foot straddles the edge: each stands on one level, heel and toe (while the other foot, behind or
    # ahead of the edge, may stand on the other)
    assert [s["support_dz_m"] for s in steps] == [0.0] * len(steps)
    td, support = ups[0]["touchdown"], 0 if ups[0]["swing"] == "left" else 1
    i = int(np.searchsorted(traj.time, td["time_s"]))
    assert fc.ankle_x[i, support] < 1.0 <= fc.ankle_x[i, support] + td["x_ahead_m"]  # support behind the edge, sphere past it


def test_a_heel_strike_and_its_bounce_are_one_touchdown_at_the_first_contact(walk):
    """The first step's heel strikes the plane (0.348 s, one tick), bounces off for 9 ms and comes down again
    3 ms before the exchange: two contacts, one landing (they are within BOUNCE_GAP), timed at the first.
    With the second contact taken out of the record, the foot is in the air for the last 12 ms before the
    exchange: the strike is still that exchange's touchdown."""
    traj, spec = walk
    fc = foot_contacts(traj, spec)
    first = swing_steps(traj, fc)[0]
    strike, bounce = first["contacts"]
    assert first["swing"] == "left" and first["ended"] == "exchange"
    assert 0.0 < bounce["time_s"] - strike["time_s"] - strike["duration_s"] < BOUNCE_GAP
    assert first["touchdown"] == strike
    b = int(np.flatnonzero(np.diff(traj.support))[0]) + 1  # the exchange's tick
    i = int(np.searchsorted(traj.time, bounce["time_s"] - 1e-9))
    depth = fc.depth.copy()
    depth[i:b + 1, 2:] = 0.0  # the left foot's spheres in the air from the bounce on
    airborne = swing_steps(traj, dataclasses.replace(fc, depth=depth))[0]
    assert airborne["contacts"] == [strike] and airborne["touchdown"] == strike
    assert 0.0 < traj.time[b] - strike["time_s"] <= BOUNCE_GAP


def test_a_scuff_45_ms_before_the_heel_strike_is_no_bounce_of_the_landing(walk):
    """The first step's record with one more tick of contact, the swinging heel grazing the plane 45 ms
    before its strike (more than BOUNCE_GAP, 30 ms): that contact is a scuff, the landing starts at the strike."""
    from biped.control.fsm import LegMode

    traj, spec = walk
    fc = foot_contacts(traj, spec)
    strike = swing_steps(traj, fc)[0]["touchdown"]
    i = int(np.searchsorted(traj.time, strike["time_s"] - 1e-9)) - 15  # 15 ticks of 3 ms
    heel = POINTS.index("heel_left")
    assert traj.leg_mode[i, 1] == LegMode.SWING and not fc.touching[i - 1:i + 2, heel].any()
    depth, angle = fc.depth.copy(), fc.angle.copy()
    depth[i, heel], angle[i, heel] = 1e-4, 0.0
    step = swing_steps(traj, dataclasses.replace(fc, depth=depth, angle=angle))[0]
    scuff = step["contacts"][0]
    assert scuff["time_s"] == pytest.approx(strike["time_s"] - 0.045, abs=1e-9) and scuff["swing_mode"] == "SWING"
    assert step["touchdown"] == strike and BOUNCE_GAP < strike["time_s"] - scuff["time_s"]


def test_a_heel_landing_on_a_top_with_its_toe_against_a_riser_is_a_toe_contact_on_the_face(walk):
    """The first heel strike's tick replayed with a riser half a radius ahead of the toe sphere's centre and
    above it: the heel touches the floor's top (angle 0) and the toe the riser's face (-pi/2) at once; the
    contact is named after the sphere whose normal leans most, the toe, on a face."""
    traj, spec = walk
    r = spec.contact_radius
    fc = foot_contacts(traj, spec)
    strike = swing_steps(traj, fc)[0]["touchdown"]
    i = int(np.searchsorted(traj.time, strike["time_s"] - 1e-9))
    heel, toe = POINTS.index("heel_left"), POINTS.index("toe_left")
    riser = Terrain.step(fc.x[i, toe] + 0.5 * r, fc.z[i, toe] + r + 0.001)
    one = dataclasses.replace(traj, **{k: getattr(traj, k)[i:i + 1] for k in ("time", "qpos", "support", "leg_mode")},
                              info={**traj.info, "terrain": riser.to_dict()})  # fmt: skip
    replayed = foot_contacts(one, spec)
    assert replayed.angle[0, heel] == 0.0 and replayed.angle[0, toe] == pytest.approx(-math.pi / 2, abs=1e-9)
    (step,) = swing_steps(one, replayed)
    td = step["touchdown"]
    assert (td["point"], td["on"], td["ground_dz_m"]) == ("toe", "face", 0.0)
    assert td["x_ahead_m"] == pytest.approx(fc.x[i, toe] - fc.ankle_x[i, 0], abs=1e-12)


def test_on_rough_ground_every_sphere_touches_its_own_piece_and_the_support_foot_straddles_edges():
    """A 3 s walk on 5 mm rough ground (1.75 m, so the replay builds only the first 10 m of it): every sphere
    resting on a top sits on the rough piece under its centre (its penetration is its bottom below that
    piece's height), and a step's support_dz is the height under its support toe less that under its heel
    at the step's start, which is not 0 once the feet land across the pieces' edges."""
    spec = RobotSpec(**load_gain_set(GAINS).settings["robot"])
    rough = Terrain.rough(0.005, seed=2)
    traj = simulate(GAINS, duration=3.0, terrain=rough)
    assert not traj.summary["fell"] and np.max(traj.qpos[:, 0]) < 2.0
    fc = foot_contacts(traj, spec)
    r = spec.contact_radius
    top = fc.touching & (np.abs(fc.angle) < 1e-9)
    ground = rough.height(fc.x)
    assert (top & (np.abs(ground) > 1e-3)).sum() > 500  # most of them on pieces well off the plane
    np.testing.assert_allclose((fc.z - r - ground)[top], -fc.depth[top], atol=1e-12)
    steps = swing_steps(traj, fc)
    dz = []
    for s in steps:
        a = int(np.searchsorted(traj.time, s["start_s"] - 1e-9))
        sup = 0 if s["swing"] == "left" else 1
        by_hand = rough.height(fc.x[a, 2 * sup + 1]) - rough.height(fc.x[a, 2 * sup])
        assert s["support_dz_m"] == pytest.approx(by_hand, abs=1e-15)
        dz.append(by_hand)
    assert dz[0] == 0.0 and min(np.abs(dz[1:])) > 1e-4  # the start foot on the flat, then across an edge each step


def test_steps_are_numbered_from_1_and_each_contact_has_the_legs_modes_of_its_first_tick(walk):
    """Each contact's swing_mode and support_mode are the legs' modes at its first tick (the tick before, for a
    touchdown at the exchange's own tick, as the third step's): the second step's
    first contacts are its trailing toe's push-off, the touchdowns come in SWING over a support leg in
    BALANCE or RELEASED."""
    from biped.control.fsm import LegMode

    traj, spec = walk
    steps = swing_steps(traj, spec=spec)
    assert [s["step"] for s in steps] == list(range(1, len(steps) + 1))
    for s in steps:
        a = int(np.searchsorted(traj.time, s["start_s"] - 1e-9))
        sup = 0 if s["swing"] == "left" else 1
        b = a + round(s["duration_s"] / traj.info["control_period_s"])  # the next step's first tick
        for c in s["contacts"]:
            i = int(np.searchsorted(traj.time, c["time_s"] - 1e-9))
            assert a <= i <= b
            i = min(i, b - 1)  # a heel strike at the exchange's own tick: the modes are already the next step's
            assert c["swing_mode"] == LegMode(int(traj.leg_mode[i, 1 - sup])).name
            assert c["support_mode"] == LegMode(int(traj.leg_mode[i, sup])).name
    push = steps[1]["contacts"][0]
    assert (push["point"], push["swing_mode"], push["time_s"]) == ("toe", "PUSH_OFF", steps[1]["start_s"])
    assert {s["touchdown"]["swing_mode"] for s in steps[:-1]} == {"SWING"}
    assert {s["touchdown"]["support_mode"] for s in steps[:-1]} <= {"BALANCE", "RELEASED"}


def test_a_touchdown_at_the_exchange_tick_has_the_modes_of_the_tick_before_and_a_push_off_is_no_bounce(walk):
    """Two records made from the first step by hand.  (1) The left foot in the air until the exchange's own tick
    and the support leg RELEASED at the tick before: the touchdown starts at the exchange, where the record's
    modes are already the next step's, so it reads the tick before's (SWING over RELEASED).  (2) The left leg
    still in PUSH_OFF at the heel strike's tick and in SWING from the tick after: that contact is a push-off,
    not a bounce of the landing 9 ms later, which is the touchdown alone."""
    from biped.control.fsm import LegMode

    traj, spec = walk
    fc = foot_contacts(traj, spec)
    strike, bounce = swing_steps(traj, fc)[0]["contacts"]
    b = int(np.flatnonzero(np.diff(traj.support))[0]) + 1
    depth, modes = fc.depth.copy(), traj.leg_mode.copy()
    depth[:b, 2:] = 0.0
    modes[b - 1, 0] = LegMode.RELEASED
    assert LegMode(int(modes[b - 2, 0])) == LegMode.BALANCE
    late = swing_steps(dataclasses.replace(traj, leg_mode=modes), dataclasses.replace(fc, depth=depth))[0]
    assert [c["time_s"] for c in late["contacts"]] == [traj.time[b]] and late["touchdown"] == late["contacts"][0]
    assert (late["touchdown"]["swing_mode"], late["touchdown"]["support_mode"]) == ("SWING", "RELEASED")

    i = int(np.searchsorted(traj.time, strike["time_s"] - 1e-9))
    modes = traj.leg_mode.copy()
    modes[:i + 1, 1] = LegMode.PUSH_OFF
    pushed = swing_steps(dataclasses.replace(traj, leg_mode=modes), fc)[0]
    assert [c["swing_mode"] for c in pushed["contacts"]] == ["PUSH_OFF", "SWING"]
    assert pushed["touchdown"] == pushed["contacts"][1] and pushed["touchdown"]["time_s"] == bounce["time_s"]


def test_on_rough_ground_from_3_m_on_the_replay_builds_the_ground_the_walk_reached():
    """A 6 s walk over 3 m of flat floor, then 5 mm rough ground: its spheres past 3 m rest on their own rough
    pieces too (the replay builds the rough ground as far as the walk got, plus 2 m, a whole 10 m of it)."""
    spec = RobotSpec(**load_gain_set(GAINS).settings["robot"])
    rough = Terrain.rough(0.005, seed=2, rough_start=3.0)
    traj = simulate(GAINS, duration=6.0, terrain=rough)
    assert not traj.summary["fell"] and np.max(traj.qpos[:, 0]) > 3.5
    fc = foot_contacts(traj, spec)
    top = fc.touching & (np.abs(fc.angle) < 1e-9) & (fc.x > 3.1)
    ground = rough.height(fc.x)
    assert (top & (np.abs(ground) > 1e-3)).sum() > 100
    np.testing.assert_allclose((fc.z - spec.contact_radius - ground)[top], -fc.depth[top], atol=1e-12)


def test_a_fitness_only_trajectory_is_refused():
    traj = simulate(GAINS, duration=0.1, record="fitness")
    with pytest.raises(BipedError, match="full trajectory"):
        foot_contacts(traj)
    with pytest.raises(BipedError, match="full trajectory"):
        swing_steps(traj)
