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
from biped.sim.terrain import Terrain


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


# --- the pure parts, by hand ------------------------------------------------------------


def test_a_phase_push_and_a_floor_step_at_a_phase_go_where_their_step_puts_them():
    from biped.sim.axes import combined, edge_x
    from biped.sim.terrain import FLAT_START

    base = SimConfig().nominal()
    robot = base.robot
    assert base.replace(phase_push=(0.25, 3.0)).at_time(2.0, 0.8) == (pytest.approx(2.2), 3.0)  # 2 s + 0.25 x 0.8 s
    assert edge_x(2.0, 0.4, 0.5, robot) == pytest.approx(2.0 + robot.toe_offset + 0.2)
    assert edge_x(-1.0, 0.4, 0.5, robot) == FLAT_START  # never on the start's flat
    stepped = base.replace(floor_step=(0.5, -0.01)).edge_terrain(2.0, 0.4)  # on the plane: a terrain of its own
    assert stepped.floor_steps == ((pytest.approx(2.0 + robot.toe_offset + 0.2), -0.01),)
    rough = case(base, "rough", 0.01, seed=5)
    assert rough.terrain == Terrain(rough_height=0.01, rough_seed=5) and rough.label == "rough 0.01 m seed 5"
    assert case(base, "slope", 2.0).label == "slope +2 degrees"
    pushed = combined(base, {"push": (0.5, 2.0)})
    assert pushed.phase_push == (0.5, 2.0) and pushed.push is None
    with pytest.raises(BipedError, match="an episode holds one push"):
        combined(base, {"push": (0.5, 2.0), "timed_push": (1.0, 2.0)})


def test_scaled_masses_multiply_mass_and_inertia():
    from biped.sim.axes import scaled_masses

    spec = SimConfig().nominal().robot
    heavy = scaled_masses(spec, 1.1, links=("foot", "torso"))
    assert heavy.foot_mass == pytest.approx(1.1 * spec.foot_mass) and heavy.foot_inertia == pytest.approx(1.1 * spec.foot_inertia)
    assert heavy.torso_mass == pytest.approx(1.1 * spec.torso_mass) and heavy.shank_mass == spec.shank_mass


def test_the_registry_lookups_and_the_referees_axes():
    from biped.sim.axes import by_key

    assert by_key("slopes").name == "slope" and by_key("rough_heights").name == "rough"
    with pytest.raises(KeyError):
        by_key("colours")
    assert [a.name for a in AXES.values() if not a.refereed] == ["timed_push"]


def test_each_checks_ends_and_types():
    from biped.sim.axes import check_phases, check_push_step, check_seeds
    from biped.sim.initial import MAX_START_SPEED
    from biped.sim.terrain import MAX_ROUGH_HEIGHT

    assert check_seeds([0, 7], "s") == (0, 7) and check_phases([0.0, 0.5], "p") == (0.0, 0.5) and check_push_step(0, "k") == 0
    for bad in (True, 1.5, -1):
        with pytest.raises(BipedError, match="are seeds, integers >= 0"):
            check_seeds([bad], "s")
        with pytest.raises(BipedError, match="must be an integer >= 0"):
            check_push_step(bad, "k")
    for check in (check_seeds, check_phases):
        for bad in ("1", 5):  # a string or a number, not a list
            with pytest.raises(BipedError, match="must be a list"):
                check(bad, "s")
    with pytest.raises(BipedError, match=r"fractions of a step in \[0, 1\)"):
        check_phases([1.0], "p")
    # the ends each range includes
    assert AXES["start_speed"].check(MAX_START_SPEED, "x") == MAX_START_SPEED
    assert AXES["mass"].check(1000.0, "x") == 1000.0
    assert AXES["rough"].check(0.0, "x") == 0.0 and AXES["rough"].check(MAX_ROUGH_HEIGHT, "x") == MAX_ROUGH_HEIGHT
    for bad in ("ab", [1.0], 5.0):  # a string of two characters is not [time, impulse] either
        with pytest.raises(BipedError, match=r"entries must be \[time_s, impulse_Ns\]"):
            AXES["timed_push"].check(bad, "pushes")


def test_step_at_reads_the_exchange_ticks_of_a_record_by_hand():
    """A record of 300 ticks of 3 ms, the support ankle at 1 mm per tick, exchanges at ticks 100 and 250: step 0
    starts at 0.3 s, lasts 0.45 s, from x = 0.1 m, 0.15 m long; with the next exchange after the last recorded
    tick there is no length to read (None), nor with too few exchanges."""
    from types import SimpleNamespace

    from biped.sim.axes import step_at

    time = np.arange(300) * 0.003
    at = lambda *ts: [SimpleNamespace(time=t) for t in ts]  # noqa: E731
    walk = SimpleNamespace(time=time, support_ankle_x=np.arange(300) * 0.001, exchange_states=at(time[100], time[250]))
    t_k, period, x_k, length = step_at(walk, 0)
    assert (t_k, period) == (time[100], time[250] - time[100]) and period == pytest.approx(0.45)
    assert (x_k, length) == (pytest.approx(0.1), pytest.approx(0.15))
    walk.exchange_states = at(time[100], time[250], time[280])
    assert step_at(walk, 1)[:2] == (time[250], time[280] - time[250])  # the step from exchange 1 to 2
    assert step_at(walk, 2) is None
    walk.exchange_states = at(time[100], time[299] + 0.003)  # the next exchange at the walk's very end
    assert step_at(walk, 0) is None


