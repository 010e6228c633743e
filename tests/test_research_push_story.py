"""research/push_story.py: the referee's push time, and what an early push does to upright's swing (its notes)."""

import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]
sys.path.insert(0, str(ROOT / "research"))
import push_story  # noqa: E402  (research/push_story.py)


def test_the_push_time_is_the_referees():
    """The referee's phase-0.125 push time of upright (its document, docs/results/upright.json's grid): step_at's."""
    from biped.sim.axes import step_at
    from biped.sim.simulate import simulate

    t_k, period, _, _ = step_at(simulate("upright", duration=8.0), 5)
    assert push_story.push_time("upright", 0.125) == pytest.approx(t_k + 0.125 * period, abs=1e-12)
    assert push_story.push_time("upright", 0.0) == t_k


def test_pushed_forward_early_upright_lands_its_swing_foot_with_the_knee_bent(capsys):
    """+1 N s at phase 0.125: the pushed step is shorter and ends with the knee bent (0.50 rad); unpushed, 0."""
    push_story.main(["upright", "0.125", "1.0", "--json"])
    out = json.loads(capsys.readouterr().out)
    t = out["push_time_s"]
    unpushed = next(s for s in out["unpushed"]["steps"] if s["start_s"] <= t < s["start_s"] + s["duration_s"])
    pushed = next(s for s in out["pushed"]["steps"] if s["start_s"] <= t < s["start_s"] + s["duration_s"])
    assert unpushed["touchdown_knee_rad"] == pytest.approx(0.0, abs=1e-3) and not out["unpushed"]["fell"]
    assert pushed["touchdown_knee_rad"] > 0.4 and pushed["length_m"] < unpushed["length_m"] - 0.1
    assert pushed["hip_at_limit"] == 0.0  # not saturation
    assert out["pushed"]["fell"]
