import numpy as np
import pytest

from biped.control.gains import load_gains
from biped.errors import BipedError
from biped.evaluate.objective import GaitObjective
from biped.criteria import FitnessConfig, fitness
from biped.sim.config import EpisodeConfig, Perturbations, SimConfig, scaled_masses
from biped.sim.simulate import simulate
from biped.robot.spec import RobotSpec

SHORT = EpisodeConfig(duration=3.0)


def test_one_episode_is_the_papers_fitness():
    record = GaitObjective(sim=SimConfig(episode=SHORT))(load_gains("walker").to_vector())
    expected = fitness(simulate("walker", record="fitness", duration=3.0))
    assert record["fitness"] == expected.to_dict()
    assert "episodes" not in record["summary"]


def test_perturbed_episodes_are_combined():
    perturbations = Perturbations(pushes=((1.0, 3.0),), slopes=(2.0,), mass_changes=(20.0,))
    sim = SimConfig(episode=SHORT, perturbations=perturbations)
    vector = load_gains("walker").to_vector()
    record = GaitObjective(sim=sim)(vector)
    labels = [e["label"] for e in record["summary"]["episodes"]]
    assert labels == ["nominal", "push +3 N s at 1 s", "slope +2 degrees", "mass +20 %"]
    each = [
        fitness(simulate("walker", record="fitness", **e.kwargs)) for e in sim.episodes()
    ]
    assert record["fitness"]["F_t"] == pytest.approx(np.mean([f.F_t for f in each]))
    worst = GaitObjective(sim=SimConfig(episode=SHORT, perturbations=Perturbations(slopes=(2.0,), combine="min")))(vector)
    assert worst["fitness"]["F_t"] == pytest.approx(min(each[0].F_t, each[2].F_t))


def test_extra_horizon_lengthens_every_episode():
    sim = SimConfig(episode=SHORT, perturbations=Perturbations(slopes=(1.0,)))
    record = GaitObjective(sim=sim, fitness=FitnessConfig(extra_horizon=2.0))(load_gains("walker").to_vector())
    assert record["summary"]["duration_s"] == 5.0


def test_scaled_masses_scale_every_link():
    spec = scaled_masses(RobotSpec(), 1.1)
    assert spec.total_mass == pytest.approx(1.1 * RobotSpec().total_mass)
    assert spec.torso_inertia == pytest.approx(1.1 * RobotSpec().torso_inertia)


@pytest.mark.parametrize(
    "kwargs, fragment",
    [
        (dict(pushes=((1.0,),)), "pushes entries must be"),
        (dict(slopes=("steep",)), "must be a number"),
        (dict(mass_changes=(-100.0,)), "mass_changes is a change in percent"),
        (dict(combine="max"), "combine must be"),
        (dict(slopes=3.0), "slopes must be a list"),
    ],
)
def test_bad_perturbations(kwargs, fragment):
    with pytest.raises(BipedError, match=fragment):
        Perturbations(**kwargs)


@pytest.mark.parametrize("vector, fragment", [
    ("x", "an objective's vector must be numbers"),
    (["kp1"] * 13, "an objective's vector must be numbers"),
    ([[1.0] * 13, [2.0] * 13], "an objective's vector must be one flat sequence of numbers, got shape (2, 13)"),
])
def test_a_vector_that_is_not_numbers_is_one_line(vector, fragment):
    with pytest.raises(BipedError) as info:
        GaitObjective(sim=SimConfig(episode=SHORT)).score(vector)
    assert str(info.value).startswith(fragment) and "\n" not in str(info.value)


def test_the_objective_gives_a_fitness_as_biped_fitness_does():
    from biped import fitness as score
    from biped.criteria import Fitness

    objective = GaitObjective(sim=SimConfig(episode=SHORT))
    vector = load_gains("walker").to_vector()
    fit = objective.score(vector)
    assert isinstance(fit, Fitness) and all(type(v) is float for v in fit)
    assert fit == score(simulate("walker", record="fitness", **objective.sim.simulate_kwargs()))
    assert fit.to_dict() == objective(vector)["fitness"]


def _phased(**perturbations):
    return GaitObjective(sim=SimConfig(perturbations=Perturbations(push_phases=(0.5,), **perturbations)))


