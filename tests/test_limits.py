"""How many ticks an episode has, and what one may cost (biped/sim/limits.py)."""

from __future__ import annotations

import numpy as np
import pytest

from biped.errors import BipedError
from biped.sim import limits
from biped.sim.simulate import simulate

TS = 0.003  # s, the paper's control period, ControllerConfig's default


@pytest.mark.parametrize("duration", [5.5, 20.0, 2.0, 1.0, 0.0045, 0.003])
def test_an_episode_runs_round_duration_over_ts_ticks_and_ends_within_half_a_tick(duration):
    traj = simulate("walker", duration=duration)
    assert not traj.summary["fell"]
    n = limits.episode_ticks(duration, TS)
    assert n == int(duration / TS + 0.5 + 1e-9)  # the nearest whole number of ticks, halves up
    assert len(traj.time) == n  # one row per tick, each the state before the controller acts
    np.testing.assert_allclose(traj.time, TS * np.arange(n), rtol=0, atol=1e-9)
    assert traj.final_state.time == pytest.approx(n * TS, abs=1e-9)  # the episode ends after its last tick
    assert abs(traj.final_state.time - duration) <= TS / 2 + 1e-9
    assert traj.summary["balance_time_s"] == duration  # T_b of a walk that does not fall: the duration asked for


@pytest.mark.parametrize("duration, ticks", [(0.0075, 3), (0.0045, 2), (0.0105, 4), (0.0074, 2), (0.0076, 3),
                                             (1.5, 500), (5.5, 1833), (0.003, 1)])  # fmt: skip
def test_ticks_round_halves_up_not_to_even(duration, ticks):
    """Issue 19 item 18: 0.0075 s at 3 ms (2.5 ticks) simulated 2 ticks, as Python's round() does."""
    assert limits.episode_ticks(duration, TS) == ticks
    assert limits.simulated_duration(duration, TS) == pytest.approx(ticks * TS, abs=1e-12)
    traj = simulate("walker", duration=duration)
    assert len(traj.time) == ticks
    assert traj.final_state.time == pytest.approx(ticks * TS, abs=1e-9)


def test_the_papers_episode_is_1833_ticks_ending_at_5_499_s():
    """The rule as the README's departures state it, for the paper's T_e = 5.5 s."""
    traj = simulate("walker")
    assert len(traj.time) == 1833 and limits.episode_ticks(5.5, TS) == 1833
    assert traj.time[-1] == pytest.approx(5.496) and traj.final_state.time == pytest.approx(5.499)
    assert limits.episode_end(5.5, TS) == pytest.approx(5.499)
    assert traj.summary["balance_time_s"] == 5.5


def test_a_restart_counts_its_ticks_from_its_start():
    first = simulate("walker", duration=2.0)
    rest = simulate("walker", duration=2.0, start=first.final_state)
    assert len(rest.time) == round(2.0 / TS)
    assert rest.time[0] == first.final_state.time
    assert rest.final_state.time == pytest.approx(first.final_state.time + round(2.0 / TS) * TS)


@pytest.mark.parametrize(
    "duration, period, timestep, fragment",
    [
        (1e9, TS, 1e-3, "more than the 600 s"),
        (limits.MAX_DURATION + 1, TS, 1e-3, "simulate a longer walk in pieces"),
        (1e-9, TS, 1e-3, "shorter than one control period"),
        (0.0, TS, 1e-3, "must be > 0"),
        (float("inf"), TS, 1e-3, "must be finite"),
        (300.0, 1e-3, 1e-3, "300,000 control ticks, more than the 200,000"),
        (5.5, TS, 1e-7, "55,000,000 physics steps"),
    ],
)
def test_check_episode_refuses_what_cannot_finish(duration, period, timestep, fragment):
    with pytest.raises(BipedError, match=fragment):
        limits.check_episode(duration, control_period=period, timestep=timestep)


def test_the_longest_episode_is_allowed_with_the_defaults():
    assert limits.check_episode(limits.MAX_DURATION, control_period=TS, timestep=1e-3) == limits.MAX_TICKS


def test_the_longest_episode_at_a_tenth_of_the_timestep_is_the_most_physics_steps_allowed():
    """MAX_PHYSICS_STEPS is MAX_DURATION at 0.1 ms (600 / 1e-4 = 6,000,000 exactly): that episode is allowed."""
    assert limits.check_episode(limits.MAX_DURATION, control_period=TS, timestep=1e-4) == limits.MAX_TICKS
    assert (limits._count(999_999_999_999), limits._count(1e12)) == ("999,999,999,999", "1e+12")  # digits up to 1e12


def test_one_physics_step_past_the_most_is_refused():
    """Durations of exactly 6,000,000 and 6,000,001 steps of 2**-20 s (binary fractions: no rounding)."""
    h = 2.0**-20
    assert limits.check_episode(limits.MAX_PHYSICS_STEPS * h, control_period=TS, timestep=h) == 1907
    with pytest.raises(BipedError, match="is 6,000,001 physics steps, more than the 6,000,000 one episode may take"):
        limits.check_episode((limits.MAX_PHYSICS_STEPS + 1) * h, control_period=TS, timestep=h)


def test_a_push_tick_counts_from_the_episodes_start_0_by_default():
    assert limits.push_tick(0.5, control_period=TS) == 166  # 166.7 ticks into a fresh episode
    assert limits.push_tick(0.0, control_period=TS) == 0 and limits.push_tick(TS, control_period=TS) == 1


def test_push_times_outside_the_episode():
    limits.check_push_time(5.496, duration=5.5, control_period=TS)  # the last tick
    limits.check_push_time(0.0, duration=5.5, control_period=TS)  # the first tick
    limits.check_push_time(2.0, duration=5.5, control_period=TS, start=2.0)  # a restart's first tick
    assert limits.push_tick(10.5, control_period=TS, start=10.0) == 166  # 0.5 s into a restart: 166.7 ticks
    with pytest.raises(BipedError, match=r"after the episode ends \(5.499 s"):
        limits.check_push_time(5.5, duration=5.5, control_period=TS)
    with pytest.raises(BipedError, match=r"before the episode starts \(2 s\)"):
        limits.check_push_time(1.0, duration=5.5, control_period=TS, start=2.0)


def test_push_impulses_are_bounded_everywhere_they_enter():
    from biped.experiments.robustness import Grid
    from biped.sim.config import Perturbations

    assert limits.check_push_impulse(-limits.MAX_PUSH_IMPULSE) == -1000.0
    with pytest.raises(BipedError, match=r"push impulse must be within \+-1000 N s.*got 1e\+308"):
        simulate("walker", duration=0.3, push=(0.1, 1e308))
    with pytest.raises(BipedError, match="within"):
        Perturbations(push_phases=(0.5,), push_impulses=(2.0, -5000.0))
    with pytest.raises(BipedError, match="within"):
        Perturbations(pushes=((1.0, 1001.0),))
    with pytest.raises(BipedError, match="within"):
        Grid(push_impulses=(1e6,))
    summary = simulate("walker", duration=1.0, push=(0.2, limits.MAX_PUSH_IMPULSE)).summary  # the bound itself: a fall
    assert summary["fell"] and all(np.isfinite(v) for v in summary["energy_audit"].values() if isinstance(v, float))
