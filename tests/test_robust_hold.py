"""robust-hold (issue 17, target 3): robust-floor-start re-learned with the loading ankle and the knee hold on.

docs/explanation/research/swing_timing.md section 10: robust-floor-start falls to -3.5 N s early in the step
(phases 0 to 1/4 of step 5, the referee's pushes), a stall in which the support leg does not get over its foot
and the passive support knee folds; with both laws on and re-learned against those pushes the set survives
them at every phase, and keeps robust-floor-start's starts and floor steps.
"""

import pytest

from biped.control.gains import load_gain_set
from biped.experiments.robustness import Grid, robustness
from biped.sim.axes import AXES

_OFF = {a.key: () for a in AXES.values() if a.refereed}


def _survived(name, **axes):
    grid = Grid(**{**_OFF, **axes})
    return [case["survived"] for case in robustness(name, grid=grid, executor="serial").to_dict()["cases"]]


def test_it_carries_both_laws_with_their_learned_gains():
    controller = load_gain_set("robust-hold").settings["controller"]
    assert controller["loading_ankle"] == "stance-rate" and controller["knee_hold"] == "support"
    assert controller["loading_ankle_gain"] != 20.0 and controller["knee_hold_gain"] != 20.0  # learned from 20
    base = load_gain_set("robust-floor-start").settings["controller"]
    assert {k: controller[k] for k in base if k.startswith(("retraction", "start_phase"))} == {
        k: v for k, v in base.items() if k.startswith(("retraction", "start_phase"))}  # fmt: skip


@pytest.mark.slow
def test_it_survives_the_early_backward_push_robust_floor_start_falls_to():
    phases = (0.0, 0.125, 0.25)
    assert all(_survived("robust-hold", push_impulses=(-3.5,), push_phases=phases))
    assert not all(_survived("robust-floor-start", push_impulses=(-3.5,), push_phases=phases))


@pytest.mark.slow
def test_it_keeps_the_fast_start_and_the_floor_steps():
    assert all(_survived("robust-hold", start_speeds=(0.3, 1.2)))
    assert all(_survived("robust-hold", floor_steps=(-0.03, 0.015), push_phases=(0.0, 0.375, 0.75)))
