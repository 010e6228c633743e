import csv
import json
from pathlib import Path

import pytest

from _cli import assert_one_line_error, run_main
from _images import assert_drawn, png_pixels
from biped.errors import BipedError
from biped.experiments.learn import LearnConfig
from biped.experiments.sweep import (
    COLUMNS,
    DEFAULT_WEIGHTS,
    FIG4_WEIGHTS,
    FIG5_WEIGHTS,
    paper_weighted,
    parse_weights_list,
    read_sweep,
    run_folder_name,
    run_sweep,
)
from biped.sim.config import EpisodeConfig, SimConfig
from _journals import InterruptAt, journal_rows

SHORT = SimConfig(episode=EpisodeConfig(duration=1.5))  # a short episode keeps the tests quick
QUICK = LearnConfig(max_evals=10, executor="serial")
SHORT_TOML = "[episode]\nduration = 1.5\n[learn]\nexecutor = 'serial'\nmax_evals = 10\n"
TWO = ((1, 1, 1, 1), (3, 2, 1, 1))  # one of Fig. 4's W, one of Fig. 5's


def _counts(out, weights_list):
    return {w: journal_rows(out / run_folder_name(w) / "journal.sqlite") for w in weights_list}


def test_the_paper_weights_in_the_paper_order():
    assert DEFAULT_WEIGHTS[:5] == FIG4_WEIGHTS and DEFAULT_WEIGHTS[5:] == FIG5_WEIGHTS
    assert FIG4_WEIGHTS[0] == (1, 1, 1, 1) and FIG5_WEIGHTS[0] == (3, 2, 1, 1)
    assert len(set(DEFAULT_WEIGHTS)) == 8


def test_parse_weights_list_and_folder_names():
    assert parse_weights_list("1,1,1,1; 3,2,1,1;") == ((1.0, 1.0, 1.0, 1.0), (3.0, 2.0, 1.0, 1.0))
    assert run_folder_name((3, 2, 1, 1)) == "w_3-2-1-1"
    assert run_folder_name((1.5, 0, 0, 2)) == "w_1.5-0-0-2"
    with pytest.raises(BipedError, match="weight w_b is -1: a weight must be >= 0"):  # rewarded doing worse
        run_folder_name((1.5, -1, 0, 2))
    assert paper_weighted(dict(F_l=1, F_b=1, F_e=1, F_c=1)) == 7


@pytest.mark.parametrize("a, b", [
    ((0.1234567, 1, 1, 1), (0.12345671, 1, 1, 1)),  # %g made these one folder
    ((1e-5, 1, 1, 1), (1.00000001e-5, 1, 1, 1)),
    ((1, 1, 1, 1e20), (1, 1, 1, 1.0000000000000001e20 * 1.0000001)),
    ((2, 1, 1, 1), (2.0000000000000004, 1, 1, 1)),  # one ulp apart
    ((1.5, 1, 1, 1), (1.5, 1, 1, 1.5)),
])  # fmt: skip
def test_folder_names_are_exact_so_two_weight_vectors_never_share_one(a, b):
    assert run_folder_name(a) != run_folder_name(b)
    for w in (a, b):  # and each name reads back as its weights
        numbers = run_folder_name(w).removeprefix("w_").split("-")
        assert tuple(float(n.replace("m", "-")) for n in numbers) == tuple(float(x) for x in w)
    assert run_folder_name((-0.0, 1, 1, 1)) == run_folder_name((0.0, 1, 1, 1)) == "w_0-1-1-1"


@pytest.mark.slow
def test_weights_that_differ_in_the_eighth_digit_learn_in_two_folders(tmp_path):
    rows = run_sweep(tmp_path, ((0.1234567, 1, 1, 1), (0.12345671, 1, 1, 1)),
                     LearnConfig(max_evals=2, executor="serial"), sim=SHORT, render=False)  # fmt: skip
    assert [Path(r["folder"]).name for r in rows] == ["w_0.1234567-1-1-1", "w_0.12345671-1-1-1"]
    assert [r["weights"][0] for r in rows] == [0.1234567, 0.12345671]


