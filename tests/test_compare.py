import csv
import json
import sqlite3

import numpy as np
import pytest

from _cli import assert_one_line_error, run_cli
from _images import assert_drawn, png_pixels
from biped.errors import BipedError
from biped.experiments.comparison import METRICS, format_stats
from biped.experiments.compare import (
    DEFAULT_OPTIMIZERS,
    DETERMINISTIC,
    parse_optimizers,
    planned_seeds,
    run_compare,
    run_folder,
)
from biped.experiments.learn import LearnConfig
from biped.optimize import methods
from biped.sim.config import EpisodeConfig, SimConfig
from _journals import InterruptAt, journal_rows

pytestmark = pytest.mark.slow  # every test here runs the CLI or a learning run end to end

SHORT = SimConfig(episode=EpisodeConfig(duration=1.5))  # a short episode keeps the tests quick
SERIAL = LearnConfig(executor="serial")
TWO = ("powell", "cma")  # one deterministic, one random method
SHORT_TOML = "[episode]\nduration = 1.5\n[learn]\nexecutor = 'serial'\n"


def _without_timing(comparison):
    """The results that must repeat exactly (wall and simulation times, folders do not)."""
    runs = [{k: v for k, v in r.items() if k not in ("wall_s", "sim_s", "folder")} for r in comparison.runs]
    table = {name: {k: v for k, v in row.items() if k not in ("wall_s", "sim_s")} for name, row in comparison.table.items()}
    return runs, table


@pytest.mark.parametrize("name", list(methods.METHODS))
def test_the_deterministic_set_matches_the_methods(name):
    if methods.METHODS[name].extra is not None:  # an optional install (CI installs every extra)
        pytest.importorskip("optuna")
        pytest.importorskip("torch")
    def fun(x):
        return float(np.sum((x - 1.0) ** 2) + np.sum(np.sin(3 * x)))

    # A model-based method (an optional extra: Optuna's samplers) fits its model at every ask, ~1 s each for
    # the GP: 14 evaluations are its 10 start-up points and 4 asks of the model.
    budget = 40 if methods.METHODS[name].extra is None else 14
    runs = [methods.minimize(fun, np.zeros(3), method=name, max_evals=budget, seed=s) for s in (0, 1)]
    same = [tuple(x) for x, _ in runs[0].history] == [tuple(x) for x, _ in runs[1].history]
    assert same == (name in DETERMINISTIC)


def test_seed_policy():
    assert planned_seeds("powell", 5, "p0") == (0,)
    assert planned_seeds("powell", 5, "auto") == (0, 1, 2, 3, 4)
    assert planned_seeds("cma", 3, "p0") == (0, 1, 2)
    assert parse_optimizers(" powell, cma ") == ("powell", "cma")
    assert format_stats({"mean": 2.0, "std": None, "min": 2.0, "max": 2.0, "n": 1}, "F_t") == "2.00"
    assert format_stats({"mean": 2.0, "std": 0.5, "min": 1.5, "max": 2.5, "n": 2}, "F_t") == "2.00 ± 0.50 (1.50–2.50)"


def test_every_optimizer_runs_through_compare(tmp_path):
    out = tmp_path / "all"
    comparison = run_compare(out, seeds=1, max_evals=8, base_config=SERIAL, sim=SHORT)
    assert list(comparison.table) == list(DEFAULT_OPTIMIZERS)
    for name, row in comparison.table.items():
        assert row["runs"] == 1 and row["seeds"] == [0]
        assert set(METRICS) <= set(row) and row["F_t"]["n"] == 1
        best = json.loads((run_folder(out, name, 0) / "best.json").read_text())
        assert best["optimizer"] == name and best["evaluations"] <= 8
        assert row["F_t"]["mean"] == pytest.approx(best["fitness"]["F_t"])
        assert row["F_t"]["mean"] >= best["start"]["fitness"]["F_t"]  # the start is every run's first evaluation
    for name in ("compare.csv", "compare.md", "compare.json", "runs.csv", "compare.png"):
        assert (out / name).is_file()
    assert_drawn(png_pixels(out / "compare.png"))  # decoded whole, and drawn on
    with (out / "compare.csv").open() as stream:
        assert [r["optimizer"] for r in csv.DictReader(stream)] == list(DEFAULT_OPTIMIZERS)
    assert json.loads((out / "compare.json").read_text()) == json.loads(json.dumps(comparison.table))
    md = (out / "compare.md").read_text()
    assert "| powell | 1 (deterministic) |" in md and "| cma | 1 |" in md


