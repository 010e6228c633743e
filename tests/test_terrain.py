"""Terrain: the ground's height, its boxes in the model, and what the robot meets on it."""

import dataclasses
import math
import pickle
import re

import mujoco
import numpy as np
import pytest

from biped import simulate
from biped.control.config import ControllerConfig
from biped.errors import BipedError
from biped.robot.spec import RobotSpec
from biped.sim.initial import InitialCondition
from biped.sim.runtime import EpisodeRuntime, world_model
from biped.sim.terrain import FLAT_START, Terrain, check_terrain, flight_allowance


def _boxes(model):
    ids = [g for g in range(model.ngeom) if model.geom(g).name.startswith("floor_")]
    return model.geom_pos[ids], model.geom_size[ids], ids


# --- the height, by hand ---------------------------------------------------------------------
def test_floor_steps_add_up_from_their_edge_on():
    t = Terrain(floor_steps=((1.0, 0.02), (0.5, -0.03)))  # given out of order: sorted
    assert t.floor_steps == ((0.5, -0.03), (1.0, 0.02))
    x = [0.0, 0.4999, 0.5, 0.9, 1.0, 5.0]
    np.testing.assert_allclose(t.height(x), [0.0, 0.0, -0.03, -0.03, -0.01, -0.01], atol=1e-15)
    assert t.height(0.75) == -0.03 and isinstance(t.height(0.75), float)
    assert t.height(np.zeros((2, 3))).shape == (2, 3)


def test_rough_pieces_are_uniform_in_plus_minus_h_and_seeded():
    t = Terrain.rough(0.01, seed=3, rough_start=0.2, rough_length=0.1, rough_extent=2.0)
    pieces = np.random.default_rng(3).uniform(-0.01, 0.01, 20)
    assert t.pieces == 20
    np.testing.assert_array_equal(t.rough_heights(), pieces)
    assert t.height(0.19) == 0.0 and t.height(0.25) == pieces[0] and t.height(0.35) == pieces[1]
    assert t.height(2.15) == pieces[19] and t.height(2.2) == 0.0  # flat again past the extent
    assert Terrain.rough(0.01, seed=4).rough_heights()[0] != Terrain.rough(0.01, seed=3).rough_heights()[0]
    both = Terrain.rough(0.01, seed=3).with_step(1.0, 0.02)
    assert both.height(1.05) == pytest.approx(0.02 + Terrain.rough(0.01, seed=3).height(1.05))


def test_within_cuts_the_rough_ground_and_keeps_its_heights():
    t = Terrain.rough(0.01, seed=2).with_step(50.0, 0.01)
    cut = t.within(13.0)  # 12.8 m past rough_start, rounded up to 20 m
    assert cut.rough_extent == 20.0 and cut.pieces == 200 and cut.floor_steps == t.floor_steps
    x = np.linspace(0, 20.19, 5001)
    np.testing.assert_array_equal(cut.height(x), t.height(x))
    assert t.within(1000.0) is t and Terrain.step(1.0, 0.01).within(0.0) == Terrain.step(1.0, 0.01)
    assert t.within(0.0).pieces == 1  # never the plane: the ground under the start stays a box
    assert t.within(9.0).rough_extent == 10.0  # 8.8 m: one whole 10 m (REACH_QUANTUM), episodes share its models


def test_segments_merge_neighbours_of_equal_height_by_hand():
    """A step up at 1 m, a step of 0 at 2 m and a step down at 3 m: three runs, the middle one from 1 to 3 m,
    the first from 100 m behind x = 0 and the last to 100 m past the last edge."""
    t = Terrain(floor_steps=((1.0, 0.01), (2.0, 0.0), (3.0, -0.01)))
    assert t.segments() == ((-100.0, 1.0, 0.0), (1.0, 3.0, 0.01), (3.0, 103.0, 0.0))


def test_the_drawn_profile_by_hand():
    """The plane is one flat segment; a step's profile has its vertical edge at the step's x; a window that
    starts on an edge starts on the new height, with no piece of zero length."""
    from biped.sim.terrain import profile

    xs, zs = profile(None, -1.0, 5.0)
    np.testing.assert_array_equal(xs, [-1.0, 5.0])
    np.testing.assert_array_equal(zs, [0.0, 0.0])
    xs, zs = profile(Terrain.step(1.0, 0.01), 0.0, 2.0)
    np.testing.assert_array_equal(xs, [0.0, 1.0, 1.0, 2.0])
    np.testing.assert_array_equal(zs, [0.0, 0.0, 0.01, 0.01])
    xs, zs = profile(Terrain.step(1.0, 0.01), 1.0, 2.0)
    np.testing.assert_array_equal(xs, [1.0, 2.0])
    np.testing.assert_array_equal(zs, [0.01, 0.01])


