"""Run folders (biped/experiments/runfolder.py, journal.py): atomic starts, resumes that check contents,
damaged journals, one process per folder.  Written as a user hits them: the command line, run in this
process (``run_main``: the same streams and exit code), or in a subprocess where the case needs one (a
second process on the folder, a file-size limit, a request for a thousand workers)."""

import json
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from _cli import assert_one_line_error, run_cli, run_main
from _journals import journal_rows
from biped import cli
from biped.control.gains import load_gains
from biped.errors import BipedError
from biped.experiments.journal import Journal
from biped.experiments.runfolder import RunFolder, differences

SHORT_TOML = "[episode]\nduration = 1.0\n[learn]\nexecutor = 'serial'\nmax_evals = 4\n"


@pytest.fixture
def short(tmp_path):
    cfg = tmp_path / "short.toml"
    cfg.write_text(SHORT_TOML)
    return cfg


def learn(capfd, cfg, out, *more):
    return run_main(capfd, "learn", "--config", cfg, "--out", out, "--no-render", "--quiet", *more)


@pytest.mark.slow
def test_a_failed_start_leaves_the_folder_reusable(tmp_path, short, capfd):
    out = tmp_path / "run"
    assert_one_line_error(learn(capfd, short, out, "--start", "p00"), "no gains named 'p00'")
    assert not (out / "journal.sqlite").exists()
    bad = tmp_path / "nan.toml"
    bad.write_text(SHORT_TOML + "[learn.options]\nd = nan\n")
    assert_one_line_error(learn(capfd, bad, out), "must be finite, got nan")
    assert not (out / "journal.sqlite").exists()
    proc = learn(capfd, short, out)
    assert proc.returncode == 0, proc.stderr
    assert journal_rows(out / "journal.sqlite") == 4 and (out / "config.toml").is_file()


@pytest.mark.slow
def test_a_journal_without_evaluations_is_a_folder_to_start_again(tmp_path, short, capfd):
    """What a kill or a full disk between the journal and the first evaluation leaves."""
    out = tmp_path / "run"
    out.mkdir()
    with Journal(out / "journal.sqlite"):
        pass  # an empty journal, no config.toml
    assert_one_line_error(run_main(capfd, "learn", "--resume", out, "--quiet"), "no learning run to resume")
    proc = learn(capfd, short, out)
    assert proc.returncode == 0, proc.stderr
    assert journal_rows(out / "journal.sqlite") == 4


@pytest.mark.slow
def test_resume_refuses_other_inputs_and_names_the_difference(tmp_path, short, capfd):
    start = tmp_path / "start.json"
    original = json.dumps(load_gains("p0").to_dict())
    start.write_text(original)
    out = tmp_path / "run"
    assert learn(capfd, short, out, "--start", start).returncode == 0
    start.write_text(json.dumps({**json.loads(original), "kp1": 11.5}))  # the start file edited
    assert_one_line_error(run_main(capfd, "learn", "--resume", out, "--quiet"), "[start_gains] kp1: 10.0 in the run, 11.5 now")
    start.write_text(original)
    config = (out / "config.toml").read_text()
    (out / "config.toml").write_text(config.replace("max_evals = 4", "max_evals = 5"))  # config.toml edited
    assert_one_line_error(run_main(capfd, "learn", "--resume", out, "--quiet"), "[learn] max_evals: 4 in the run, 5 now")
    (out / "config.toml").write_text(config)
    assert run_main(capfd, "learn", "--resume", out, "--quiet", "--no-render").returncode == 0  # as it was: fine


@pytest.mark.slow
def test_a_changed_or_damaged_journal_is_refused(tmp_path, short, capfd):
    out = tmp_path / "run"
    assert learn(capfd, short, out).returncode == 0
    db = sqlite3.connect(out / "journal.sqlite")
    db.execute("UPDATE evaluations SET F_t = F_t + 1 WHERE seq = 2")
    db.commit()
    db.close()
    assert_one_line_error(run_main(capfd, "learn", "--resume", out, "--quiet"), "evaluation 2 of the journal")
    assert_one_line_error(run_main(capfd, "report", out), "was changed after it was written")
    garbled = tmp_path / "garbled"
    assert learn(capfd, short, garbled).returncode == 0
    path = garbled / "journal.sqlite"
    data = bytearray(path.read_bytes())
    data[4096:] = b"\xa5" * (len(data) - 4096)  # every page but the first (the schema) is garbage
    path.write_bytes(bytes(data))
    proc = run_main(capfd, "learn", "--resume", garbled, "--quiet")
    assert_one_line_error(proc, "journal")