def test_same_seed_same_result_and_a_rerun_simulates_nothing(tmp_path, simulations):
    first = run_compare(tmp_path / "a", TWO, seeds=2, max_evals=12, base_config=SERIAL, sim=SHORT)
    # powell from a fixed start runs once; cma once per seed
    assert [(r["optimizer"], r["seed"]) for r in first.runs] == [("powell", 0), ("cma", 0), ("cma", 1)]
    assert first.table["powell"]["seed_independent"] and first.table["powell"]["runs"] == 1
    assert first.table["cma"]["runs"] == 2 and first.table["cma"]["F_t"]["std"] is not None
    cma = [r for r in first.runs if r["optimizer"] == "cma"]
    assert cma[0]["curve"] != cma[1]["curve"]  # the seed changes CMA-ES
    simulated = simulations["n"]
    assert simulated == sum(r["evaluations"] for r in first.runs)

    again = run_compare(tmp_path / "a", TWO, seeds=2, max_evals=12, base_config=SERIAL, sim=SHORT)
    assert simulations["n"] == simulated
    assert again.runs == first.runs
    fresh = run_compare(tmp_path / "b", TWO, seeds=2, max_evals=12, base_config=SERIAL, sim=SHORT)
    assert _without_timing(fresh) == _without_timing(first)


def test_an_interrupted_comparison_resumes(tmp_path, simulations):
    out = tmp_path / "cmp"

    with pytest.raises(KeyboardInterrupt):
        run_compare(out, TWO, seeds=2, max_evals=20, base_config=SERIAL, sim=SHORT, progress=InterruptAt(2, 4))  # CMA-ES: after its first population
    done = journal_rows(run_folder(out, "powell", 0) / "journal.sqlite")
    half = journal_rows(run_folder(out, "cma", 0) / "journal.sqlite")
    assert (run_folder(out, "powell", 0) / "best.json").is_file() and not (run_folder(out, "cma", 0) / "best.json").exists()
    assert not run_folder(out, "cma", 1).exists() and 4 <= half < 20

    simulations["n"] = 0
    states = []
    resumed = run_compare(out, TWO, seeds=2, max_evals=20, base_config=SERIAL, sim=SHORT,
                          progress=lambda *a: states.append(a[2:]))
    assert states == [("powell", 0, "done"), ("cma", 0, "resume"), ("cma", 1, "new")]
    assert journal_rows(run_folder(out, "powell", 0) / "journal.sqlite") == done
    # only the missing evaluations were simulated: none of the finished run's
    assert simulations["n"] == (resumed.runs[1]["evaluations"] - half) + resumed.runs[2]["evaluations"]
    fresh = run_compare(tmp_path / "fresh", TWO, seeds=2, max_evals=20, base_config=SERIAL, sim=SHORT)
    assert _without_timing(resumed) == _without_timing(fresh)


