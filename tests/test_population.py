"""The population methods (biped/optimize/population.py) by hand: batch and population sizes, restarts, counts."""

from __future__ import annotations

import numpy as np
import pytest

from _objectives import Recorder
from biped.errors import BipedError
from biped.optimize import minimize
from biped.optimize.population import RandomSearch, RandomSearchParams


def sphere(v):
    return float(np.sum((np.asarray(v) - 0.3) ** 2))


@pytest.mark.parametrize("batch, sizes", [(None, [1, 10, 10, 4]), (1, [1, 1, 1, 1])])
def test_random_search_asks_its_batch_after_x0(batch, sizes):
    """The default batch is 10 points per ask, and a batch of 1 (one point at a time) is allowed."""
    fun = Recorder(sphere)
    options = {} if batch is None else {"batch": batch}
    result = minimize(fun, np.zeros(3), method="random", max_evals=sum(sizes), seed=0, fmap=fun.fmap, options=options)
    assert fun.batches == sizes and result.nit == len(sizes) - 1
    with pytest.raises(BipedError, match="batch"):
        RandomSearchParams(batch=0)


def test_random_search_counts_a_generation_per_batch_and_stops_at_its_budget():
    search = RandomSearch(np.zeros(2), np.random.default_rng(0), max_evals=7, params=RandomSearchParams(batch=3))
    told = 0
    while not search.stop():
        points = search.ask()
        search.tell(points, [sphere(p) for p in points])
        told += len(points)
    assert told == 7 and search.nit == 2 and [(g.iteration, g.nfev) for g in search.trace] == [(1, 4), (2, 7)]
    assert search.message == "random search used its budget of 7 evaluations"



def test_bipop_restarts_draw_small_populations_and_steps_within_their_ranges(monkeypatch):
    """BIPOP (Hansen 2009): after the first large restart, each restart whose regime has spent less is small, with
    popsize0 (n_large / popsize0)^(u^2) points, in [popsize0, n_large / 2], and a step of sigma0 10^(-2u), in
    (sigma0 / 100, sigma0]; a large one doubles the population.  A flat function stops each strategy at once."""
    from biped.optimize.population import CMA

    starts, start = [], CMA._start

    def recorded(self, mean, sigma, popsize):
        starts.append((self._regime, sigma, popsize, self._popsize0 * 2**self._large))
        start(self, mean, sigma, popsize)

    monkeypatch.setattr(CMA, "_start", recorded)
    flat = lambda v: float(np.sum(np.asarray(v) ** 2) > 100)  # noqa: E731
    result = minimize(flat, np.zeros(4), method="cma", max_evals=5000, seed=0, options={"restarts": 8, "bipop": True})
    assert result.message.startswith("CMA-ES stopped after 8 restarts") and len(starts) == 9
    popsize0 = 4 + int(3 * np.log(4))  # pycma's default for n = 4: 8
    assert starts[0] == ("large", 0.2, None, popsize0) and starts[1] == ("large", 0.2, 2 * popsize0, 2 * popsize0)
    small = [(sigma, popsize, large) for regime, sigma, popsize, large in starts if regime == "small"]
    assert len(small) >= 4 and {large for *_, large in small} == {2 * popsize0, 4 * popsize0}
    assert all(0.2 / 100 < sigma <= 0.2 and popsize0 <= popsize <= large / 2 for sigma, popsize, large in small)
    assert max(popsize for _, popsize, _ in small) > popsize0  # u > 0 grows it once n_large / popsize0 > 2