@pytest.mark.slow
def test_a_second_process_on_one_folder_is_told_who_holds_it(tmp_path, capfd):
    # The first process is still learning when the second one looks (60 walks of 5.5 s take it seconds, the
    # look from this process milliseconds); the resume after the kill learns what is left of the 60.
    cfg = tmp_path / "slow.toml"
    cfg.write_text("[episode]\nduration = 5.5\n[learn]\nexecutor = 'serial'\nmax_evals = 60\n")
    out = tmp_path / "run"
    first = subprocess.Popen([sys.executable, "-m", "biped", "learn", "--config", cfg, "--out", out, "--quiet", "--no-render"],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
    try:
        deadline = time.monotonic() + 60
        while journal_rows(out / "journal.sqlite") < 1 and time.monotonic() < deadline:
            time.sleep(0.1)
        assert journal_rows(out / "journal.sqlite") >= 1
        assert_one_line_error(run_main(capfd, "learn", "--resume", out, "--quiet"), f"in use by biped (pid {first.pid})")
        assert first.poll() is None  # it was still running when it was named
    finally:
        first.kill()
        first.wait()
    assert run_main(capfd, "learn", "--resume", out, "--quiet", "--no-render", "--max-evals", "1").returncode == 2  # flags clash
    proc = run_main(capfd, "learn", "--resume", out, "--quiet", "--no-render")  # the lock went with the killed process
    assert proc.returncode == 0, proc.stderr
    assert journal_rows(out / "journal.sqlite") == 60


def test_another_biped_version_is_named(tmp_path):
    folder = RunFolder(tmp_path / "run")
    with folder.lock():
        folder.open({"learn": {"seed": 0}, "biped_version": "0.1.0"}, "", resume=False).close()
    with Journal(folder.journal_path) as journal:
        journal.add([0.0] * 13, {"fitness": {"F_t": 1.0}, "summary": {"steps": 1, "fell": False, "distance_m": 1.0,
                                                                       "balance_time_s": 1.0}})  # fmt: skip
    with pytest.raises(BipedError, match="biped_version: '0.1.0' in the run, '0.2.0' now"):
        folder.open({"learn": {"seed": 0}, "biped_version": "0.2.0"}, "", resume=True)


def test_differences_are_named_by_table_and_key():
    assert differences({"learn": {"seed": 0, "scale": 0.25}}, {"learn": {"seed": 1, "scale": 0.25}}) == [
        "[learn] seed: 0 in the run, 1 now"
    ]
    assert differences({"a": 1}, {"a": 1, "b": 2}) == ["b: absent in the run, 2 now"]
    assert differences({"x": {"y": {"z": 1}}}, {"x": {"y": {"z": 2}}}) == ["[x] y.z: 1 in the run, 2 now"]


def test_the_journal_refuses_values_that_are_not_finite(tmp_path):
    with Journal(tmp_path / "j.sqlite") as journal, pytest.raises(BipedError, match="F_t is nan"):
        journal.add([0.0] * 13, {"fitness": {"F_t": float("nan")}, "summary": {"steps": 1, "fell": True,
                                                                                "distance_m": 0.0, "balance_time_s": 0.1}})  # fmt: skip


@pytest.mark.slow
def test_all_zero_weights_and_too_many_workers_in_a_config_are_refused_before_anything_is_written(tmp_path):
    for table, fragment in (("weights = [0, 0, 0, 0]", "weights 0,0,0,0"), ("workers = 1000", "must be at most")):
        cfg = tmp_path / "bad.toml"
        cfg.write_text(f"[learn]\n{table}\n")
        assert_one_line_error(run_cli("learn", "--config", cfg, "--out", tmp_path / "run"), fragment)
        assert not (tmp_path / "run").exists()


@pytest.mark.slow
def test_a_damaged_best_json_is_named_by_biped_figure(tmp_path, capfd):
    run = tmp_path / "sweep" / "w_1-1-1-1"
    run.mkdir(parents=True)
    (run / "best.json").write_text(json.dumps({"gains": {}, "fitness": {"F_l": "x"}, "summary": {}, "weights": [1, 1, 1, 1]}))
    assert_one_line_error(run_main(capfd, "figure", "fig4", "--from", tmp_path / "sweep"), "best.json is damaged")


# --- a finished run's files, odd folder names, crafted rows, a full disk, the scoring code ------------------------


FINISHED_NO_RENDER = ["best.json", "config.toml", "journal.sqlite", "learning_curve.png", "report.html", "run.json"]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["r#1", "q?x", "p%41"])
def test_any_folder_name_learns_resumes_and_reports_leaving_only_the_listed_files(tmp_path, short, name, capfd):
    out = tmp_path / name
    proc = learn(capfd, short, out)
    assert proc.returncode == 0, proc.stderr
    assert sorted(p.name for p in out.iterdir()) == FINISHED_NO_RENDER  # no .lock, -wal, -shm, .tmp
    proc = run_main(capfd, "learn", "--resume", out, "--quiet", "--no-render")
    assert proc.returncode == 0, proc.stderr
    assert run_main(capfd, "report", out).returncode == 0
    assert sorted(p.name for p in out.iterdir()) == FINISHED_NO_RENDER
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([name, "short.toml"])  # no stray 'r' or 'q'
    assert journal_rows(out / "journal.sqlite") == 4