def test_the_most_floor_steps_and_rough_pieces_are_allowed_and_one_more_is_refused():
    """The bounds are inclusive: 200 floor steps, and 20000 rough pieces (1 cm long over 200 m), are allowed;
    one more of either is refused with its count."""
    steps = [(0.2 + 0.01 * i, 0.0) for i in range(200)]
    assert len(Terrain(floor_steps=steps).floor_steps) == 200
    with pytest.raises(BipedError, match="terrain.floor_steps has 201 steps, at most 200; give fewer"):
        Terrain(floor_steps=steps + [(3.0, 0.0)])
    assert Terrain.rough(0.01, rough_length=0.01, rough_extent=200.0).pieces == 20000
    with pytest.raises(BipedError, match="makes 20001 rough pieces, at most 20000"):
        Terrain.rough(0.01, rough_length=0.01, rough_extent=200.01)


def test_flat_value_hashable_picklable():
    assert Terrain().is_flat and Terrain.step(0.5, 0.0).is_flat and not Terrain.step(0.5, 0.01).is_flat
    assert check_terrain(Terrain()) is None and check_terrain(None) is None
    t = Terrain.rough(0.01, seed=2).with_step(3.0, -0.03)
    assert pickle.loads(pickle.dumps(t)) == t and hash(t) == hash(Terrain.from_mapping(t.to_dict()))


@pytest.mark.parametrize("table, fragment", [
    ({"floor_steps": [[0.1, 0.01]]}, "terrain.floor_steps x must be in [0.15"),
    ({"floor_steps": [[1.0, 0.5]]}, "terrain.floor_steps dz must be in [-0.2, 0.2] m, got 0.5"),
    ({"floor_steps": [[1.0, 0.01], [1.0, 0.02]]}, "two steps at x = 1 m"),
    ({"floor_steps": [1.0, 0.01]}, "entries must be [x, dz] pairs"),
    ({"floor_steps": [[1.0, "a"]]}, "terrain.floor_steps dz must be a number"),
    ({"floor_steps": [[1.0, 0.2], [2.0, 0.2]]}, "beyond +-0.3 m"),
    ({"rough_height": -0.01}, "terrain.rough_height must be in [0, 0.1] m"),
    ({"rough_height": float("nan")}, "terrain.rough_height must be finite"),
    ({"rough_seed": 1.5}, "terrain.rough_seed must be an integer >= 0"),
    ({"rough_height": 0.01, "rough_length": 0.01, "rough_extent": 500.0}, "50000 rough pieces, at most 20000"),
    ({"rough_start": 0.0}, "terrain.rough_start must be in [0.15"),
    ({"bumps": 1}, "unknown terrain key 'bumps' in the test"),
    ({"edge_free_fall": "no"}, "terrain.edge_free_fall must be true or false, got 'no'"),
    ({"edge_free_fall": 0}, "terrain.edge_free_fall must be true or false, got 0"),
])  # fmt: skip
def test_bad_terrain_is_one_line_naming_the_key(table, fragment):
    with pytest.raises(BipedError) as err:
        Terrain.from_mapping(table, source="the test")
    assert fragment in str(err.value) and "\n" not in str(err.value)


# --- the model -------------------------------------------------------------------------------
def test_the_models_box_tops_are_the_height():
    t = Terrain.rough(0.015, seed=1, rough_extent=5.0).with_step(2.0, -0.03)
    pos, size, ids = _boxes(world_model(RobotSpec(), 0.0, t))
    left, right, top = pos[:, 0] - size[:, 0], pos[:, 0] + size[:, 0], pos[:, 2] + size[:, 2]
    assert len(ids) == len(t.segments()) == t.pieces + 2  # the flat before and after
    np.testing.assert_allclose(top, t.height((left + right) / 2), atol=1e-12)
    np.testing.assert_allclose(left[1:], right[:-1], atol=1e-12)  # no gap between boxes
    assert left[0] <= -100 and right[-1] >= 105


def test_a_flat_terrain_is_the_plane_model_bit_for_bit():
    a = simulate("robust-v1", duration=2.0)
    b = simulate("robust-v1", duration=2.0, terrain=Terrain(floor_steps=((1.0, 0.0),)))
    assert a.summary == b.summary and np.array_equal(a.qpos, b.qpos)
    assert a.info["terrain"] is None and b.info["terrain"] is None
    assert world_model(RobotSpec(), 0.0, Terrain()).geom("floor").type == mujoco.mjtGeom.mjGEOM_PLANE


