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

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads processes from Linux's /proc")

CONFIG = "[episode]\nduration = 1.5\n"
MAX_EVALS = 60  # under a second of 2-worker learning: short, yet long enough to be killed half-way
ARGS = ("--max-evals", str(MAX_EVALS), "--executor", "process", "--workers", "2", "--no-render", "--quiet")
GONE_WITHIN = 5.0  # s
_STARTED_TIMEOUT = 120.0  # s; a fresh machine compiles the kernel first (~4 s)


def _stat(pid: int) -> tuple[int, int, str, int] | None:
    """(ppid, pgrp, state, start time in ticks) of ``pid``, None if it does not exist."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except (FileNotFoundError, ProcessLookupError):
        return None
    fields = text.rsplit(")", 1)[1].split()
    return int(fields[1]), int(fields[2]), fields[0], int(fields[19])


def _processes() -> dict[int, tuple[int, int, str, int]]:
    out = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            stat = _stat(int(entry))
            if stat is not None:
                out[int(entry)] = stat
    return out


def _descendants(root: int) -> set[tuple[int, int]]:
    """(pid, start time) of every live process below ``root``."""
    table = _processes()
    found, frontier = set(), [root]
    while frontier:
        parent = frontier.pop()
        for pid, (ppid, _, state, start) in table.items():
            if ppid == parent and state != "Z" and (pid, start) not in found:
                found.add((pid, start))
                frontier.append(pid)
    return found


def _still_running(group: int, started: set[tuple[int, int]]) -> list[int]:
    """The live (not zombie) processes of process group ``group`` or among ``started``."""
    table = _processes()
    alive = {pid for pid, (_, pgrp, state, _) in table.items() if pgrp == group and state != "Z"}
    alive |= {pid for pid, start in started if pid in table and table[pid][3] == start and table[pid][2] != "Z"}
    return sorted(alive)


def _wait_until_gone(group: int, started: set[tuple[int, int]]) -> str:
    """Waits up to GONE_WITHIN for the run's processes to end; returns (and kills) those that did not."""
    deadline = time.monotonic() + GONE_WITHIN
    while (left := _still_running(group, started)) and time.monotonic() < deadline:
        time.sleep(0.05)
    description = _describe(left)
    for pid in left:  # a failing test must not leave them running either
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    return description


def _describe(pids: list[int]) -> str:
    lines = []
    for pid in pids:
        try:
            command = Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ")[:150].decode()
            lines.append(f"{pid}: {command}")
        except OSError:
            lines.append(f"{pid}: (gone)")
    return "\n".join(lines)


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
    started = _descendants(proc.pid)
    # a resource tracker, a forkserver and its two workers
    assert len(started) >= 4, _describe([pid for pid, _ in started])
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
    left = _wait_until_gone(proc.pid, started)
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
    left = _wait_until_gone(proc.pid, started)
    assert not left, f"still running {GONE_WITHIN} s after SIGTERM:\n{left}"
    _resumes_to(out, reference)
