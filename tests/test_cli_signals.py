"""``kill -9`` and ``kill`` of a learning run, as a user (or timeout, systemd, Slurm) does it.

Each test starts ``biped learn`` with the process executor and 2 workers in
its own process group, waits until it has journaled a few evaluations, kills
it, and then looks through /proc: within a few seconds no process of that
group, and none that descended from the run, may still be running (the
workers, the forkserver and multiprocessing's resource tracker included).
The killed folder must then resume to the same best gains as a run that was
never interrupted.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from _cli import run_cli
from _journals import journal_rows
from _procs import HAVE_PROC, describe, descendants, wait_until_gone

pytestmark = pytest.mark.skipif(not HAVE_PROC, reason="reads processes from Linux's /proc")

CONFIG = "[episode]\nduration = 1.5\n"
MAX_EVALS = 60  # under a second of 2-worker learning: short, yet long enough to be killed half-way
ARGS = ("--max-evals", str(MAX_EVALS), "--executor", "process", "--workers", "2", "--no-render", "--quiet")
GONE_WITHIN = 5.0  # s
_STARTED_TIMEOUT = 120.0  # s; a fresh machine compiles the kernel first (~4 s)


@pytest.fixture(scope="module")
def config(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("signals") / "short.toml"
    path.write_text(CONFIG)
    return path


@pytest.fixture(scope="module")
def reference(config) -> dict:
    """best.json of the same run, never interrupted."""
    out = config.parent / "reference"
    proc = run_cli("learn", "--config", config, *ARGS, "--out", out)
    assert proc.returncode == 0, proc.stderr
    return json.loads((out / "best.json").read_text())


def _start_and_wait(config: Path, out: Path, stderr: Path) -> tuple[subprocess.Popen, set[tuple[int, int]]]:
    """Starts the run in its own process group; returns once both workers have evaluated.

    Its output goes to files, not pipes: a process left behind would hold a
    pipe open, and reading it would wait for ever.
    """
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONUNBUFFERED="1")
    with open(stderr, "w") as err:
        proc = subprocess.Popen(
            [sys.executable, "-m", "biped", "learn", "--config", str(config), *ARGS, "--out", str(out)],
            stdout=subprocess.DEVNULL, stderr=err, env=env, start_new_session=True,
        )  # fmt: skip
    deadline = time.monotonic() + _STARTED_TIMEOUT
    while journal_rows(out / "journal.sqlite") < 4:
        assert proc.poll() is None, f"the run ended before it was killed: {stderr.read_text()}"
        assert time.monotonic() < deadline, "the run journaled nothing"
        time.sleep(0.02)
    started = descendants(proc.pid)
    # a resource tracker, a forkserver and its two workers
    assert len(started) >= 4, describe([pid for pid, _ in started])
    return proc, started


def _resumes_to(out: Path, reference: dict) -> None:
    done = journal_rows(out / "journal.sqlite")
    assert 4 <= done < MAX_EVALS
    assert not (out / "best.json").exists()
    resumed = run_cli("learn", "--resume", out, "--no-render", "--quiet")
    assert resumed.returncode == 0, resumed.stderr
    best = json.loads((out / "best.json").read_text())
    assert best["gains"] == reference["gains"] and best["fitness"] == reference["fitness"]


def test_kill_9_leaves_no_process_behind_and_the_run_resumes(config, reference, tmp_path):
    out = tmp_path / "killed"
    proc, started = _start_and_wait(config, out, tmp_path / "stderr.txt")
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    left = wait_until_gone(started, within=GONE_WITHIN, group=proc.pid)
    assert not left, f"still running {GONE_WITHIN} s after kill -9:\n{left}"
    _resumes_to(out, reference)


def test_sigterm_is_one_line_exit_143_and_leaves_no_process_behind(config, reference, tmp_path):
    out = tmp_path / "terminated"
    proc, started = _start_and_wait(config, out, tmp_path / "stderr.txt")
    proc.send_signal(signal.SIGTERM)  # to the parent alone, as `timeout` and `kill PID` do
    proc.wait(timeout=30)
    stderr = (tmp_path / "stderr.txt").read_text()
    assert proc.returncode == 143, stderr
    assert "Traceback" not in stderr
    lines = stderr.strip().splitlines()
    assert lines == ["biped learn: terminated (SIGTERM); everything computed so far is saved"], stderr
    left = wait_until_gone(started, within=GONE_WITHIN, group=proc.pid)
    assert not left, f"still running {GONE_WITHIN} s after SIGTERM:\n{left}"
    _resumes_to(out, reference)