def test_a_robot_standing_on_a_raised_block_touches_it_at_its_height():
    """Physics fact: the feet rest on the box top, 40 mm up, and carry the robot's weight."""
    spec, rise = RobotSpec(), 0.04
    world = EpisodeRuntime(spec, ControllerConfig(), terrain=Terrain.step(FLAT_START, rise), shared=False)
    world.reset(InitialCondition(speed=0.0))
    model, data = world.model, world.data
    data.qpos[0] += 1.0  # the robot moved 1 m forward, onto the block ...
    data.qpos[1] += rise  # ... and lifted by its height
    mujoco.mj_forward(model, data)
    for _ in range(20):  # 60 ms, standing still at zero torque
        world.step(0)
    assert data.ncon >= 2
    floor = {g for g in range(model.ngeom) if model.geom(g).name.startswith("floor_")}
    for c in data.contact[: data.ncon]:
        assert {int(c.geom1), int(c.geom2)} & floor
        assert c.pos[2] == pytest.approx(rise, abs=1e-3)  # within the contact's mm of softness
    support = sum(data.sensor(f"touch_{p}_right").data[0] for p in ("heel", "toe"))
    assert support == pytest.approx(spec.total_mass * spec.gravity, rel=0.2)


def test_the_support_ground_is_the_floor_under_the_support_ankle_read_from_the_controller_state():
    """Robot Falling's threshold rides on this height: a step between the feet tells the two legs apart."""
    from biped.control.layout import STATE
    from biped.sim.terrain import support_ground

    spec = RobotSpec()
    world = EpisodeRuntime(spec, ControllerConfig(), shared=False)
    world.reset(InitialCondition())
    world.data.qpos[0] += 1.0  # the robot 1 m forward, past the start's flat
    mujoco.mj_forward(world.model, world.data)
    right, left = (world.physics.measure().leg_state(side).ankle_x for side in ("right", "left"))
    assert right - left > 0.1 and left > FLAT_START
    terrain = Terrain.step((right + left) / 2.0, 0.02)  # the right ankle above the step's top, the left below it
    assert terrain.height(right) == 0.02 and terrain.height(left) == 0.0
    state = np.zeros(STATE.size)
    for support, ankle in ((0, right), (1, left)):
        state[STATE.at.support] = support
        assert support_ground(terrain, world.physics, state) == terrain.height(ankle)
    state[STATE.at.support] = 0
    on_right = support_ground(terrain, world.physics, state)
    state[STATE.at.support] = 1
    assert on_right != support_ground(terrain, world.physics, state)  # the step lies between the ankles


def test_a_step_on_rough_ground_is_bounded_by_their_sum_and_a_string_of_steps_is_refused():
    from biped.sim.terrain import MAX_HEIGHT

    rough = Terrain(rough_height=0.05, rough_seed=3)
    lowest, highest = rough.bounds()
    rough.check_step(MAX_HEIGHT - highest, "the axis' step")  # reaches MAX_HEIGHT exactly: allowed
    rough.check_step(-(MAX_HEIGHT + lowest), "the axis' step")
    for dz in (MAX_HEIGHT - highest + 1e-3, -(MAX_HEIGHT + lowest) - 1e-3):
        message = f"the axis' step {dz:+g} m on a terrain of {lowest:+g} to {highest:+g} m could reach beyond +-{MAX_HEIGHT:g} m"
        with pytest.raises(BipedError, match=re.escape(message)):
            rough.check_step(dz, "the axis' step")
    for steps in ("1.0,0.02", 5):
        with pytest.raises(BipedError, match=re.escape(f"terrain.floor_steps must be a list of [x, dz] pairs in m, got {steps!r}")):
            Terrain(floor_steps=steps)
    edges = rough._piece_edges()
    assert not edges.flags.writeable and not rough.rough_heights().flags.writeable  # cached, shared: read-only


# --- walking on it ---------------------------------------------------------------------------
def test_a_one_cm_step_changes_the_walk_and_the_record_names_it():
    flat = simulate("robust-v1", duration=4.0, record="fitness")
    for dz in (-0.01, 0.01):
        t = Terrain.step(1.0, dz)
        walk = simulate("robust-v1", duration=4.0, record="fitness", terrain=t)
        assert walk.summary["distance_m"] != flat.summary["distance_m"]
        assert walk.info["terrain"] == t.to_dict()