@pytest.mark.parametrize(
    "text, fragment",
    [
        ("1,1,1;2,1,1,1", "vector 1 '1,1,1' has 3 numbers"),
        ("1,1,1,1;2,1,1", "vector 2"),
        ("1,1,1,1;1,1,1,1", "given twice"),
        ("1,1,x,1", "non-number"),
        ("1,1,nan,1", "w_e"),
        (";", "needs weight vectors"),
    ],
)
def test_bad_weights_lists(text, fragment):
    with pytest.raises(BipedError, match=fragment):
        parse_weights_list(text)


@pytest.mark.slow
def test_sweep_writes_the_table_and_a_rerun_simulates_nothing(tmp_path):
    out = tmp_path / "sweep"
    states = []

    def progress(index, total, weights, state):
        states.append((index, total, weights, state))

    rows = run_sweep(out, TWO, QUICK, sim=SHORT, progress=progress, render=False)
    assert states == [(1, 2, (1.0, 1.0, 1.0, 1.0), "new"), (2, 2, (3.0, 2.0, 1.0, 1.0), "new")]
    assert [r["weights"] for r in rows] == [[1, 1, 1, 1], [3, 2, 1, 1]]
    for row, w in zip(rows, TWO):
        best = json.loads((out / run_folder_name(w) / "best.json").read_text())
        assert best["weights"] == list(w)
        assert row["F_t"] == pytest.approx(best["fitness"]["F_t"])
        assert row["F_t"] == pytest.approx(sum(wi * row[c] for wi, c in zip(w, ("F_l", "F_b", "F_e", "F_c"))))
        assert row["evaluations"] == 10 and row["verdict"] in ("walks", "stands", "falls")
    assert rows[1]["F_t_paper"] == pytest.approx(rows[1]["F_t"])  # [3 2 1 1] is the paper's W

    with (out / "sweep.csv").open() as stream:
        table = list(csv.DictReader(stream))
    assert list(table[0]) == list(COLUMNS)
    assert [t["weights"] for t in table] == ["1 1 1 1", "3 2 1 1"]
    assert float(table[0]["F_t_paper"]) == pytest.approx(rows[0]["F_t_paper"])
    md = (out / "sweep.md").read_text()
    assert "| [1 1 1 1] |" in md and "| [3 2 1 1] |" in md and "F_t at [3 2 1 1]" in md
    for name in ("sweep.png", "fig4.png", "fig5.png"):
        assert_drawn(png_pixels(out / name))  # decoded whole, and drawn on
    assert (png_pixels(out / "fig4.png") != png_pixels(out / "fig5.png")).any()  # two figures, not one twice
    assert read_sweep(out) == rows

    before = _counts(out, TWO)
    assert before == {w: 10 for w in TWO}
    states.clear()
    again = run_sweep(out, TWO, QUICK, sim=SHORT, progress=progress, render=False)
    assert [s[3] for s in states] == ["done", "done"]
    assert again == rows and _counts(out, TWO) == before


@pytest.mark.slow
def test_an_interrupted_sweep_resumes_its_half_done_run(tmp_path):
    out = tmp_path / "sweep"

    with pytest.raises(KeyboardInterrupt):
        run_sweep(out, TWO, QUICK, sim=SHORT, progress=InterruptAt(2, 4), render=False)
    assert (out / "w_1-1-1-1" / "best.json").is_file() and not (out / "w_3-2-1-1" / "best.json").exists()
    done = journal_rows(out / "w_1-1-1-1" / "journal.sqlite")
    half = journal_rows(out / "w_3-2-1-1" / "journal.sqlite")
    assert done == 10 and 4 <= half < 10

    states = []
    rows = run_sweep(out, TWO, QUICK, sim=SHORT, progress=lambda *a: states.append(a[3]), render=False)
    assert states == ["done", "resume"]
    assert _counts(out, TWO) == {w: 10 for w in TWO}
    # same result as an uninterrupted run
    fresh = run_sweep(tmp_path / "fresh", TWO[1:], QUICK, sim=SHORT, render=False)
    assert {k: v for k, v in rows[1].items() if k != "folder"} == {k: v for k, v in fresh[0].items() if k != "folder"}


