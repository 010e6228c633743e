"""research/cruise.py joints: which joint leaves its range, where in the step, and that the tracking is not why."""

import sys
from pathlib import Path

import pytest

RESEARCH = Path(__file__).parents[1] / "research"
sys.path.insert(0, str(RESEARCH))

import cruise  # noqa: E402  (research/cruise.py)

from biped.control.config import ControllerConfig  # noqa: E402
from biped.control.gains import load_gain_set  # noqa: E402
from biped.sim.simulate import simulate  # noqa: E402


@pytest.mark.slow
def test_cruise_ankles_leave_their_range_in_early_swing_with_or_without_tracking():
    """At 0.8 m/s cruise's ankles plantarflex past 0.7 rad in the leg that has just pushed off, early in its
    swing; the report names the joints the walk's summary names, and without the speed tracking the same ones."""
    tracked = cruise.joints("cruise", [0.8], {})["0.8"]
    untracked = cruise.joints("cruise", [0.8], {"speed_ki": 0.0})["0.8"]
    gs = load_gain_set("cruise")
    walk = simulate(gs.gains, duration=cruise.WALK,
                    controller=ControllerConfig.from_mapping({**gs.settings["controller"], "speed": 0.8}))  # fmt: skip
    assert sorted(tracked["joints"]) == sorted(walk.summary["joints_out_of_range"]) == ["ankle_left", "ankle_right"]
    assert sorted(untracked["joints"]) == ["ankle_left", "ankle_right"]
    for row in (*tracked["joints"].values(), *untracked["joints"].values()):
        assert row["max_rad"] > row["range_rad"][1] + 0.02  # plantarflexion past the range and its tolerance
        assert row["in_stance_fraction"] == 0.0  # the swing leg
        assert 0.0 < row["step_phase"][0] <= row["step_phase"][1] < 0.5  # the first half of the step