def test_a_flight_of_steps_down_is_not_a_fall():
    """Six 3 cm steps down take the torso COM 0.34 m above z = 0, below the 0.46 m of Robot
    Falling: the test measures it above the floor under the support foot, so the walk goes on."""
    stairs = Terrain(floor_steps=tuple((1.0 + 0.5 * k, -0.03) for k in range(6)))
    walk = simulate("robust-v1", duration=10.0, terrain=stairs)
    assert not walk.summary["fell"]
    assert walk.torso_com[:, 1].min() < ControllerConfig().fall_height_fraction * RobotSpec().standing_torso_com_height


def test_the_tallest_edge_and_the_flight_allowance_by_hand():
    """The tallest edge is a bound from the parameters: 2 x rough_height plus the largest |dz|; the allowance
    is the free fall over it, sqrt(2 h / g), 0 on the plane."""
    assert Terrain().largest_edge == 0.0 and flight_allowance(None, 9.81) == flight_allowance(Terrain(), 9.81) == 0.0
    assert Terrain(floor_steps=((1.0, 0.015), (2.0, -0.03))).largest_edge == 0.03  # up or down: either way it is walked
    rough = Terrain.rough(0.01, 3)
    assert rough.largest_edge == 0.02 and rough.within(5.0).largest_edge == 0.02  # however much of it is built
    assert np.abs(np.diff(rough.height(rough.edges()))).max() <= 0.02  # the drawn heights keep to it
    assert dataclasses.replace(rough, floor_steps=((1.0, -0.03),)).largest_edge == pytest.approx(0.05, abs=1e-15)
    assert Terrain(rough_height=0.01, rough_extent=0.0).largest_edge == 0.0  # no piece: no rough edge
    assert flight_allowance(rough, 9.81) == pytest.approx(math.sqrt(2 * 0.02 / 9.81), abs=1e-15)  # 63.9 ms
    assert flight_allowance(rough, 1.62) == pytest.approx(math.sqrt(2 * 0.02 / 1.62), abs=1e-15)  # the robot's gravity
    assert flight_allowance(dataclasses.replace(rough, edge_free_fall=False), 9.81) == 0.0  # pinned off: the paper's


def test_an_experiment_that_pins_edge_free_fall_off_keeps_it_in_every_training_episode():
    """The experiments learned before the allowance pin `[terrain] edge_free_fall = false` on flat ground: the
    flag reaches the floor steps and rough ground their training episodes add, so they learn as they did."""
    from biped.experiments.registry import experiment
    from biped.sim.axes import AXES

    sim = experiment("robust").config().sim
    assert sim.terrain.is_flat and sim.terrain.edge_free_fall is False and sim.nominal().terrain == sim.terrain
    steps = [e for e in sim.episodes() if e.label.startswith("floor step")]  # the edge is placed from the branch
    assert steps and all(e.edge_terrain(2.5, 0.46).edge_free_fall is False for e in steps)
    assert not steps[0].edge_terrain(2.5, 0.46).is_flat and AXES["floor_step"].kind == "phase_step"
    assert simulate("robust", duration=1.0, terrain=sim.terrain).summary == simulate("robust", duration=1.0).summary


def test_a_foot_stepping_off_an_edge_is_not_a_jump_in_every_runtime():
    """robust-brake on +-1 cm rough ground (seed 12) is off both feet for about 66 ms at 7.3 s: longer than the
    paper's 30 ms, within the free fall over the 2 cm edge (93.9 ms in all), and it walks on; the viewer's
    LiveEpisode, tick by tick, agrees."""
    from biped.sim.config import SimConfig
    from biped.task import GaitTask
    from biped.viewer.episode import LiveEpisode

    terrain = Terrain.rough(0.01, 12)
    walk = simulate("robust-brake", duration=8.0, terrain=terrain)
    off = (walk.contact_force.sum(axis=1) <= ControllerConfig().contact_threshold).astype(int)
    longest, run = 0, 0
    for o in off:
        run = run + 1 if o else 0
        longest = max(longest, run)
    flight = longest * ControllerConfig().control_period
    assert 0.06 < flight < GaitTask(terrain=terrain).max_airborne_time and not walk.summary["fell"]
    episode = LiveEpisode.from_config("robust-brake", SimConfig.for_gains("robust-brake", {"terrain": terrain.to_dict()}))
    for _ in range(len(walk.time)):
        episode.tick()
    assert episode.fall_time is None and np.array_equal(episode.tick_qpos, walk.qpos[-1])


# --- axes, training's perturbations, the referee's grid ---------------------------------------
def test_the_terrain_axes_check_their_values():
    from biped.sim.axes import AXES

    assert AXES["floor_step"].values([-0.03, 0.015]) == (-0.03, 0.015)
    with pytest.raises(BipedError, match=r"perturbations.floor_steps is a floor step's height in m, within \+-0.2"):
        AXES["floor_step"].values([0.5])
    with pytest.raises(BipedError, match=r"perturbations.rough_heights is a rough ground's height in m, in \[0, 0.1\]"):
        AXES["rough"].values([-0.01])