def _craft(path, column, value, seq=2):
    from biped.experiments import journal as journal_module

    with sqlite3.connect(path) as db:
        db.execute(f"UPDATE evaluations SET {column} = ? WHERE seq = ?", (value, seq))
        cols = ", ".join(journal_module._COLUMNS)
        row = db.execute(f"SELECT {cols} FROM evaluations WHERE seq = ?", (seq,)).fetchone()
        db.execute("UPDATE evaluations SET digest = ? WHERE seq = ?", (journal_module._digest(row), seq))


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("finished")
    cfg = tmp / "short.toml"
    cfg.write_text(SHORT_TOML)
    assert cli.main(["learn", "--config", str(cfg), "--out", str(tmp / "run"), "--no-render", "--quiet"]) == 0
    return tmp / "run"


@pytest.mark.slow
@pytest.mark.parametrize("column, value, fragment", [
    ("summary", "{not json", "holds summary that are not valid JSON"),
    ("summary", "[1, 2]", "holds summary that are a JSON list"),
    ("F_t", float("inf"), "F_t of inf"),
    ("F_t", "best", "F_t of 'best'"),
    ("fitness", '{"F_t": NaN}', "criterion that is not a finite number"),
    ("gains", "[]", "gains that are a JSON list"),
])  # fmt: skip
def test_report_and_resume_refuse_a_crafted_row_in_one_line(tmp_path, finished, column, value, fragment, capfd):
    import shutil

    run = Path(shutil.copytree(finished, tmp_path / "run"))
    _craft(run / "journal.sqlite", column, value, seq=run_rows_top(run))
    assert_one_line_error(run_main(capfd, "report", run), fragment)
    assert_one_line_error(run_main(capfd, "learn", "--resume", run, "--quiet"), fragment)


def run_rows_top(run):
    """The seq of the best row: the one a report shows first."""
    with sqlite3.connect(run / "journal.sqlite") as db:
        return db.execute("SELECT seq FROM evaluations ORDER BY F_t DESC, seq LIMIT 1").fetchone()[0]


@pytest.mark.slow
def test_resume_and_report_refuse_settings_stored_as_something_else_than_json(tmp_path, finished, capfd):
    import shutil

    run = Path(shutil.copytree(finished, tmp_path / "run"))
    with sqlite3.connect(run / "journal.sqlite") as db:
        db.execute("UPDATE meta SET value = 'not {json' WHERE key = 'config'")
    assert_one_line_error(run_main(capfd, "learn", "--resume", run, "--quiet"), "is not valid JSON")
    assert_one_line_error(run_main(capfd, "report", run), "is not valid JSON")


