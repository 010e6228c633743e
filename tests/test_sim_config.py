"""biped.sim.config: what one evaluation may ask for, checked when the tables are read."""

import time

import pytest

from biped.errors import BipedError
from biped.sim.config import MAX_EPISODES, Perturbations, SimConfig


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