def test_the_referee_grid_has_the_terrain_axes_held_out():
    from biped.experiments.robustness import KINDS, Grid
    from biped.sim.config import Perturbations

    grid = Grid()
    assert {"floor_step", "rough"} <= set(KINDS)
    assert {-0.03, 0.015} <= set(grid.floor_steps) and min(grid.floor_steps) < -0.03 and max(grid.floor_steps) > 0.015
    assert 0.01 in grid.rough_heights
    assert not set(grid.rough_seeds) & set(Perturbations().rough_seeds)  # training's seed is not refereed


def test_training_perturbations_and_the_terrain_table():
    from biped.sim.config import Perturbations, SimConfig

    with pytest.raises(BipedError, match="perturbations.floor_steps need push_phases"):
        Perturbations(floor_steps=(-0.03,))
    p = Perturbations(floor_steps=(-0.03, 0.015), push_phases=(0.0, 0.5), rough_heights=(0.01,), rough_seeds=(0, 1))
    assert len(p) == 2 * 2 + 1 * 2
    sim = SimConfig.from_mapping({"terrain": {"floor_steps": [[2.0, -0.02]]}, "perturbations": p.to_dict()})
    episodes = sim.episodes()
    assert all(e.terrain == Terrain.step(2.0, -0.02) or e.axis == "rough" for e in episodes[:5])
    rough = [e for e in episodes if e.axis == "rough"]
    assert [e.terrain.rough_seed for e in rough] == [0, 1] and rough[0].terrain.floor_steps == ((2.0, -0.02),)
    assert [e.label for e in episodes if e.axis == "floor_step"][0] == "floor step -0.03 m at phase 0 of step 4"
    with pytest.raises(BipedError, match=r"unknown terrain key 'heights' in \[terrain\] of config"):
        SimConfig.from_mapping({"terrain": {"heights": 1}})
    # settings without terrain write what they wrote before it existed (a run's identity is unchanged)
    assert "terrain" not in SimConfig().to_dict() and "rough_seeds" not in SimConfig().to_dict()["perturbations"]
    assert sim.to_dict()["terrain"]["floor_steps"] == [[2.0, -0.02]]


def test_a_floor_step_at_a_phase_is_placed_from_the_nominal_walks_step():
    """Referee and training put the edge at x_k + toe_offset + phase L_k of the nominal walk's step push_step."""
    from biped.evaluate.objective import GaitObjective
    from biped.experiments import robustness as rb
    from biped.sim.axes import AXES
    from biped.sim.config import Perturbations, SimConfig

    nominal = simulate("robust-v1", duration=6.0, record="fitness")
    k, toe = 3, RobotSpec().toe_offset
    t_k, t_next = nominal.exchange_states[k].time, nominal.exchange_states[k + 1].time
    i, j = np.searchsorted(nominal.time, [t_k - 1e-9, t_next - 1e-9])
    x_k, length = nominal.support_ankle_x[i], nominal.support_ankle_x[j] - nominal.support_ankle_x[i]
    assert 0.3 < length < 0.7
    off = {a.key: () for a in AXES.values() if a.refereed}
    grid = rb.Grid(**{**off, "floor_steps": (-0.01,), "rough_heights": (0.005,)}, push_phases=(0.0, 0.5),
                   push_step=k, rough_seeds=(7,))  # fmt: skip
    result = rb.robustness("robust-v1", duration=6.0, grid=grid, executor="serial")
    edges = {c.phase: c.x for c, _ in result.cases if c.kind == "floor_step" and c.x is not None}
    assert edges == {0.0: pytest.approx(x_k + toe, abs=1e-12), 0.5: pytest.approx(x_k + toe + 0.5 * length, abs=1e-12)}
    assert [c.seed for c, _ in result.cases if c.kind == "rough"] == [None, 7]
    values, ok = result.survived("floor_step")
    assert values == [-0.01, 0.0] and ok[1] and ok[0] == all(r["survived"] for c, r in result.cases if c.value == -0.01)

    sim = SimConfig.for_gains("robust-v1", {"episode": {"duration": 6.0}, "perturbations": Perturbations(
        floor_steps=(-0.01,), push_phases=(0.5,), push_step=k, push_horizon=2.0).to_dict()})  # fmt: skip
    objective = GaitObjective(sim=sim)
    first = objective.episode(_robust_vector(), 0)
    state, push, terrain = objective.branch(first, objective.plan()[1])
    assert push is None and state.time == t_k
    assert terrain.floor_steps == ((pytest.approx(x_k + toe + 0.5 * length, abs=1e-12), -0.01),)


