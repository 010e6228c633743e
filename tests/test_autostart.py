import json
import math

import numpy as np
import pytest

import biped.evaluate.objective as objective_module
from _cli import assert_one_line_error, run_main
from biped.control.gains import NAMES, load_gains
from biped.errors import BipedError
from biped.experiments.autostart import (
    MIN_STEP_LENGTH,
    RANGES,
    StartNotFound,
    find_start,
    forward_steps,
    rank_key,
    sample_gains,
)
from biped.experiments.journal import Journal
from biped.sim.config import EpisodeConfig, SimConfig
from _journals import journal_rows

SHORT = SimConfig(episode=EpisodeConfig(duration=1.5))  # 3 steps fit in 1.5 s (p0 walks 4)
SHORT_TOML = "[episode]\nduration = 1.5\n[learn]\nexecutor = 'serial'\nmax_evals = 6\n"


def test_one_documented_range_per_gain_in_table_ii_order():
    assert tuple(r.name for r in RANGES) == NAMES
    for r in RANGES:
        assert r.low < r.high and r.unit and len(r.reason) > 20, r
        assert not r.log or r.low > 0, r
    # the gains are sampled in log space, the two angle setpoints linearly
    assert {r.name for r in RANGES if not r.log} == {"theta_sp2", "theta_sp3"}


def test_samples_lie_in_their_ranges_and_do_not_depend_on_the_batching():
    x = sample_gains(np.random.default_rng(3), 500)
    assert x.shape == (500, 13)
    for j, r in enumerate(RANGES):
        assert r.low <= x[:, j].min() and x[:, j].max() < r.high
        if r.log:  # log-uniform: the median sits near the geometric mean
            assert abs(np.log(np.median(x[:, j])) - 0.5 * (math.log(r.low) + math.log(r.high))) < 0.25 * math.log(r.high / r.low)
    rng = np.random.default_rng(3)
    batched = np.vstack([sample_gains(rng, 16) for _ in range(4)])
    assert np.array_equal(batched, x[:64])


def test_forward_steps_do_not_count_stepping_in_place_or_backwards():
    def s(steps, distance, balance=1.0):
        return {"steps": steps, "distance_m": distance, "balance_time_s": balance}

    assert forward_steps(s(4, 1.0)) == 4
    assert forward_steps(s(5, 0.106)) == 2  # 5 shuffles over 10.6 cm count as two steps
    assert forward_steps(s(3, 3 * MIN_STEP_LENGTH)) == 3
    assert forward_steps(s(3, -0.04)) == 0
    # min_steps reached first, then the balance time, then the steps, then the distance
    assert rank_key(s(3, 1.0, 5.5), 3) > rank_key(s(12, 4.0, 3.0), 3) > rank_key(s(2, 1.0, 5.5), 3)
    assert rank_key(s(6, 2.0, 5.5), 3) > rank_key(s(4, 2.0, 5.5), 3)


@pytest.mark.slow
def test_find_start_walks_min_steps_and_is_reproducible_by_seed(simulations):
    gains, report = find_start(seed=0, sim=SHORT, executor="serial")
    assert report.found and forward_steps(report.summary) >= 3
    assert report.evaluations == report.simulated == simulations["n"] and report.evaluations % report.batch == 0
    assert report.gains == gains and report.min_steps == 3
    assert "found after" in report.describe()
    again, report_again = find_start(seed=0, sim=SHORT, executor="serial")
    assert again == gains and report_again == report
    other, _ = find_start(seed=1, sim=SHORT, executor="serial")
    assert other != gains
    # the sample the report names is the gains found, and it walks as reported
    record = objective_module.GaitObjective(sim=SHORT)(gains.to_vector())
    assert record["summary"]["steps"] == report.summary["steps"]


@pytest.mark.slow
def test_the_result_does_not_depend_on_the_executor():
    serial = find_start(seed=2, sim=SHORT, executor="serial")
    pooled = find_start(seed=2, sim=SHORT, executor="process", workers=2)
    assert serial == pooled