def test_auto_start_runs_every_method_on_every_seed_from_its_seeds_start(tmp_path):
    out = tmp_path / "auto"
    base = LearnConfig(start="auto", executor="serial")
    seen = []
    comparison = run_compare(out, ("powell", "random"), seeds=2, max_evals=6, base_config=base, sim=SHORT,
                             on_start=lambda seed, report: seen.append((seed, report.found)))
    assert seen == [(0, True), (1, True)]
    assert [s["found"] for s in comparison.starts] == [True, True]
    for name in ("powell", "random"):
        row = comparison.table[name]
        assert row["runs"] == 2 and not row["seed_independent"] and row["starts_found"] == 2
    for seed in (0, 1):
        starts = [json.loads((run_folder(out, name, seed) / "best.json").read_text())["start"]["gains"]
                  for name in ("powell", "random")]
        report = json.loads((out / "starts" / f"seed_{seed}" / "autostart.json").read_text())
        assert starts[0] == starts[1] == report["gains"]
    assert comparison.runs[0]["start_F_t"] != comparison.runs[2]["start_F_t"]  # seeds 0 and 1 start apart
    assert "auto start: found for 2 of 2 seeds" in (out / "compare.md").read_text()


def test_a_failed_auto_start_leaves_its_seed_without_runs(tmp_path):
    base = LearnConfig(start="auto", executor="serial")
    comparison = run_compare(tmp_path, ("random",), seeds=1, max_evals=4, base_config=base, sim=SHORT,
                             start_search={"min_steps": 40, "budget": 8, "batch": 8})
    assert comparison.starts[0]["found"] is False and comparison.runs == []
    assert comparison.table["random"]["runs"] == 0 and comparison.table["random"]["F_t"] is None
    assert "found for 0 of 1 seeds (not for seed 0)" in (tmp_path / "compare.md").read_text()


def test_a_folder_from_other_settings_is_refused_before_learning(tmp_path, simulations):
    run_compare(tmp_path, ("random",), seeds=1, max_evals=4, base_config=SERIAL, sim=SHORT)
    simulations["n"] = 0
    with pytest.raises(BipedError, match="holds a run with other settings"):
        run_compare(tmp_path, ("powell", "random"), seeds=1, max_evals=5, base_config=SERIAL, sim=SHORT)
    assert simulations["n"] == 0 and not run_folder(tmp_path, "powell", 0).exists()


@pytest.mark.parametrize(
    "kwargs, fragment",
    [({"optimizers": ("powell", "nope")}, "unknown optimizer 'nope'"), ({"optimizers": ("cma", "cma")}, "given twice"),
     ({"seeds": 0}, "seeds must be"), ({"max_evals": 0}, "max_evals must be"),
     ({"base_config": LearnConfig(options={"d": 0.2})}, "default options"),
     ({"base_config": LearnConfig(start="nowhere.json")}, "no gains named 'nowhere.json'")],
)  # fmt: skip
def test_bad_arguments(tmp_path, kwargs, fragment):
    with pytest.raises(BipedError, match=fragment):
        run_compare(tmp_path / "c", sim=SHORT, **kwargs)
    assert not (tmp_path / "c").exists()


def test_the_compare_command(tmp_path):
    cfg = tmp_path / "short.toml"
    cfg.write_text(SHORT_TOML + "optimizer = 'cma'\nseed = 7\n")  # a config's optimizer and seed are set per run
    out = tmp_path / "cmp"
    args = ("compare", "--config", cfg, "--optimizers", "powell,random", "--seeds", "2", "--max-evals", "6", "--out", out)
    proc = run_cli(*args, "--json", "--quiet")
    assert proc.returncode == 0, proc.stderr
    table = json.loads(proc.stdout)
    assert list(table) == ["powell", "random"]
    assert table["powell"]["runs"] == 1 and table["random"]["runs"] == 2 and table["random"]["seeds"] == [0, 1]
    assert sorted(p.name for p in out.iterdir()) == [
        "compare.csv", "compare.json", "compare.md", "compare.png", "powell", "random", "runs.csv"
    ]
    proc = run_cli(*args)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr.count("skipped") == 3 and "| random | 2 |" in proc.stdout