def _robust_vector():
    from biped.control.gains import load_gains

    return load_gains("robust-v1").to_vector()


# --- the viewer and the environment ------------------------------------------------------------
@pytest.mark.parametrize("rough", [0.0, 0.005])
def test_the_viewers_live_episode_walks_the_terrain_as_simulate_does(rough):
    """Bit for bit, though the viewer builds all 80 m of rough ground and simulate only what 4 s can reach."""
    from biped.sim.config import SimConfig
    from biped.viewer.episode import LiveEpisode

    stairs = Terrain(floor_steps=tuple((1.0 + 0.5 * k, -0.03) for k in range(3)), rough_height=rough, rough_seed=1)
    sim = SimConfig.for_gains("robust-v1", {"terrain": stairs.to_dict()})
    traj = simulate("robust-v1", **{**sim.simulate_kwargs(), "duration": 4.0})
    episode = LiveEpisode.from_config("robust-v1", sim)
    rows = []
    for _ in range(len(traj.time)):
        episode.tick()
        rows.append(episode.tick_qpos.copy())
    assert np.array_equal(np.array(rows), traj.qpos) and episode.fall_time is None
    pos, size, _ = _boxes(episode.model)  # what the viewer draws: the ground as it is
    if not rough:
        np.testing.assert_allclose(sorted(pos[:, 2] + size[:, 2]), [-0.09, -0.06, -0.03, 0.0], atol=1e-12)
    else:
        assert len(pos) == len(stairs.segments()) > len(stairs.within(13.0).segments())


def test_the_torque_env_stands_on_the_terrain():
    from biped.envs.torque import PassiveBipedEnv
    from biped.sim.config import SimConfig

    env = PassiveBipedEnv(SimConfig(terrain=Terrain.step(0.5, -0.05)), reset_noise_scale=0.0)
    env.reset(seed=0)
    assert env.model.ngeom > build_plain_ngeom()
    _, _, terminated, _, info = env.step(np.zeros(4))
    assert not terminated and info["fall_reason"] is None
    # its Task allows the free fall over the 5 cm edge, as biped.simulate does: 30 ms + 101 ms
    assert env._task.max_airborne_time == pytest.approx(0.03 + math.sqrt(2 * 0.05 / RobotSpec().gravity), abs=1e-12)


def build_plain_ngeom():
    return world_model(RobotSpec(), 0.0).ngeom


def test_a_replayed_walk_shows_the_ground_it_was_walked_on(tmp_path):
    from biped.viewer.replay import Replay
    from biped.sim.energy import replay_audit

    t = Terrain.rough(0.01, seed=5).with_step(2.0, -0.02)
    traj = simulate("robust-v1", duration=2.0, terrain=t)
    traj.save(tmp_path / "walk.npz")
    replay = Replay.load(tmp_path / "walk.npz")
    assert replay.terrain == t
    audit = replay_audit(traj, spec=RobotSpec.from_mapping(_robust_settings("robot")),
                         initial=InitialCondition.from_mapping(_robust_settings("initial")))  # fmt: skip
    assert abs(audit["integrator_J"]) < 0.05 * audit["motor_positive_J"]  # the replay walked the same ground


def _robust_settings(table):
    from biped.control.gains import load_gain_set

    return load_gain_set("robust-v1").settings.get(table, {})


# --- the command line ----------------------------------------------------------------------------
@pytest.mark.parametrize("args, fragment", [
    (["--floor-step", "0.1,0.01"], "--floor-step: terrain.floor_steps x must be in [0.15, 1000] m, got 0.1"),
    (["--floor-step", "1,0.01,2"], "--floor-step needs X,DZ pairs in m"),
    (["--rough", "0.5"], "--rough: terrain.rough_height must be in [0, 0.1] m, got 0.5"),
    (["--rough", "0.01,x"], "--rough's SEED must be an integer >= 0, got 'x'"),
    # a part left out is refused, not read as a default (seed 0) or as the other part (",0.01": a height)
    (["--rough", "0.01,"], "--rough needs H or H,SEED (m, an integer >= 0), got '0.01,'"),
    (["--rough", ",0.01"], "--rough needs H or H,SEED (m, an integer >= 0), got ',0.01'"),
    (["--floor-step", "1,,0.01"], "--floor-step needs X,DZ pairs in m (from X on the floor is DZ higher), got '1,,0.01'"),
    (["--floor-step", "1,0.01,"], "--floor-step needs X,DZ pairs in m (from X on the floor is DZ higher), got '1,0.01,'"),
])  # fmt: skip
def test_walk_refuses_bad_terrain_flags_in_one_line(args, fragment, capfd):
    from _cli import assert_one_line_error, run_main

    assert_one_line_error(run_main(capfd, "walk", *args), fragment)


