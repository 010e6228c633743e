"""Run folders (biped/experiments/runfolder.py, journal.py): atomic starts, resumes that check contents,
damaged journals, one process per folder.  Written as a user hits them: the CLI in a subprocess."""

import json
import sqlite3
import subprocess
import sys
import time

import pytest

from _cli import assert_one_line_error, run_cli
from _journals import journal_rows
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


def learn(cfg, out, *more):
    return run_cli("learn", "--config", cfg, "--out", out, "--no-render", "--quiet", *more)


@pytest.mark.slow
def test_a_failed_start_leaves_the_folder_reusable(tmp_path, short):
    out = tmp_path / "run"
    assert_one_line_error(learn(short, out, "--start", "p00"), "no gains named 'p00'")
    assert not (out / "journal.sqlite").exists()
    bad = tmp_path / "nan.toml"
    bad.write_text(SHORT_TOML + "[learn.options]\nd = nan\n")
    assert_one_line_error(learn(bad, out), "must be finite, got nan")
    assert not (out / "journal.sqlite").exists()
    proc = learn(short, out)
    assert proc.returncode == 0, proc.stderr
    assert journal_rows(out / "journal.sqlite") == 4 and (out / "config.toml").is_file()


@pytest.mark.slow
def test_a_journal_without_evaluations_is_a_folder_to_start_again(tmp_path, short):
    """What a kill or a full disk between the journal and the first evaluation leaves."""
    out = tmp_path / "run"
    out.mkdir()
    with Journal(out / "journal.sqlite"):
        pass  # an empty journal, no config.toml
    assert_one_line_error(run_cli("learn", "--resume", out, "--quiet"), "no learning run to resume")
    proc = learn(short, out)
    assert proc.returncode == 0, proc.stderr
    assert journal_rows(out / "journal.sqlite") == 4


@pytest.mark.slow
def test_resume_refuses_other_inputs_and_names_the_difference(tmp_path, short):
    start = tmp_path / "start.json"
    original = json.dumps(load_gains("p0").to_dict())
    start.write_text(original)
    out = tmp_path / "run"
    assert learn(short, out, "--start", start).returncode == 0
    start.write_text(json.dumps({**json.loads(original), "kp1": 11.5}))  # the start file edited
    assert_one_line_error(run_cli("learn", "--resume", out, "--quiet"), "[start_gains] kp1: 10.0 in the run, 11.5 now")
    start.write_text(original)
    config = (out / "config.toml").read_text()
    (out / "config.toml").write_text(config.replace("max_evals = 4", "max_evals = 5"))  # config.toml edited
    assert_one_line_error(run_cli("learn", "--resume", out, "--quiet"), "[learn] max_evals: 4 in the run, 5 now")
    (out / "config.toml").write_text(config)
    assert run_cli("learn", "--resume", out, "--quiet", "--no-render").returncode == 0  # as it was: fine


@pytest.mark.slow
def test_a_changed_or_damaged_journal_is_refused(tmp_path, short):
    out = tmp_path / "run"
    assert learn(short, out).returncode == 0
    db = sqlite3.connect(out / "journal.sqlite")
    db.execute("UPDATE evaluations SET F_t = F_t + 1 WHERE seq = 2")
    db.commit()
    db.close()
    assert_one_line_error(run_cli("learn", "--resume", out, "--quiet"), "evaluation 2 of the journal")
    assert_one_line_error(run_cli("report", out), "was changed after it was written")
    garbled = tmp_path / "garbled"
    assert learn(short, garbled).returncode == 0
    path = garbled / "journal.sqlite"
    data = bytearray(path.read_bytes())
    data[4096:] = b"\xa5" * (len(data) - 4096)  # every page but the first (the schema) is garbage
    path.write_bytes(bytes(data))
    proc = run_cli("learn", "--resume", garbled, "--quiet")
    assert_one_line_error(proc, "journal")


@pytest.mark.slow
def test_a_second_process_on_one_folder_is_told_who_holds_it(tmp_path):
    cfg = tmp_path / "slow.toml"
    cfg.write_text("[episode]\nduration = 5.5\n[learn]\nexecutor = 'serial'\nmax_evals = 300\n")
    out = tmp_path / "run"
    first = subprocess.Popen([sys.executable, "-m", "biped", "learn", "--config", cfg, "--out", out, "--quiet", "--no-render"],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
    try:
        deadline = time.monotonic() + 60
        while journal_rows(out / "journal.sqlite") < 1 and time.monotonic() < deadline:
            time.sleep(0.1)
        assert journal_rows(out / "journal.sqlite") >= 1
        assert_one_line_error(run_cli("learn", "--resume", out, "--quiet"), f"in use by biped (pid {first.pid})")
    finally:
        first.kill()
        first.wait()
    assert run_cli("learn", "--resume", out, "--quiet", "--no-render", "--max-evals", "1").returncode == 2  # flags clash
    proc = run_cli("learn", "--resume", out, "--quiet", "--no-render")  # the lock went with the killed process
    assert proc.returncode == 0, proc.stderr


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
def test_a_damaged_best_json_is_named_by_biped_figure(tmp_path):
    run = tmp_path / "sweep" / "w_1-1-1-1"
    run.mkdir(parents=True)
    (run / "best.json").write_text(json.dumps({"gains": {}, "fitness": {"F_l": "x"}, "summary": {}, "weights": [1, 1, 1, 1]}))
    assert_one_line_error(run_cli("figure", "fig4", "--from", tmp_path / "sweep"), "best.json is damaged")