@pytest.mark.slow
def test_a_folder_from_other_settings_is_refused(tmp_path):
    run_sweep(tmp_path, TWO[:1], QUICK, sim=SHORT, render=False)
    with pytest.raises(BipedError, match="w_1-1-1-1 holds a run with other settings"):
        run_sweep(tmp_path, TWO[:1], LearnConfig(max_evals=12, executor="serial"), sim=SHORT, render=False)


@pytest.mark.slow
def test_the_sweep_command(tmp_path, capfd):
    cfg = tmp_path / "short.toml"
    cfg.write_text(SHORT_TOML + "weights = [9, 9, 9, 9]\n")  # a config's own W is replaced by the sweep's
    out = tmp_path / "sweep"
    args = ("sweep", "--config", cfg, "--weights-list", "1,1,1,1;1,2,1,1;3,2,1,1", "--out", out, "--no-render")
    proc = run_main(capfd, *args, "--json")
    assert proc.returncode == 0, proc.stderr
    rows = json.loads(proc.stdout)
    assert [r["weights"] for r in rows] == [[1, 1, 1, 1], [1, 2, 1, 1], [3, 2, 1, 1]]
    assert set(rows[0]) == set(COLUMNS)
    assert sorted(p.name for p in out.iterdir()) == [
        "fig4.png", "fig5.png", "sweep.csv", "sweep.md", "sweep.png", "w_1-1-1-1", "w_1-2-1-1", "w_3-2-1-1"
    ]
    before = _counts(out, ((1, 1, 1, 1), (1, 2, 1, 1), (3, 2, 1, 1)))
    proc = run_main(capfd, *args)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr.count("skipped") == 3 and "| [1 2 1 1] |" in proc.stdout
    assert _counts(out, ((1, 1, 1, 1), (1, 2, 1, 1), (3, 2, 1, 1))) == before


@pytest.mark.slow
@pytest.mark.parametrize(
    "args, fragment",
    [
        (("--weights-list", "1,1,1;2,1,1,1"), "has 3 numbers; each needs 4"),
        (("--weights-list", "1,1,1,1;1,1,1,1"), "given twice"),
        (("--max-evals", "0"), "must be >= 1"),
        (("--optimizer", "nope"), "unknown optimizer"),
        (("--config", "missing.toml"), "missing.toml does not exist"),
    ],
)
def test_bad_sweep_arguments_are_one_line_errors(tmp_path, args, fragment, capfd):
    proc = run_main(capfd, "sweep", *args, "--out", tmp_path / "s", "--quiet", cwd=tmp_path)
    assert_one_line_error(proc, fragment)
    assert not list((tmp_path / "s").glob("w_*"))


def test_a_learned_constant_whose_law_is_off_is_refused_before_the_sweeps_folder(tmp_path, capfd):
    """biped learn refused it (6d12489) but sweep made its --out folder first: an empty folder beside the error."""
    from biped.experiments.sweep import run_sweep

    config = tmp_path / "off.toml"
    config.write_text("[episode]\nduration = 0.5\n[learn]\nvariables = ['loading_brake_gain']\n")
    proc = run_main(capfd, "sweep", "--config", config, "--weights-list", "1,1,1,1", "--max-evals", "1", "--quiet",
                    "--no-render", "--executor", "serial", "--out", tmp_path / "sw")  # fmt: skip
    assert_one_line_error(proc, "learn.variables names loading_brake_gain, but controller.loading_brake is 'off'")
    assert not (tmp_path / "sw").exists()
    with pytest.raises(BipedError, match="controller.loading_brake is 'off'"):
        run_sweep(tmp_path / "api", [(1, 1, 1, 1)], LearnConfig(executor="serial", variables=("loading_brake_gain",)))
    assert not (tmp_path / "api").exists()
