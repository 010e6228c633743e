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

pytestmark = [
    pytest.mark.slow,  # every test here signals a biped command it started
    pytest.mark.skipif(not HAVE_PROC, reason="reads processes from Linux's /proc"),
]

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


@pytest.mark.slow
def test_kill_9_leaves_no_process_behind_and_the_run_resumes(config, reference, tmp_path):
    out = tmp_path / "killed"
    proc, started = _start_and_wait(config, out, tmp_path / "stderr.txt")
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    left = wait_until_gone(started, within=GONE_WITHIN, group=proc.pid)
    assert not left, f"still running {GONE_WITHIN} s after kill -9:\n{left}"
    _resumes_to(out, reference)


@pytest.mark.slow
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


# --- signals at any moment of any command (issue 19 item 14) -----------------------------------
#
# A test cannot aim a signal at "the first 0.7 s" reliably on a loaded machine, so it waits
# until the command has installed its handler (its SIGTERM bit in /proc/PID/status's SigCgt:
# from then on biped, not the interpreter, decides what a signal does) and signals at once,
# or a little later while the command imports MuJoCo and numba.  Before that moment only
# the interpreter's own start-up runs (``import biped.cli`` loads neither, see
# tests/test_public_api.py), which no Python program can answer.

_ENV = dict(os.environ, MPLBACKEND="Agg", PYTHONUNBUFFERED="1")


def _caught(pid: int, signum: int) -> bool:
    """True once process ``pid`` has a handler of its own for ``signum``."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("SigCgt:"):
                return bool(int(line.split()[1], 16) >> (signum - 1) & 1)
    except (FileNotFoundError, ProcessLookupError):
        pass
    return False


def _default_sigint() -> None:
    """In the child: SIGINT as in a terminal (a background shell job would inherit SIG_IGN)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _spawn(args, stdout=subprocess.DEVNULL) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "biped", *map(str, args)], stdout=stdout, stderr=subprocess.PIPE,
                            text=True, env=_ENV, start_new_session=True, preexec_fn=_default_sigint)  # fmt: skip


def _signal_once_ready(proc: subprocess.Popen, signum: int, delay: float) -> tuple[int, str]:
    deadline = time.monotonic() + _STARTED_TIMEOUT
    while not _caught(proc.pid, signal.SIGTERM):
        assert proc.poll() is None, f"ended before it could be signalled: {proc.stderr.read()}"
        assert time.monotonic() < deadline
        time.sleep(0.001)
    time.sleep(delay)
    proc.send_signal(signum)
    _, stderr = proc.communicate(timeout=120)
    return proc.returncode, stderr


def _command(name: str, tmp_path: Path) -> list:
    short = tmp_path / "short.toml"
    short.write_text("[episode]\nduration = 0.5\n")
    return {
        "walk": ["walk", "--duration", "3"],
        # --quiet and a budget no run finishes before its signal: 30 evaluations of 0.5 s walks took 0.4 s on an idle
        # machine, so the signal came after the progress lines (or after the end), not during start-up
        "learn": ["learn", "--config", short, "--max-evals", "1000", "--executor", "serial", "--no-render", "--quiet",
                  "--out", tmp_path / "run"],
        "learn-process": ["learn", "--config", short, "--max-evals", "1000", "--executor", "process", "--workers", "2",
                          "--no-render", "--quiet", "--out", tmp_path / "run"],
        "analyze": ["analyze", "--duration", "8", "--out", tmp_path / "analysis"],
        "robustness": ["robustness", "--duration", "2", "--push-impulses", "2", "--push-phases", "0.5", "--executor", "serial"],
        "model": ["model", "--json"],
    }[name]  # fmt: skip


@pytest.mark.parametrize("signum, code, how", [(signal.SIGTERM, 143, "terminated (SIGTERM)"), (signal.SIGINT, 130, "interrupted")],
                         ids=["SIGTERM", "SIGINT"])  # fmt: skip
@pytest.mark.parametrize("name, delay", [("walk", 0.0), ("learn", 0.3), ("learn-process", 0.6), ("analyze", 0.1),
                                         ("robustness", 0.2), ("model", 0.0)])  # fmt: skip
def test_a_signal_during_start_up_is_one_line_and_its_exit_code(name, delay, signum, code, how, tmp_path):
    proc = _spawn(_command(name, tmp_path))
    returncode, stderr = _signal_once_ready(proc, signum, delay)
    if returncode == 0:  # "model" can finish first: then nothing was interrupted
        assert name == "model" and stderr == ""
        return
    assert returncode == code, stderr
    assert "Traceback" not in stderr
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and how in lines[0] and lines[0].startswith("biped"), stderr


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_a_signal_after_the_command_printed_everything_exits_0(signum, tmp_path):
    """analyze --out returned 143 after printing everything: the signal came in the interpreter's shutdown."""
    out = tmp_path / "analysis"
    proc = _spawn(["analyze", "--duration", "6", "--out", out], stdout=subprocess.PIPE)
    for line in proc.stdout:
        if line.startswith("  wrote "):
            proc.send_signal(signum)  # everything is written and printed: nothing left to interrupt
            break
    rest, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 0, stderr
    assert stderr == "" and rest == ""
    assert (out / "analysis.json").is_file()


def _loaded(pid: int, library: str) -> bool:
    try:
        return library in Path(f"/proc/{pid}/maps").read_text()
    except (FileNotFoundError, ProcessLookupError):
        return False