def test_walk_flags_and_config_table_walk_the_terrain(tmp_path, capfd):
    import json

    from _cli import run_main

    config = tmp_path / "ground.toml"
    config.write_text("[terrain]\nfloor_steps = [[2.0, 0.01]]\n")
    proc = run_main(capfd, "walk", "--gains", "robust-v1", "--duration", "3", "--config", config, "--floor-step", "1,-0.03",
                   "--floor-step", "1.5,-0.01,2.5,0.005", "--rough", "0.005,4", "--json")  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    terrain = Terrain(floor_steps=((1.0, -0.03), (1.5, -0.01), (2.0, 0.01), (2.5, 0.005)), rough_height=0.005, rough_seed=4)
    assert json.loads(proc.stdout) == simulate("robust-v1", duration=3.0, terrain=terrain).summary
    text = run_main(capfd, "walk", "--gains", "robust-v1", "--duration", "1", "--floor-step", "1,-0.03", "--rough", "0.005,4").stdout
    assert "  ground               floor steps -0.03 m at 1 m; rough +-0.005 m (seed 4, 0.1 m pieces from 0.2 m)" in text


# --- drawing -------------------------------------------------------------------------------------
def _stepped_walk():
    walk = simulate("robust-v1", duration=3.0, terrain=Terrain.step(1.0, -0.03))
    assert not walk.summary["fell"] and walk.summary["distance_m"] > 1.6
    return walk


def test_the_filmstrip_draws_the_ground_as_it_is():
    from matplotlib.figure import Figure

    from biped.viz.filmstrip import draw_filmstrip
    from biped.viz.stick import GROUND_COLOR

    ax = Figure().add_subplot()
    draw_filmstrip(ax, _stepped_walk(), x_range=(0.0, 2.0))
    (outline,) = [line for line in ax.lines if line.get_color() == GROUND_COLOR and len(line.get_xdata()) > 2]
    np.testing.assert_allclose(outline.get_xdata(), [0.0, 1.0, 1.0, 2.0])
    np.testing.assert_allclose(outline.get_ydata(), [0.0, 0.0, -0.03, -0.03], atol=1e-15)
    assert ax.get_ylim()[0] < -0.03 - 0.04  # the lower floor and its band are in view