@pytest.mark.parametrize(
    "args, fragment",
    [(("--optimizers", "powell,nope"), "unknown optimizer 'nope'"), (("--max-evals", "0"), "must be >= 1"),
     (("--seeds", "0"), "must be >= 1"), (("--optimizers", "cma,cma"), "given twice"),
     (("--start", "nowhere.json"), "no gains named"), (("--config", "missing.toml"), "does not exist")],
)  # fmt: skip
def test_bad_compare_arguments_are_one_line_errors(tmp_path, args, fragment):
    proc = run_cli("compare", *args, "--out", tmp_path / "c", "--quiet", cwd=tmp_path)
    assert_one_line_error(proc, fragment)
    assert not list((tmp_path / "c").glob("*/seed_*"))


def test_optimizer_options_in_the_config_are_refused(tmp_path):
    cfg = tmp_path / "opts.toml"
    cfg.write_text(SHORT_TOML + "[learn.options]\nd = 0.2\n")
    proc = run_cli("compare", "--config", cfg, "--out", tmp_path / "c", "--quiet")
    assert_one_line_error(proc, "default options")


def test_an_unreadable_journal_is_a_one_line_error(tmp_path):
    folder = run_folder(tmp_path, "random", 0)
    folder.mkdir(parents=True)
    with sqlite3.connect(folder / "journal.sqlite") as db:  # an older schema: no such columns
        db.execute("CREATE TABLE evaluations (seq INTEGER PRIMARY KEY, key BLOB)")
    with pytest.raises(BipedError, match="written by another version of biped"):
        run_compare(tmp_path, ("random",), seeds=1, max_evals=4, base_config=SERIAL, sim=SHORT)


@pytest.mark.parametrize("seeds", [251, 10**9])
def test_more_than_250_seeds_are_refused_before_any_folder(seeds, tmp_path):
    """--seeds 1000000000 planned a billion runs in memory: a MemoryError traceback, or the machine's memory."""
    from biped.experiments.compare import run_compare

    with pytest.raises(BipedError, match=rf"--seeds \(the comparison's seeds\) must be at most 250 \(50 times the default 5\), got {seeds:,}"):
        run_compare(tmp_path / "c", ["cma"], seeds=seeds, max_evals=1)
    assert not (tmp_path / "c").exists()


def test_a_learned_constant_whose_law_is_off_is_refused_before_the_comparisons_folder(tmp_path, capfd):
    """biped learn refused it (6d12489) but compare made its --out folder first: an empty folder beside the error."""
    from _cli import run_main

    config = tmp_path / "off.toml"
    config.write_text("[episode]\nduration = 0.5\n[learn]\nvariables = ['loading_brake_gain']\n")
    proc = run_main(capfd, "compare", "--config", config, "--optimizers", "powell", "--seeds", "1", "--max-evals", "1",
                    "--quiet", "--executor", "serial", "--out", tmp_path / "cmp")  # fmt: skip
    assert_one_line_error(proc, "learn.variables names loading_brake_gain, but controller.loading_brake is 'off'")
    assert not (tmp_path / "cmp").exists()
    with pytest.raises(BipedError, match="controller.loading_brake is 'off'"):
        run_compare(tmp_path / "api", ["powell"], seeds=1, max_evals=1,
                    base_config=LearnConfig(executor="serial", variables=("loading_brake_gain",)))
    assert not (tmp_path / "api").exists()


def test_compare_of_a_budget_past_a_million_is_one_line_before_its_folder(capfd, tmp_path):
    # ValueError: Maximum allowed size exceeded from the curves' plot, after the runs (hostile rare, s14)
    from _cli import run_main

    proc = run_main(capfd, "compare", "--optimizers", "powell", "--seeds", "1", "--max-evals", "99999999999999999999",
                    "--executor", "serial", "--quiet", "--out", tmp_path / "cmp")
    assert proc.returncode == 2 and "--max-evals must be at most 1,000,000 evaluations" in proc.stderr, proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "cmp").exists()
    with pytest.raises(BipedError, match="max_evals must be at most 1,000,000"):
        run_compare(tmp_path / "cmp2", ["powell"], seeds=1, max_evals=10**7)
