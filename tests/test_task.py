"""GaitTask (biped/task.py): what an episode scores; its fall test and the referee's verdict are in
tests/test_events.py and tests/test_gait.py."""

import dataclasses

import pytest

from biped.sim.simulate import simulate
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