def test_a_signal_while_analyze_computes_is_143_and_one_line(tmp_path):
    proc = _spawn(["analyze", "--duration", "30", "--out", tmp_path / "analysis"])
    deadline = time.monotonic() + _STARTED_TIMEOUT
    while not _loaded(proc.pid, "libmujoco"):  # past its imports, into the walk
        assert proc.poll() is None and time.monotonic() < deadline
        time.sleep(0.01)
    returncode, stderr = _signal_once_ready(proc, signal.SIGTERM, 1.0)
    assert returncode == 143, stderr
    assert stderr.strip().splitlines() == ["biped analyze: terminated (SIGTERM) before it finished; any output it wrote "
                                           "may be incomplete"]  # fmt: skip


@pytest.mark.parametrize("signum, code, group", [(signal.SIGTERM, 143, False), (signal.SIGTERM, 143, True),
                                                 (signal.SIGINT, 130, True)],
                         ids=["SIGTERM to biped", "SIGTERM to the group", "Ctrl-C (SIGINT to the group)"])  # fmt: skip
@pytest.mark.parametrize("delay", [0.0, 0.1])
def test_a_signal_while_the_workers_start_is_one_line_without_a_worker_traceback(signum, code, group, delay, tmp_path):
    """A worker still reading its start-up state printed FileNotFoundError (SemLock._rebuild) after the line,
    and a Ctrl-C during the forkserver's own start-up "Fatal Python error: init_import_site"."""
    proc = _spawn(_command("learn-process", tmp_path))
    deadline = time.monotonic() + _STARTED_TIMEOUT
    while len(descendants(proc.pid)) < 2:  # the resource tracker and the forkserver: the workers come next
        assert proc.poll() is None and time.monotonic() < deadline, proc.stderr.read()
        time.sleep(0.002)
    time.sleep(delay)
    os.killpg(proc.pid, signum) if group else proc.send_signal(signum)
    if signum == signal.SIGINT:
        # A Ctrl-C that came while the forkserver was spawned, with SIGINT ignored, may be lost
        # (biped.evaluate.process._start_forkserver): the run goes on to journal evaluations,
        # which a run stopped at its workers' start never does; a second Ctrl-C, as a user
        # presses, stops it.
        journal = tmp_path / "run" / "journal.sqlite"
        while proc.poll() is None and journal_rows(journal) == 0:
            time.sleep(0.05)
        if proc.poll() is None:
            os.killpg(proc.pid, signum)
    _, stderr = proc.communicate(timeout=120)
    assert proc.returncode == code, stderr
    assert "Traceback" not in stderr and "Fatal Python error" not in stderr, stderr
    assert len(stderr.strip().splitlines()) == 1, stderr


# --- a signal whose exception Python drops -----------------------------------------------------
#
# The handler raises in whatever the main thread runs, and that can be a weakref callback
# (importlib's module locks have one), a __del__ or a ctypes callback: Python prints
# "Exception ignored in ..." there and goes on.  `biped robustness` then ran to its end and
# exited 0 after a Ctrl-C (1 start-up signal in 20).  The handler's exception, dropped, is
# sent again once the hook that saw it has returned.

_DROPPED = """
import os, signal, sys, time, weakref
from biped import cli

signals = cli._Signals(process=False)
signals.install()

class Thing:
    pass

def callback(_):
    signal.raise_signal(signal.{name})  # its handler runs here, and Python drops what it raises
    for _ in range(1000):
        pass

thing = Thing()
ref = weakref.ref(thing, callback)
# Nothing is printed before the signal comes again: a thread sends it at any moment after the hook returns,
# and a print() cut between its text and its newline joined two lines (a clean CI run, SIGTERM case).
try:
    del thing  # the callback runs now
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        time.sleep(0.001)
    outcome = "never raised"
except KeyboardInterrupt as exc:
    outcome = f"raised again: {type(exc).__name__} {signals.received == signal.{name}} {ref() is None}"
signals.restore()
print(outcome)
print("hook restored:", sys.unraisablehook is sys.__unraisablehook__)
"""


@pytest.mark.parametrize("name, exception", [("SIGINT", "KeyboardInterrupt"), ("SIGTERM", "Terminated")])
def test_a_signal_whose_exception_a_weakref_callback_dropped_is_raised_again(name, exception):
    proc = subprocess.run([sys.executable, "-c", _DROPPED.replace("{name}", name)], capture_output=True, text=True,
                          env=_ENV, timeout=60, preexec_fn=_default_sigint)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    # "True True": the signal it records, and raised after the callback had run (the object is gone)
    assert proc.stdout.splitlines() == [f"raised again: {exception} True True", "hook restored: True"]
    assert proc.stderr == ""  # no "Exception ignored in: <function callback ...>"


def test_other_unraisable_exceptions_still_reach_the_previous_hook():
    code = """
import sys, weakref
from biped import cli
seen = []
sys.unraisablehook = lambda u: seen.append(type(u.exc_value).__name__)
signals = cli._Signals(process=False)
signals.install()
class Thing:
    pass
def callback(_):
    raise ValueError("not a signal")
thing = Thing()
ref = weakref.ref(thing, callback)
del thing
signals.restore()
print(seen)
"""
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=_ENV, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "['ValueError']"