def test_the_step_phase_episodes_branch_from_a_walk_with_push_step_plus_two_exchanges():
    """Exchange push_step starts the step and the next one ends it: push_step + 2 exchanges are enough (the
    Perturbations doc: fewer, and a phase push scores as a fall at its start)."""
    obj = _phased(push_impulses=(1.0,), push_step=2)
    four = simulate("walker", stop_after_steps=4)
    from biped.sim.axes import step_at

    state, t_k, period, x_k, length = obj._branch_point(four)
    states = four.exchange_states
    assert state is states[2] and t_k == states[2].time and period == states[3].time - states[2].time
    assert (x_k, length) == (None, None)  # the step's end is the walk's last tick, not recorded: no length
    five = simulate("walker", stop_after_steps=5)
    x_k, length = obj._branch_point(five)[3:]
    assert (x_k, length) == step_at(five, 2)[2:] and length > 0.2  # the stance ankle's x and the step's length
    assert obj._branch_point(simulate("walker", stop_after_steps=3)) is None


def test_a_floor_step_branches_with_its_edge_terrain_or_not_at_all():
    obj = _phased(floor_steps=(0.01,))
    (episode,) = [e for e in obj.plan() if e.floor_step is not None]
    state = simulate("walker", duration=0.3).final_state
    state_, push, terrain = obj.branch({"branch": (state, 2.0, 0.5, 1.0, 0.4)}, episode)
    assert state_ is state and push is None and terrain == episode.edge_terrain(1.0, 0.4)
    assert obj.branch({"branch": (state, 2.0, 0.5, None, None)}, episode) is None  # no step there to measure
    assert obj.branch({"branch": None}, episode) is None


def test_an_objective_cannot_be_changed_after_it_is_made():
    import dataclasses

    with pytest.raises(dataclasses.FrozenInstanceError):
        GaitObjective().weights = (1.0, 0.0, 0.0, 0.0)


@pytest.mark.parametrize("kwargs, fragment", [
    (dict(sim="x"), "GaitObjective's sim must be a SimConfig"), (dict(sim={}), "GaitObjective's sim must be a SimConfig"),
    (dict(fitness=None), "GaitObjective's fitness must be a FitnessConfig"),
    (dict(fitness={"max_speed": 1.0}), "GaitObjective's fitness must be a FitnessConfig"),
    (dict(variables=None), "GaitObjective's variables must be a tuple"),
    (dict(variables="balance_cd"), "GaitObjective's variables must be a tuple"),
    (dict(variables=(1,)), "GaitObjective's variables must be a tuple"),
    (dict(variables=("nope",)), "'nope' is not a learnable controller constant"),
])  # fmt: skip
def test_objective_refuses_arguments_of_the_wrong_kind(kwargs, fragment):
    """Each was taken and failed at the first score (sim, fitness) or raised Python's TypeError (variables=None)."""
    with pytest.raises(BipedError, match=fragment):
        GaitObjective(**kwargs)


def test_episode_and_configure_refuse_an_index_or_vector_that_is_none():
    objective = GaitObjective()
    x = load_gains("p0").to_vector()
    for index in (True, 1, -1, 1.0, "0"):  # the paper's run plans one episode; True was index 1 (an IndexError)
        with pytest.raises(BipedError, match=r"an episode's index must be a whole number from 0 to 0 .*plans 1 episodes"):
            objective.episode(x, index)
    for vector in ([10**400] * 13, "x" * 13, [[1.0] * 13]):  # 10**400 was an OverflowError
        with pytest.raises(BipedError, match="an objective's vector must be"):
            objective.configure(vector)
    assert objective.episode(x, np.int64(0))["fitness"] == objective.episode(x, 0)["fitness"]


@pytest.mark.parametrize("results", [{}, [], "x", [None], [5], [{"fitness": None, "summary": {}, "wall_s": 0}, 5]])
def test_combine_needs_one_result_per_planned_episode(results):
    """combine({}) was a KeyError."""
    with pytest.raises(BipedError, match=r"combine needs one result per planned episode \(1,"):
        GaitObjective().combine(results)


def test_an_episodes_push_needs_its_start():
    """A push given without the state it starts from was ignored without a word."""
    with pytest.raises(BipedError, match=r"an episode's push \(time, impulse\) goes with the state it starts from"):
        GaitObjective().episode(load_gains("p0").to_vector(), 0, push=(1.0, 2.0))
