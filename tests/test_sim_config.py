"""biped.sim.config: what one evaluation may ask for, checked when the tables are read."""

import dataclasses
import time

import pytest

from biped.errors import BipedError
from biped.sim.config import MAX_EPISODES, EpisodeConfig, Perturbations, SimConfig


def _impulses(n):
    return tuple(0.1 + 0.001 * i for i in range(n))


def test_a_million_episodes_per_evaluation_is_refused_at_once():
    """1000 push impulses at 1000 phases: biped model listed the million walks for a minute, then said nothing."""
    started = time.perf_counter()
    with pytest.raises(BipedError, match=r"\[perturbations\] makes 1,000,001 episodes per evaluation .* more than the 1,000 "):
        SimConfig.from_mapping({"perturbations": {"push_impulses": list(_impulses(1000)),
                                                  "push_phases": [i / 1000 for i in range(1000)]}}, source="big.toml")
    assert time.perf_counter() - started < 5.0


def test_up_to_1000_episodes_are_kept():
    p = Perturbations(push_impulses=_impulses(333), push_phases=(0.0, 0.25, 0.5))  # 999 perturbed and the nominal one
    assert len(p) + 1 == MAX_EPISODES
    with pytest.raises(BipedError, match="makes 1,001 episodes per evaluation"):
        Perturbations(push_impulses=_impulses(333), push_phases=(0.0, 0.25, 0.5), slopes=(1.0,))


def test_the_episode_push_is_time_then_impulse_each_checked_under_its_name():
    assert EpisodeConfig(push=[1.0, 2.5]).push == (1.0, 2.5)
    assert EpisodeConfig(push=(0.5, -3.0)).to_dict()["push"] == [0.5, -3.0]
    with pytest.raises(BipedError, match="episode.push time"):
        EpisodeConfig(push=["soon", 2.5])
    with pytest.raises(BipedError, match="episode.push impulse"):
        EpisodeConfig(push=[1.0, "hard"])


@pytest.mark.parametrize("table, field, value", [(EpisodeConfig, "duration", -1.0), (Perturbations, "cvar_alpha", 7.0)])
def test_a_checked_table_cannot_be_changed_after_its_checks(table, field, value):
    """The tables are checked once, when built; an assignment afterwards would skip the checks."""
    t = table()
    with pytest.raises(dataclasses.FrozenInstanceError):
        setattr(t, field, value)
    assert hash(t) == hash(table())


def test_cvar_alpha_is_a_fraction_in_0_excluded_to_1_included():
    assert Perturbations(combine="cvar", cvar_alpha=1.0).cvar_alpha == 1.0  # the mean of every episode
    for bad in (0.0, -0.25, 1.5):
        with pytest.raises(BipedError, match=rf"cvar_alpha must be in \(0, 1\] .*got {bad}"):
            Perturbations(combine="cvar", cvar_alpha=bad)


def test_a_bad_config_value_under_sound_gain_settings_is_the_configs_own_error():
    """The gain set's tables are each sound alone: the error is the config's, as it was raised."""
    with pytest.raises(BipedError, match=r"episode.duration must be > 0"):
        SimConfig.from_mapping({"episode": {"duration": -1.0}}, gains="robust", source="mine.toml")


def test_the_scored_time_and_the_extra_time_add_up_in_every_episode():
    sim = SimConfig(perturbations=Perturbations(slopes=(1.0,), perturbed_duration=3.0))
    assert sim.nominal().duration == 5.5  # no extra unless asked
    assert [e.duration for e in sim.episodes()] == [5.5, 3.0]
    assert [e.duration for e in sim.episodes(extra=0.5)] == [6.0, 3.5]
