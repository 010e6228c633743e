"""Tests of what a walk did (biped/sim/gait.py) and the referee's verdict on it (biped/task.py's survived).

Every condition of every judgement is tested on both of its sides, at the
threshold where the module's constants put it, so an off-by-one, a flipped
comparison or a dropped term changes an assertion.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from biped.task import GaitTask
from biped.sim.gait import (
    MIN_COT_DISTANCE,
    MIN_STEP_LENGTH,
    RANGE_TOLERANCE,
    SURVIVAL_TAIL,
    WALK_MIN_SPEED,
    WALK_STEP_PERIOD,
    cost_of_transport,
    forward_steps,
    gait_quality,
    motor_work_terms,
    verdict,
    walks,
)

survived = GaitTask.survived  # the referee's definition lives in the Task


def summary(*, fell=False, steps=10, distance=3.0, duration=10.0, **extra):
    out = {"fell": fell, "steps": steps, "distance_m": distance, **extra}
    if duration is not None:
        out["duration_s"] = duration
    return out


def test_the_thresholds_are_the_documented_ones():
    assert (WALK_STEP_PERIOD, WALK_MIN_SPEED, MIN_STEP_LENGTH, MIN_COT_DISTANCE) == (1.5, 0.1, 0.05, 0.01)
    assert (RANGE_TOLERANCE, SURVIVAL_TAIL) == (0.02, 0.25)


# --- verdict: falls / walks / stands ------------------------------------------------------------


def test_a_fall_is_a_fall_whatever_it_walked():
    assert verdict(summary(fell=True, steps=100, distance=50.0)) == "falls"
    assert not walks(summary(fell=True, steps=100, distance=50.0))


@pytest.mark.parametrize(
    "steps, distance, expected",
    [
        (7, 1.0, "walks"),  # 10 s: at least 10 / 1.5 = 6.67 steps and 0.1 m/s x 10 s = 1 m, both at the bound
        (6, 1.0, "stands"),  # one step short
        (7, 0.999, "stands"),  # a millimetre short
        (6, 0.999, "stands"),
        (40, 20.0, "walks"),
    ],
)
def test_walking_needs_both_enough_steps_and_enough_distance(steps, distance, expected):
    s = summary(steps=steps, distance=distance, duration=10.0)
    assert verdict(s) == expected
    assert walks(s) is (expected == "walks")


def test_the_thresholds_scale_with_the_duration():
    # 3 s: 2 steps and 0.3 m walk; 30 s needs 20 steps and 3 m
    assert verdict(summary(steps=2, distance=0.31, duration=3.0)) == "walks"
    assert verdict(summary(steps=2, distance=0.31, duration=30.0)) == "stands"
    assert verdict(summary(steps=20, distance=3.01, duration=30.0)) == "walks"
    assert verdict(summary(steps=19, distance=3.01, duration=30.0)) == "stands"


def test_without_a_duration_the_papers_5_5_s_apply():
    # 5.5 s: 5.5 / 1.5 = 3.67 steps, so 4; 0.55 m
    assert verdict(summary(steps=4, distance=0.56, duration=None)) == "walks"
    assert verdict(summary(steps=3, distance=0.56, duration=None)) == "stands"
    assert verdict(summary(steps=4, distance=0.54, duration=None)) == "stands"


# --- forward steps ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "steps, distance, expected",
    [
        (10, 0.2, 4),  # 0.2 m / 0.05 m: four steps' worth, exactly (the 1e-9 absorbs 0.2 / 0.05's rounding)
        (10, 0.199, 3),
        (10, 0.25, 5),
        (3, 1.0, 3),  # never more than were taken
        (10, 0.0, 0),
        (10, -2.0, 0),  # walking backwards counts nothing (not a negative count)
        (0, 5.0, 0),
    ],
)
def test_forward_steps_are_bounded_by_the_steps_and_the_distance(steps, distance, expected):
    got = forward_steps({"steps": steps, "distance_m": distance})
    assert got == expected and isinstance(got, int)


# --- eq. (9): motor work and the cost of transport ------------------------------------------------


def test_motor_work_terms_are_absolute_torque_times_angle_change():
    torque = np.array([[2.0, -1.0, 0.5, 0.0], [-3.0, 4.0, 0.0, 1.0]])
    angles = np.array([[0.0, 0.0, 0.0, 0.0], [0.1, 0.2, -0.4, 7.0], [0.0, 0.5, -0.4, 7.5]])
    expected = np.array([[2.0 * 0.1, 1.0 * 0.2, 0.5 * 0.4, 0.0], [3.0 * 0.1, 4.0 * 0.3, 0.0, 1.0 * 0.5]])
    work = motor_work_terms(torque, angles)
    assert work.shape == (2, 4)
    np.testing.assert_allclose(work, expected, rtol=1e-12, atol=1e-15)
    # braking (torque against the motion) costs as much as driving: nothing is regenerated
    assert motor_work_terms(np.array([[-1.0]]), np.array([[0.0], [0.3]]))[0, 0] == pytest.approx(0.3)


def test_cost_of_transport_is_work_over_weight_and_distance():
    assert cost_of_transport(98.1, 2.0, 5.0, 9.81) == pytest.approx(98.1 / (5.0 * 9.81 * 2.0))
    assert cost_of_transport(10.0, 0.0101, 5.0, 9.81) == pytest.approx(10.0 / (5.0 * 9.81 * 0.0101))
    assert cost_of_transport(10.0, MIN_COT_DISTANCE, 5.0, 9.81) is None  # at the bound: not defined
    assert cost_of_transport(10.0, 0.0, 5.0, 9.81) is None
    assert cost_of_transport(10.0, -1.0, 5.0, 9.81) is None  # backwards: no transport to cost


# --- gait quality -------------------------------------------------------------------------------


def _quality(support, touch, saturated=None, joints=None, threshold=5.0):
    support = np.asarray(support)
    saturated = np.zeros(support.size) if saturated is None else np.asarray(saturated, dtype=float)
    return gait_quality(support, np.asarray(touch, dtype=float), saturated, joints or {}, threshold)


def test_the_flat_foot_is_the_support_foots_heel_and_toe():
    # columns: heel right, toe right, heel left, toe left
    touch = [
        [10, 10, 0, 0],  # right supports, flat
        [10, 0, 10, 0],  # right supports on its heel alone
        [0, 0, 10, 10],  # left supports, flat
        [0, 10, 0, 10],  # left supports on its toe alone
    ]
    q = _quality([0, 0, 1, 1], touch)
    assert q["foot_flat_fraction"] == 0.5
    # the other foot's flatness does not count: with the supports swapped, no tick is flat
    assert _quality([1, 1, 0, 0], touch)["foot_flat_fraction"] == 0.0


def test_touching_means_above_the_threshold():
    assert _quality([0], [[5.0, 5.0, 0, 0]])["foot_flat_fraction"] == 0.0  # at the threshold: not touching
    assert _quality([0], [[5.01, 5.01, 0, 0]])["foot_flat_fraction"] == 1.0
    assert _quality([0], [[5.0, 5.01, 0, 0]])["foot_flat_fraction"] == 0.0  # the heel at it, the toe above
    assert _quality([0], [[5.01, 5.0, 0, 0]])["foot_flat_fraction"] == 0.0  # the toe at it


def test_the_saturated_fraction_is_the_clipped_ticks_share():
    q = _quality([0] * 4, [[0, 0, 0, 0]] * 4, saturated=[1, 0, 0, 1])
    assert q["saturated_fraction"] == 0.5
    assert _quality([0] * 4, [[0, 0, 0, 0]] * 4)["saturated_fraction"] == 0.0


def test_joints_out_of_range_allow_the_soft_stops_tolerance():
    low, high = -0.5, 0.5
    joints = {
        "inside": (np.array([-0.5, 0.5]), (low, high)),
        "pressing_low": (np.array([low - 0.019, 0.0]), (low, high)),  # into the soft stop, within tolerance
        "pressing_high": (np.array([0.0, high + 0.019]), (low, high)),
        "past_low": (np.array([low - 0.021, 0.0]), (low, high)),
        "past_high": (np.array([0.0, high + 0.021]), (low, high)),
    }
    q = _quality([0, 0], [[0, 0, 0, 0]] * 2, joints=joints)
    assert q["joints_out_of_range"] == ["past_low", "past_high"]  # in the order given
    at = {"at_low": (np.array([low - RANGE_TOLERANCE, 0.0]), (low, high)),  # exactly the tolerance into a stop: in range
          "at_high": (np.array([0.0, high + RANGE_TOLERANCE]), (low, high))}
    assert _quality([0, 0], [[0, 0, 0, 0]] * 2, joints=at)["joints_out_of_range"] == []


def test_an_empty_episode_has_neutral_quality():
    q = gait_quality(np.zeros(0), np.zeros((0, 4)), np.zeros(0), {"hip": (np.zeros(0), (0.0, 1.0))}, 5.0)
    assert q == {"foot_flat_fraction": 0.0, "saturated_fraction": 0.0, "joints_out_of_range": []}


# --- survived: the referee's definition ---------------------------------------------------------


def test_survived_needs_no_fall_and_a_step_in_the_last_quarter():
    times = [1.0, 5.0, 15.5, 19.0]  # 20 s: the last quarter starts at 15 s
    assert survived({"fell": False}, times, 20.0) == (True, 2)
    assert survived({"fell": True}, times, 20.0) == (False, 2)  # fell: late steps do not save it
    assert survived({"fell": False}, [1.0, 5.0, 14.9], 20.0) == (False, 0)  # stopped stepping: it stands
    assert survived({"fell": False}, [], 20.0) == (False, 0)


def test_the_last_quarter_starts_at_three_quarters_of_the_duration():
    assert survived({"fell": False}, [15.0], 20.0) == (True, 1)  # an exchange exactly at 15 s counts
    assert survived({"fell": False}, [math.nextafter(15.0, 0.0)], 20.0) == (False, 0)
    assert survived({"fell": False}, [7.5], 10.0) == (True, 1)  # it scales with the duration
    assert survived({"fell": False}, [7.5], 20.0) == (False, 0)


def test_survived_returns_a_bool_and_counts_every_late_exchange():
    ok, late = survived({"fell": np.False_}, list(np.linspace(15.0, 20.0, 11)), 20.0)
    assert ok is True and late == 11


# --- the referee's outcome of a real walk -------------------------------------------------------


@pytest.fixture(scope="module")
def walker_3s():
    from biped.sim.simulate import simulate

    return simulate("walker", duration=3.0, record="fitness")


def test_the_referee_counts_the_walks_exchanges_in_its_last_quarter(walker_3s):
    from biped.experiments.robustness import outcome

    traj = walker_3s
    times = [s.time for s in traj.exchange_states]
    assert len(times) == traj.summary["steps"] >= 3 and not traj.summary["fell"]
    late = sum(t >= 0.75 * 3.0 for t in times)
    assert late >= 1
    result = outcome(traj, 3.0)
    assert result["survived"] is True and result["late_steps"] == late
    assert result["steps"] == traj.summary["steps"] and result["balance_time_s"] == traj.summary["balance_time_s"]
    # judged as a longer walk than it took, it stopped stepping long before the end: not survived
    assert outcome(traj, 4 * times[-1] / 3 + 0.01) == {**result, "survived": False, "late_steps": 0}


def test_a_late_step_does_not_save_a_fall():
    from biped.experiments.robustness import outcome
    from biped.sim.simulate import simulate

    fall = simulate("p0", duration=3.0, record="fitness")
    assert fall.summary["fell"]
    times = [s.time for s in fall.exchange_states]
    assert times  # it stepped before it fell
    result = outcome(fall, times[0])  # every exchange lies in this duration's "last quarter"
    assert result["survived"] is False and result["fell"] is True and result["late_steps"] == len(times)


def test_plain_makes_every_numpy_value_a_python_one_and_keeps_the_containers_kinds():
    from biped.sim.gait import plain

    summary = {"steps": np.int64(7), "fell": np.bool_(False), "pair": (np.float64(0.5), [np.float32(2.0)]),
               "torques": np.array([[1.0, 2.0]]), "gait": "walks", "none": None}  # fmt: skip
    out = plain(summary)
    assert out == {"steps": 7, "fell": False, "pair": (0.5, [2.0]), "torques": [[1.0, 2.0]], "gait": "walks", "none": None}
    assert type(out["steps"]) is int and type(out["fell"]) is bool and type(out["pair"]) is tuple
    assert type(out["pair"][0]) is float and type(out["pair"][1]) is list and type(out["pair"][1][0]) is float
    assert type(out["torques"]) is list and type(out["torques"][0][0]) is float
    assert plain([]) == [] and plain(()) == ()
