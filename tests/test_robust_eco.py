"""robust-eco (issue 17, target 2 with targets 4 and 5): robust re-learned for the cost of transport.

docs/explanation/research/eco.md section 6: from the shipped robust, with the swing-foot clearance and the
support ankle's CoP bound at 75 % of the sole's levers, the cost of transport weighted up against a speed
floor of 0.665 m/s over a 60 s nominal walk, on robust's 48 training episodes.  The set walks 60 s at
>= 0.65 m/s with a cost of transport <= 0.30 (robust: 0.328) and keeps robust's starts and floor steps;
it pays with the backward push early in the step (-2 N s at every phase, robust -3.5).
"""

import pytest

from biped.control.gains import load_gain_set
from biped.experiments.robustness import Grid, robustness
from biped.sim.axes import AXES
from biped.sim.simulate import simulate

_OFF = {a.key: () for a in AXES.values() if a.refereed}


def _survived(name, **axes):
    grid = Grid(**{**_OFF, **axes})
    return [case["survived"] for case in robustness(name, grid=grid, executor="serial").to_dict()["cases"]]


def test_it_is_robust_with_the_clearance_and_the_tighter_ankle_bound():
    controller, base = (load_gain_set(name).settings["controller"] for name in ("robust-eco", "robust"))
    assert controller["push_off_end"] == "toe-off" and controller["swing_foot_pitch"] == -0.05
    assert controller["cop_margin"] == 0.75 and base.get("cop_margin", 0.8) == 0.8
    same = ("retraction", "start_phase", "loading_ankle_ref", "knee_hold_threshold", "balance_feedback")
    assert {k: v for k, v in controller.items() if k.startswith(same)} == {k: v for k, v in base.items() if k.startswith(same)}


@pytest.mark.slow
def test_its_60_s_walk_meets_target_2_where_robusts_does_not():
    eco, robust = (simulate(name, duration=60.0).summary for name in ("robust-eco", "robust"))
    assert not eco["fell"] and eco["mean_speed_mps"] >= 0.65 and eco["cost_of_transport"] <= 0.30
    assert not eco["joints_out_of_range"]
    assert not robust["fell"] and robust["cost_of_transport"] > 0.32


@pytest.mark.slow
def test_it_keeps_the_fast_and_slow_starts_and_the_floor_steps():
    assert all(_survived("robust-eco", start_speeds=(0.3, 1.2)))
    assert all(_survived("robust-eco", floor_steps=(-0.03, 0.015), push_phases=(0.0, 0.375, 0.75)))
