"""Optuna's samplers as registered methods (biped/optimize/optuna_methods.py): the loop's contract, at
budgets a GP fit per ask allows, and ``biped learn --optimizer optuna-gp`` with its resume."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

from _cli import assert_one_line_error, run_cli
from _journals import journal_rows, learn_killed_after
from _objectives import Recorder
from biped.errors import BipedError
from biped.optimize import METHODS, minimize
from biped.optimize.methods import make_optimizer
from biped.optimize.optuna_methods import INSTALL

pytest.importorskip("optuna", reason=f"the bo extra is not installed ({INSTALL})")
pytest.importorskip("torch", reason=f"the bo extra is not installed ({INSTALL})")

OPTUNA = ["optuna-gp", "optuna-tpe"]
X0 = np.array([1.0, -0.5, 0.8, 1.2])
FAST = {"n_startup_trials": 4}  # the GP from its 5th evaluation on: every test below fits it


def sphere(v):
    return float(np.sum((np.asarray(v) - 0.3) ** 2))


def same_history(a, b) -> bool:
    return len(a.history) == len(b.history) and all(
        np.array_equal(xa, xb) and fa == fb for (xa, fa), (xb, fb) in zip(a.history, b.history)
    )


@pytest.mark.parametrize("method", OPTUNA)
def test_x0_first_budget_exact_and_every_point_in_the_box(method):
    fun = Recorder(sphere)
    result = minimize(fun, X0, method=method, max_evals=8, seed=1, options={**FAST, "spread": 0.5})
    assert result.method == method and result.history[0][0].tobytes() == X0.tobytes()  # x0 itself, bit for bit
    assert result.nfev == len(fun.points) == len(set(fun.points)) == 8  # never more, nothing twice
    assert not result.success and result.message.startswith("max_evals=8")
    points = np.array([x for x, _ in result.history])
    assert np.all(np.abs(points - X0) <= 0.5)  # the box x0 +- spread
    assert result.fun == min(f for _, f in result.history) < sphere(X0)


@pytest.mark.parametrize("method", [pytest.param("optuna-gp", marks=pytest.mark.slow), "optuna-tpe"])
def test_the_seed_alone_decides_the_history(method):
    a = minimize(sphere, X0, method=method, max_evals=7, seed=3, options=FAST)  # three points from the model
    b = minimize(sphere, X0, method=method, max_evals=7, seed=3, options=FAST)
    c = minimize(sphere, X0, method=method, max_evals=7, seed=np.random.default_rng(3), options=FAST)
    d = minimize(sphere, X0, method=method, max_evals=7, seed=4, options=FAST)
    assert same_history(a, b) and same_history(a, c) and not same_history(a, d)
    assert (a.nit, a.message) == (b.nit, b.message)


def test_nan_is_told_as_infinity_and_the_gp_goes_on():
    def fun(v):
        return float("nan") if v[0] > 1.0 else sphere(v)  # half the box fails

    result = minimize(fun, X0, method="optuna-gp", max_evals=8, seed=0, options=FAST)
    values = [f for _, f in result.history]
    assert np.inf in values and not np.any(np.isnan(values))
    assert np.isfinite(result.fun) and result.nfev == 8


def test_a_batch_is_handed_to_fmap_whole_and_the_last_one_sized_to_the_budget():
    fun = Recorder(sphere)
    result = minimize(fun, X0, method="optuna-gp", max_evals=10, seed=2, fmap=fun.fmap,
                      options={**FAST, "batch": 4})  # fmt: skip
    assert fun.batches == [1, 4, 4, 1]  # x0 alone, batches of 4, the last ask sized to what is left
    assert result.nfev == 10 and result.nit == 3


@pytest.mark.slow
def test_the_process_pool_gives_the_serial_history():
    from biped.evaluate.registry import make_evaluator
    from biped.optimize import loop

    runs = []
    for kind, workers in (("serial", 1), ("process", 2)):
        with make_evaluator(kind, sphere, workers=workers) as evaluator:
            optimizer = make_optimizer("optuna-gp", X0, max_evals=8, seed=5, options={**FAST, "batch": 2})
            runs.append(loop.run(optimizer, evaluator.map, max_evals=8, workers=evaluator.workers,
                                 submit=evaluator.submit))  # fmt: skip
    assert same_history(*runs) and runs[0].nfev == 8


def test_optuna_prints_nothing_and_warns_nothing(capfd, recwarn):
    minimize(lambda v: float("inf") if v[0] > 1.0 else sphere(v), X0, method="optuna-gp", max_evals=7, seed=0,
             options=FAST)  # fmt: skip
    out, err = capfd.readouterr()
    assert (out, err) == ("", "")  # no "A new study created", no "Trial 3 finished", no clipping warning
    assert [str(w.message) for w in recwarn] == []


def _against_random(method, n, seeds, budget, options):
    """Per seed: (best of ``method``, best of random search) on a 5-D quadratic off-centre in the box."""
    minimum = np.array([0.7, -0.4, 0.2, -0.8, 0.5])

    def quadratic(v):
        return float(np.sum((np.asarray(v) - minimum) ** 2))

    out = []
    for seed in seeds:
        ours = minimize(quadratic, np.zeros(n), method=method, max_evals=budget, seed=seed, options=options)
        theirs = minimize(quadratic, np.zeros(n), method="random", max_evals=budget, seed=seed,
                          options={"distribution": "uniform", "spread": options["spread"]})  # fmt: skip
        out.append((ours.fun, theirs.fun))
    return out


@pytest.mark.slow
def test_the_gp_beats_random_search_on_a_5d_quadratic_in_30_evaluations():
    """Random search in the same box is the baseline: a GP that learns nothing from its points would tie it."""
    # One seed: each of its 25 GP asks costs ~0.3 s of CPU.  At 20 evaluations the GP only ties random search
    # (0.058 vs 0.058 on seed 0): the margin below comes from the model, not from the box.
    runs = _against_random("optuna-gp", 5, (0,), 30, {"spread": 1.0, "n_startup_trials": 5})
    for gp, random in runs:
        assert gp < 0.25 * random, runs  # measured: 0.0002 vs 0.058 (seed 0; seed 1: 0.0004 vs 0.35)


def test_tpe_beats_random_search_on_a_5d_quadratic_in_60_evaluations():
    runs = _against_random("optuna-tpe", 5, (0, 1, 2), 60, {"spread": 1.0, "n_startup_trials": 10})
    for tpe, random in runs:
        assert tpe < random, runs  # measured: 0.011 vs 0.058, 0.050 vs 0.35, 0.087 vs 0.34


@pytest.mark.parametrize(
    "options, words",
    [
        ({"spread": 0.0}, "spread must be > 0, got 0.0"),
        ({"spread": 5e3}, "spread must be at most 1000 units of x"),
        ({"batch": 0}, "batch must be an integer >= 1, got 0"),
        ({"n_startup_trials": 1.5}, "n_startup_trials must be an integer >= 1, got 1.5"),
        ({"n_startup_trials": 0}, "n_startup_trials must be an integer >= 1, got 0"),
        ({"sigma0": 0.3}, "unknown option 'sigma0' for method 'optuna-gp'; valid options: spread, n_startup_trials, batch"),
    ],
)
def test_bad_options_are_one_line_naming_the_value(options, words):
    with pytest.raises(BipedError) as raised:
        minimize(sphere, X0, method="optuna-gp", max_evals=5, options=options)
    assert words in str(raised.value) and "\n" not in str(raised.value)


def test_without_the_extra_choosing_the_method_names_the_install_command(monkeypatch):
    monkeypatch.setitem(sys.modules, "torch", None)  # "import torch" now raises ImportError
    with pytest.raises(BipedError) as raised:
        make_optimizer("optuna-gp", X0, max_evals=5)
    assert str(raised.value) == ("optimizer 'optuna-gp' needs torch, which is not installed; "
                                 f"install it with: {INSTALL}")  # fmt: skip
    make_optimizer("optuna-tpe", X0, max_evals=5)  # TPE needs no torch
    assert METHODS["optuna-gp"].extra == METHODS["optuna-tpe"].extra == "bo"


def test_a_settled_sampler_stops_instead_of_asking_for_ever():
    """A proposal already evaluated costs no budget; a sampler that proposes nothing new stops the run."""
    from biped.optimize import optuna_methods

    optimizer = make_optimizer("optuna-tpe", X0, max_evals=50, seed=0)
    x0 = optimizer.ask()
    optimizer.tell(x0, [1.0])
    for k in range(optuna_methods.MAX_REPEATED_ASKS):
        assert not optimizer.stop()
        optimizer.ask()
        optimizer.tell(x0, [1.0])  # as if it had proposed x0 again
    assert optimizer.stop() and optimizer.success and "25 asks in a row" in optimizer.message


# 6 random points, then 4 from the GP: a resume after 7 replays one GP ask and makes three
SHORT_TOML = "[episode]\nduration = 1.5\n[learn]\nexecutor = 'serial'\noptimizer = 'optuna-gp'\n" \
             "options = {n_startup_trials = 6}\n"  # fmt: skip


@pytest.mark.slow
def test_biped_learn_with_the_gp_resumes_a_killed_run_to_the_same_result(tmp_path):
    cfg = tmp_path / "short.toml"
    cfg.write_text(SHORT_TOML)
    args = ["learn", "--config", cfg, "--max-evals", "10", "--no-render", "--quiet", "--seed", "2"]
    ref = run_cli(*args, "--out", tmp_path / "ref", timeout=900)
    assert ref.returncode == 0, ref.stderr
    assert ref.stderr == ""  # Optuna's log lines and warnings stay out of the CLI
    run_dir = tmp_path / "killed"
    done_before = learn_killed_after(args, run_dir, 7, within=600)
    assert 7 <= done_before < 10
    resumed = run_cli("learn", "--resume", run_dir, "--no-render", "--quiet", timeout=900)
    assert resumed.returncode == 0, resumed.stderr
    assert f"({10 - done_before} simulated now" in resumed.stdout  # the journal replayed, nothing simulated twice
    ref_best = json.loads((tmp_path / "ref" / "best.json").read_text())
    got_best = json.loads((run_dir / "best.json").read_text())
    assert got_best["optimizer"] == "optuna-gp" and got_best["evaluations"] == 10
    assert got_best["gains"] == ref_best["gains"] and got_best["fitness"] == ref_best["fitness"]
    assert journal_rows(run_dir / "journal.sqlite") == 10
    assert _evaluations(run_dir) == _evaluations(tmp_path / "ref")  # the same 10 points and values, in order


def _evaluations(folder):
    """A run journal's (gains, F_t) rows in evaluation order, read-only."""
    import sqlite3

    uri = (folder / "journal.sqlite").absolute().as_uri() + "?mode=ro"
    with sqlite3.connect(uri, uri=True) as db:
        return db.execute("SELECT gains, F_t FROM evaluations ORDER BY seq").fetchall()


@pytest.mark.slow
def test_biped_learn_refuses_a_bad_option_in_one_line(tmp_path):
    cfg = tmp_path / "bad.toml"
    cfg.write_text("[learn]\noptimizer = 'optuna-gp'\noptions = {spread = -1.0}\n")
    assert_one_line_error(run_cli("learn", "--config", cfg, "--out", tmp_path / "bad"), "spread must be > 0, got -1.0")