@pytest.mark.slow
def test_a_journaled_search_replays_without_simulating(tmp_path, simulations):
    path = tmp_path / "autostart.sqlite"
    with Journal(path) as journal:
        first = find_start(seed=4, sim=SHORT, executor="serial", journal=journal)
    simulated = simulations["n"]
    assert journal_rows(path) == first[1].evaluations == simulated
    with Journal(path) as journal:
        second = find_start(seed=4, sim=SHORT, executor="serial", journal=journal)
    assert simulations["n"] == simulated and second[0] == first[0] and second[1].simulated == 0
    with Journal(path) as journal, pytest.raises(BipedError, match="other settings"):
        find_start(seed=5, sim=SHORT, executor="serial", journal=journal)


@pytest.mark.slow
def test_a_spent_budget_raises_with_the_best_found():
    with pytest.raises(StartNotFound) as info:
        find_start(seed=0, sim=SHORT, executor="serial", min_steps=40, budget=20, batch=8)
    exc = info.value
    assert isinstance(exc, BipedError) and "\n" not in str(exc)
    assert "found no gains walking 40 steps in 20 samples (seed 0)" in str(exc)
    assert not exc.report.found and exc.report.evaluations == 20 and 0 <= exc.report.index < 20


@pytest.mark.slow
@pytest.mark.parametrize(
    "kwargs, fragment",
    [({"seed": -1}, "seed must be an integer >= 0"), ({"seed": 0, "budget": 0}, "budget must be"),
     ({"seed": 0, "min_steps": 0}, "min_steps must be"), ({"seed": 0, "ranges": RANGES[:-1]}, "one range per gain")],
)  # fmt: skip
def test_bad_search_settings(kwargs, fragment):
    with pytest.raises(BipedError, match=fragment):
        find_start(sim=SHORT, executor="serial", **kwargs)


@pytest.mark.slow
def test_learn_start_auto_records_the_start_and_resumes_it(tmp_path, capfd):
    cfg = tmp_path / "short.toml"
    cfg.write_text(SHORT_TOML)
    out = tmp_path / "run"
    proc = run_main(capfd, "learn", "--config", cfg, "--start", "auto", "--seed", "3", "--out", out, "--no-render", "--quiet")
    assert proc.returncode == 0, proc.stderr
    best = json.loads((out / "best.json").read_text())
    expected, report = find_start(seed=3, sim=SHORT, executor="serial")
    assert load_gains(out / "best.json") is not None
    assert best["start"]["gains"] == expected.to_dict()
    assert json.loads((out / "autostart.json").read_text())["gains"] == expected.to_dict()
    assert 'start = "auto"' in (out / "config.toml").read_text()
    searched = journal_rows(out / "autostart.sqlite")
    assert searched == report.evaluations

    proc = run_main(capfd, "learn", "--resume", out, "--no-render")
    assert proc.returncode == 0, proc.stderr
    assert "(0 simulated now" in proc.stdout and "auto start: found after" in proc.stderr
    assert json.loads((out / "best.json").read_text()) == best
    assert journal_rows(out / "autostart.sqlite") == searched

    # a second run into the same folder is refused before searching
    proc = run_main(capfd, "learn", "--config", cfg, "--start", "auto", "--out", out, "--quiet", "--no-render")
    assert_one_line_error(proc, "already holds a learning run")


@pytest.mark.slow
def test_learn_table_start_auto(tmp_path, capfd):
    cfg = tmp_path / "auto.toml"
    cfg.write_text(SHORT_TOML + "start = 'auto'\n")
    out = tmp_path / "run"
    proc = run_main(capfd, "learn", "--config", cfg, "--out", out, "--no-render", "--quiet")
    assert proc.returncode == 0, proc.stderr
    expected, _ = find_start(seed=0, sim=SHORT, executor="serial")
    assert json.loads((out / "best.json").read_text())["start"]["gains"] == expected.to_dict()