def test_the_animation_draws_the_ground_it_walks_on(tmp_path):
    from PIL import Image

    from biped.viz.animation import animate

    walk = _stepped_walk()
    flat = simulate("robust-v1", duration=3.0)
    frames = {}
    for name, traj in (("stepped", walk), ("flat", flat)):
        animate(traj, tmp_path / f"{name}.gif", fps=5, hold_last=0.0)
        image = Image.open(tmp_path / f"{name}.gif")
        image.seek(image.n_frames - 1)  # at the end the robot stands past both edges
        frames[name] = np.asarray(image.convert("L"), dtype=float)
    # the lower floor: the stepped walk's ground line is some pixels below the flat one's
    rows = lambda img: np.flatnonzero((img[:, : img.shape[1] // 8] < 160).any(axis=1))  # noqa: E731 dark ground pixels, left edge
    assert rows(frames["stepped"]).max() > rows(frames["flat"]).max()


def test_the_slope_stays_tilted_gravity_on_terrain():
    t = Terrain.step(1.0, 0.01)
    model = world_model(RobotSpec(), np.radians(2.0), t)
    g = RobotSpec().gravity
    np.testing.assert_allclose(model.opt.gravity, [-g * np.sin(np.radians(2.0)), 0.0, -g * np.cos(np.radians(2.0))])
    assert len(_boxes(model)[2]) == 2
    both = simulate("robust-v1", duration=3.0, record="fitness", slope_deg=2.0, terrain=t).summary
    assert both != simulate("robust-v1", duration=3.0, record="fitness", slope_deg=2.0).summary
    assert both != simulate("robust-v1", duration=3.0, record="fitness", terrain=t).summary


def test_the_referees_report_and_files_carry_the_terrain_axes(tmp_path):
    import json

    from biped.experiments import robustness as rb
    from biped.sim.axes import AXES

    off = {a.key: () for a in AXES.values() if a.refereed}
    grid = rb.Grid(**{**off, "floor_steps": (0.01,), "rough_heights": (0.005,)}, push_phases=(0.0, 0.5), push_step=2,
                   rough_seeds=(1, 2))  # fmt: skip
    result = rb.robustness("robust-v1", duration=4.0, grid=grid, executor="serial")
    assert len(result.cases) == 1 + 2 + 1 + 2  # each nominal once, each value at every phase / seed
    text = rb.format_report(result)
    assert "floor step" in text and "rough" in text
    rb.write_robustness(result, tmp_path)
    data = json.loads((tmp_path / rb.RESULT_NAME).read_text())
    assert data["grid"]["floor_step"] == [0.0, 0.01] and data["grid"]["rough_seeds"] == [1, 2]
    edges = [c["edge_x_m"] for c in data["cases"] if c["kind"] == "floor_step" and c["value"]]
    seeds = [c["seed"] for c in data["cases"] if c["kind"] == "rough" and c["value"]]
    assert len(edges) == 2 and edges[0] < edges[1] and seeds == [1, 2]
    for kind in ("floor_step", "rough"):
        values, ok = result.survived(kind)
        expected = [v for v in data["ranges"][kind]] if data["ranges"][kind] else None
        assert expected is None or (expected[0] in values and expected[1] in values)
    # the report counts values, each survived where every one of its phases or seeds is
    import html
    import re

    from biped.report import write_report

    page = re.sub(r"\s+", " ", html.unescape(re.sub(r"<[^>]+>", " ", write_report(tmp_path).read_text())))
    for kind, label in (("floor_step", "floor step"), ("rough", "rough")):
        values, ok = result.survived(kind)
        assert re.search(rf"{label} \S+ \.\. \S+ m {sum(ok)} of {len(values)} ", page) or (
            f"{label} none" in page), label


def test_the_ground_boxes_leave_the_viewers_camera_outside_and_framing_the_robot():
    """Studio's camera sits 2.4 m beside the torso and MuJoCo sizes its views by the model's extent."""
    from biped.viewer.panel import CAMERA_DISTANCE

    plane = world_model(RobotSpec(), 0.0)
    rough = world_model(RobotSpec(), 0.0, Terrain.rough(0.02, seed=1))
    _, size, _ = _boxes(rough)
    assert size[:, 1].max() < CAMERA_DISTANCE and size[:, 1].min() > 0.1  # wider than the feet
    assert rough.stat.extent == plane.stat.extent and np.array_equal(rough.stat.center, plane.stat.center)


@pytest.mark.parametrize("args, fragment", [
    (["view", "--replay", "walk.npz", "--rough", "0.01"], "--replay shows a saved walk on the ground it was walked on"),
    (["robustness", "--gains", "robust-v1", "--rough-heights", "0.5"], "grid.rough_heights is a rough ground's height in m"),
    (["robustness", "--gains", "robust-v1", "--floor-steps", "-0.3"], "grid.floor_steps is a floor step's height in m"),
    (["robustness", "--gains", "robust-v1", "--rough-seeds", "1.5"], "needs comma-separated integers, got '1.5'"),
])  # fmt: skip
def test_view_and_robustness_refuse_bad_terrain_input_in_one_line(args, fragment, capfd):
    from _cli import assert_one_line_error, run_cli, run_main

    # 'biped view' in a process of its own (had the check gone, it would serve for ever); robustness in this one
    proc = run_cli(*args) if args[0] == "view" else run_main(capfd, *args)
    assert_one_line_error(proc, fragment)


def test_a_runs_config_toml_keeps_its_terrain(tmp_path):
    from biped.experiments.config import ExperimentConfig, to_toml
    from biped.sim.config import SimConfig

    sim = SimConfig(terrain=Terrain.rough(0.01, seed=4).with_step(2.0, -0.03))
    path = tmp_path / "config.toml"
    path.write_text(to_toml(sim.to_dict()))
    assert ExperimentConfig.load(path).sim == sim


def test_an_axis_step_that_would_leave_the_bounds_is_refused_with_the_config():
    from biped.sim.config import Perturbations, SimConfig

    with pytest.raises(BipedError, match=r"perturbations.floor_steps \+0.15 m on a terrain of \+0 to \+0.2 m could reach"):
        SimConfig(terrain=Terrain.step(1.0, 0.2), perturbations=Perturbations(floor_steps=(0.15,), push_phases=(0.0,)))
    with pytest.raises(BipedError, match=r"perturbations.rough_heights is a rough ground's height in m, in \[0, 0.1\]"):
        SimConfig(perturbations=Perturbations(rough_heights=(0.2,)))  # the axis' own check