@pytest.mark.slow
def test_a_full_disk_while_learning_is_one_line_and_resume_continues(tmp_path, short, capfd):
    """The file-size limit (RLIMIT_FSIZE, SIGXFSZ ignored) makes writes fail as a full disk does."""
    import os
    import resource
    import signal

    cfg = tmp_path / "long.toml"
    cfg.write_text(SHORT_TOML.replace("max_evals = 4", "max_evals = 40"))
    out = tmp_path / "run"

    def limit():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (256 * 1024, 256 * 1024))  # the journal's log outgrows it mid-run

    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.run([sys.executable, "-m", "biped", "learn", "--config", cfg, "--out", out, "--quiet", "--no-render"],
                          capture_output=True, text=True, preexec_fn=limit, env=env, timeout=300)  # fmt: skip
    assert_one_line_error(proc, f"biped learn --resume {out}")
    kept = journal_rows(out / "journal.sqlite")
    assert 0 < kept < 40
    proc = run_main(capfd, "learn", "--resume", out, "--quiet", "--no-render")  # space freed
    assert proc.returncode == 0, proc.stderr
    assert journal_rows(out / "journal.sqlite") == 40
    assert sorted(p.name for p in out.iterdir()) == FINISHED_NO_RENDER


def test_resume_after_the_scoring_code_changed_names_the_module(tmp_path, monkeypatch):
    from biped.experiments import identity

    folder = RunFolder(tmp_path / "run")
    with folder.lock():
        folder.open({"learn": {"seed": 0}}, "", resume=False).close()
    with Journal(folder.journal_path) as journal:
        journal.add([0.0] * 13, {"fitness": {"F_t": 1.0}, "summary": {"steps": 1, "fell": False, "distance_m": 1.0,
                                                                       "balance_time_s": 1.0}})  # fmt: skip
    folder.open({"learn": {"seed": 0}}, "", resume=True).close()  # the same code: fine
    real = identity.score_digests()
    monkeypatch.setattr(identity, "score_digests", lambda: {**real, "biped.criteria": "0" * 64})
    with pytest.raises(BipedError, match=r"scored by other code than this biped's \(biped.criteria changed") as info:
        folder.open({"learn": {"seed": 0}}, "", resume=True)
    assert "--resume" not in str(info.value)
    with pytest.raises(BipedError, match="biped.criteria changed"):
        folder.state({"learn": {"seed": 0}}, clash="x")


def test_the_digest_follows_a_module_s_source(tmp_path, monkeypatch):
    from biped.experiments.identity import SCORE_MODULES, changed_modules, score_digests

    assert {"biped.criteria", "biped.control.laws", "biped.evaluate.objective"} <= set(score_digests())
    assert set(score_digests()) <= set(SCORE_MODULES)
    module = tmp_path / "scorer_copy.py"
    module.write_text("def score(x):\n    return x\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    before = score_digests(("scorer_copy", "no_such_module_here"))
    module.write_text("def score(x):\n    return 2 * x\n")  # an edited copy
    after = score_digests(("scorer_copy", "no_such_module_here"))
    assert list(before) == ["scorer_copy"] and changed_modules(before, after) == ["scorer_copy"]


def test_a_full_disk_at_the_start_says_nothing_was_started(tmp_path, short, capfd):
    import resource
    import signal

    def limit():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (16 * 1024, 16 * 1024))

    out = tmp_path / "run"
    proc = subprocess.run([sys.executable, "-m", "biped", "learn", "--config", short, "--out", out, "--quiet", "--no-render"],
                          capture_output=True, text=True, preexec_fn=limit, timeout=300)  # fmt: skip
    assert_one_line_error(proc, "nothing was started: free space")
    assert "--resume" not in proc.stderr and list(out.iterdir()) == []
    assert learn(capfd, short, out).returncode == 0


def test_a_link_planted_as_the_lock_is_refused(tmp_path):
    victim = tmp_path / "victim"
    victim.write_text("precious")
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / ".lock").symlink_to(victim)
    with pytest.raises(BipedError, match=r"\.lock is a symbolic link"):
        with RunFolder(tmp_path / "run").lock():
            pass
    assert victim.read_text() == "precious"
