"""GaitTask (biped/task.py): what an episode scores; its fall test and the referee's verdict are in
tests/test_events.py and tests/test_gait.py."""

import dataclasses
import math

import pytest

from biped.errors import BipedError
from biped.sim.simulate import simulate
from biped.sim.terrain import Terrain
from biped.task import GaitTask


@pytest.fixture(scope="module")
def p0():
    return simulate("p0", record="fitness")  # the paper's start: 4 steps, a fall at 1.56 s


def test_the_score_is_the_weighted_sum_of_the_criteria_by_hand(p0):
    """F_t = sum of W times the paper's four criteria (the others carry no weight by default): W = [3 2 1 1]
    gives the README's -0.807 for p0; W = [1 0 0 2] weighs F_l and F_c alone."""
    paper = GaitTask().score(p0)
    assert paper.F_t == pytest.approx(3 * paper.F_l + 2 * paper.F_b + paper.F_e + paper.F_c, abs=1e-12)
    assert round(paper.F_t, 3) == -0.807
    other = GaitTask(weights=(1.0, 0.0, 0.0, 2.0)).score(p0)
    assert (other.F_l, other.F_c) == (paper.F_l, paper.F_c)
    assert other.F_t == pytest.approx(paper.F_l + 2 * paper.F_c, abs=1e-12)


def test_weighted_names_the_criteria_that_carry_weight():
    assert GaitTask().weighted() == {"F_l": 3.0, "F_b": 2.0, "F_e": 1.0, "F_c": 1.0}
    assert GaitTask(weights=(1.0, 0.0, 0.0, 2.0)).weighted() == {"F_l": 1.0, "F_c": 2.0}


def test_a_task_is_a_frozen_value():
    task = GaitTask()
    with pytest.raises(dataclasses.FrozenInstanceError):
        task.weights = (1.0, 1.0, 1.0, 1.0)
    assert task == GaitTask() and hash(task) == hash(GaitTask())


def test_on_uneven_ground_the_airborne_test_allows_the_free_fall_over_the_tallest_edge():
    """The paper's test on the plane: 30 ms off both feet is a jump.  On +-1 cm rough ground (edges up to 2 cm)
    a foot stepping off an edge falls for up to sqrt(2 x 0.02 / 9.81) = 63.9 ms first, so 93.9 ms in all."""
    flat = GaitTask()
    assert flat.max_airborne_time == 0.03 and GaitTask(terrain=Terrain()).terrain is None  # a flat terrain: the plane
    assert flat.terminated(0.6, 0.03) is None and flat.terminated(0.6, 0.031) == "left the ground"
    rough = GaitTask(terrain=Terrain.rough(0.01, 5))
    assert rough.max_airborne_time == pytest.approx(0.03 + math.sqrt(2 * 0.02 / 9.81), abs=1e-12)
    assert rough.max_airborne_time == pytest.approx(0.0939, abs=1e-4)
    assert rough.terminated(0.6, 0.09) is None and rough.terminated(0.6, 0.095) == "left the ground"
    assert rough.terminated(0.4, 0.0) == "torso fell"  # the height test is unchanged (0.46 m for the default robot)
    step = GaitTask(terrain=Terrain.step(1.0, -0.03))  # one 3 cm step down: 78.2 ms of free fall
    assert step.max_airborne_time == pytest.approx(0.03 + math.sqrt(2 * 0.03 / 9.81), abs=1e-12)
    pinned = GaitTask(terrain=Terrain.rough(0.01, 5, edge_free_fall=False))  # the paper's test on any ground
    assert pinned.max_airborne_time == 0.03 and pinned.terminated(0.6, 0.05) == "left the ground"
    with pytest.raises(BipedError, match="GaitTask.terrain must be a biped.sim.terrain.Terrain"):
        GaitTask(terrain={"rough_height": 0.01})
