"""The perturbation-axis registry (biped/sim/axes.py): declared once, iterated by training, the referee and the CLI."""

import dataclasses

import numpy as np
import pytest

from biped.cli import build_parser
from biped.errors import BipedError
from biped.experiments.robustness import Grid
from biped.sim.axes import AXES, case
from biped.sim.config import Perturbations, SimConfig
from biped.sim.simulate import simulate


def test_every_axis_is_a_training_list_a_referee_axis_and_a_flag():
    training = {f.name for f in dataclasses.fields(Perturbations)}
    referee = {f.name for f in dataclasses.fields(Grid)}
    robustness = next(a for a in build_parser()._subparsers._group_actions[0].choices.items() if a[0] == "robustness")[1]
    flags = {opt for action in robustness._actions for opt in action.option_strings}
    for a in AXES.values():
        assert a.key in training, a.name
        assert Perturbations().__getattribute__(a.key) == ()  # training perturbs nothing by default
        if a.refereed:  # the referee pushes at step phases, never at clock times
            assert a.key in referee and a.flag in flags, a.name
            assert getattr(Grid(), a.key) == tuple(sorted(set(a.referee)))
        assert a.unit is not None and a.doc


@pytest.mark.parametrize("name", [a.name for a in AXES.values() if a.kind == "value"])
def test_every_value_axis_changes_its_scenario_and_keeps_the_nominal_at_its_nominal_value(name):
    a = AXES[name]
    base = SimConfig().nominal()
    nominal_value = a.nominal(base)
    assert case(base, name, nominal_value).kwargs == base.kwargs  # the nominal value is the nominal scenario
    other = nominal_value + (1.0 if a.unit != "%" else -10.0)
    changed = case(base, name, other)
    assert changed.kwargs != base.kwargs and changed.axis == name and changed.value == other
    assert a.nominal(changed) == pytest.approx(other) or a.unit == "%"  # a change is counted from the nominal


def test_motor_strength_scales_every_motor_limit_and_the_walk_obeys_it():
    base = SimConfig().nominal()
    weak = case(base, "motor_strength", -50.0)
    assert weak.robot.hip_torque_limit == pytest.approx(0.5 * base.robot.hip_torque_limit)
    assert weak.robot.ankle_torque_limit == pytest.approx(0.5 * base.robot.ankle_torque_limit)
    assert weak.label == "motor strength -50 %"
    traj = simulate("walker", **{**weak.kwargs, "duration": 1.0})
    limits = np.array([weak.robot.hip_torque_limit, weak.robot.ankle_torque_limit] * 2)
    assert np.all(np.abs(traj.torque) <= limits + 1e-9)
    full = simulate("walker", **{**base.kwargs, "duration": 1.0})
    assert np.abs(full.torque).max(axis=0)[1] > limits[1]  # the full-strength walk uses more than the weak limit


def test_training_makes_one_episode_per_value_in_registry_order():
    p = Perturbations(pushes=((1.0, 2.0),), slopes=(1.0,), mass_changes=(10.0,), motor_strength_changes=(-20.0,),
                      push_phases=(0.5,), push_impulses=(3.0, -3.0))  # fmt: skip
    episodes = SimConfig(perturbations=p).episodes()
    assert [e.axis for e in episodes] == [None, "timed_push", "slope", "mass", "motor_strength", "push", "push"]
    assert len(p) == len(episodes) - 1
    assert episodes[-1].phase_push == (0.5, -3.0) and episodes[-1].branches


def test_renamed_and_bad_keys_name_the_fix():
    with pytest.raises(BipedError, match=r"perturbations.mass_scales in t is now mass_changes, in percent"):
        Perturbations.from_mapping({"mass_scales": [0.9]}, source="t")
    with pytest.raises(BipedError, match="perturbations.frictions must be > 0, got -1"):
        Perturbations(frictions=(-1.0,))
    with pytest.raises(BipedError, match=r"perturbations.torso_mass_changes is a change in percent, in \(-100, 1000\], got -100"):
        Perturbations(torso_mass_changes=(-100.0,))
