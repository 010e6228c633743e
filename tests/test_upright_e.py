"""upright-e (issue 17, target 1): what held the upright chain near 0.19 rad was its start, not its gait.

docs/explanation/research/upright.md section 5: upright-d's gains walk on with a torso setpoint far
below their learned 0.179 rad once the walk is under way, but from the default 0.75 m/s start a
setpoint below about 0.14 rad falls in the first step; the start phase leaning the torso forward for
the walk's first 0.8 s (upright-e-start) lets them start, and upright-e is that start learned
(upright-f: upright-e learned again with smaller pushes and the floor steps).
"""

import pytest

from biped.control.gains import load_gains
from biped.sim.simulate import simulate


def test_upright_d_walks_on_with_a_low_torso_setpoint_once_under_way():
    gains = load_gains("upright-d")
    under_way = simulate(gains, duration=6.0, record="fitness").exchange_states[5]
    low = simulate(gains.replace(theta_sp3=0.05), duration=20.0, start=under_way).summary
    assert not low["fell"] and low["balance_time_s"] == pytest.approx(20.0)
    assert low["mean_abs_torso_pitch_rad"] < 0.15 < simulate(gains, duration=20.0).summary["mean_abs_torso_pitch_rad"]


def test_from_the_default_start_a_low_setpoint_falls_in_the_first_step_without_the_start_phase():
    start = load_gains("upright-e-start")
    assert start.theta_sp3 == 0.05 and start.settings["controller"]["start_phase"] == "speed"
    settings = {**start.settings, "controller": {**start.settings["controller"], "start_phase": "off"}}
    without = simulate(start.replace(settings=settings), duration=5.5).summary
    assert without["fell"] and without["balance_time_s"] < 1.0  # measured 0.7-0.9 s for 0.05-0.13 rad
    with_it = simulate(start, duration=5.5).summary
    assert not with_it["fell"] and with_it["balance_time_s"] == pytest.approx(5.5)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["upright-e", "upright-f"])
def test_upright_e_and_f_walk_a_minute_with_their_torso_within_the_target(name):
    summary = simulate(name, duration=60.0).summary
    assert not summary["fell"] and summary["balance_time_s"] == pytest.approx(60.0)
    assert summary["mean_abs_torso_pitch_rad"] <= 0.15  # issue 17, target 1
    assert summary["mean_speed_mps"] >= 0.6 and summary["joints_out_of_range"] == []