def test_more_ends_labels_and_a_declaration_twice():
    from biped.sim.axes import axis, combined
    from biped.sim.runtime import MAX_SLOPE_DEG
    from biped.sim.terrain import MAX_STEP

    base = SimConfig().nominal()
    assert combined(base, {"slope": 2.0, "mass": 10.0}).label == "slope +2 degrees, mass +10 %"
    assert combined(base, {"rough": (0.01, 5)}).label == "rough 0.01 m seed 5"
    assert combined(base, {}).label == base.label and combined(base, {"slope": 1.0}, label="mine").label == "mine"
    with pytest.raises(BipedError, match="must be within"):
        AXES["slope"].check(MAX_SLOPE_DEG, "x")  # the limit itself is out
    with pytest.raises(BipedError, match="must be > 0, got 0"):
        AXES["friction"].check(0.0, "x")
    with pytest.raises(BipedError, match="must be a list, got 5"):
        AXES["slope"].values(5)
    assert AXES["floor_step"].check(MAX_STEP, "x") == MAX_STEP and AXES["timed_push"].check([0.0, 2.0], "x") == (0.0, 2.0)
    assert AXES["commanded_speed"].check(0, "x") == 0.0 and AXES["commanded_speed"].check(0.8, "x") == 0.8
    before = dict(AXES)
    try:
        for name, key in (("slope", "colours"), ("colour", "slopes")):  # a name or a key declared twice
            with pytest.raises(ValueError, match="declared twice"):
                axis(name, key=key, unit="-", doc="-", nominal=lambda s: 0.0, check=lambda v, n: v)(lambda s, v: s)
    finally:
        AXES.clear()
        AXES.update(before)


def test_the_referees_held_out_grid_is_the_one_the_shipped_numbers_were_measured_on():
    """The referee's default values, as docs/tutorials/robust.md gives their ranges (pushes +-0.5 ... +-20 N s at
    eighths of the step after exchange 5, slopes -20 ... 20 degrees, start speeds 0.2 ... 1.4 m/s, masses -50 ...
    +100 %, friction 0.1 ... 2) and the 413 walks Grid's size message counts; each axis declares them in the
    order the grid walks them."""
    magnitudes = (0.5, 1.0, 1.5, 2.0, 3.0, 3.5, 4.0, 5.0, 6.0, 8.0, 10.0, 12.0, 15.0, 20.0)
    slopes = (0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 15.0, 20.0)
    masses = (-50.0, -40.0, -30.0, -20.0, -10.0, -5.0, 0.0, 5.0) + tuple(10.0 * k for k in range(1, 11))
    grid = Grid()
    assert grid.push_impulses == tuple(-m for m in reversed(magnitudes)) + magnitudes
    assert grid.slopes == tuple(-s for s in reversed(slopes)) + (0.0,) + slopes
    assert grid.start_speeds == (0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.75, 0.8, 0.9, 1.0, 1.1, 1.2, 1.4)
    assert grid.mass_changes == grid.torso_mass_changes == masses
    assert grid.frictions == (0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.5, 0.6, 0.8, 1.0, 1.2, 1.5, 2.0)
    assert grid.motor_strength_changes == (-60.0, -50.0, -40.0, -30.0, -20.0, -10.0, 0.0)
    assert grid.floor_steps == (-0.05, -0.04, -0.03, -0.02, -0.01, 0.005, 0.01, 0.015, 0.02, 0.03)
    assert grid.rough_heights == (0.005, 0.01, 0.015, 0.02) and grid.rough_seeds == (101, 102, 103)
    assert grid.push_phases == tuple(k / 8 for k in range(8)) and grid.push_step == 5
    assert grid.size == 413
    for a in AXES.values():
        if a.refereed:
            assert tuple(a.referee) == getattr(grid, a.key), a.name


def test_a_scenario_branches_for_a_push_or_a_floor_step_at_a_phase_only_and_is_read_only():
    base = SimConfig().nominal()
    assert not base.branches and base.phase is None and base.impulse is None
    assert not base.replace(push=(1.0, 2.0), slope_deg=2.0).branches  # a clock-time push starts from the start
    pushed = base.replace(phase_push=(0.25, 3.0))
    assert pushed.branches and (pushed.phase, pushed.impulse) == (0.25, 3.0)
    stepped = base.replace(floor_step=(0.5, -0.01))
    assert stepped.branches and (stepped.phase, stepped.impulse) == (0.5, None)
    with pytest.raises(dataclasses.FrozenInstanceError):
        base.duration = 1.0  # a case is a new scenario (replace); the nominal one every case comes from stays
