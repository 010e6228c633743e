"""What the command line says when the input is wrong: one line, naming the real problem.

Issue 19 items 15 and 16: a device or a file where a folder belongs said "does
not exist"; ``--resume`` on a folder in use said it "holds no learning run";
``learn --out`` on an existing run drew a progress bar before its error;
``options = {sigma0 = 1e308}`` printed four numpy/pycma warnings, then blamed
``ka1``.  Progress on a non-terminal was cut mid-word.  Most cases run
:func:`biped.cli.main` in this process (fast); the pipe case runs the command.
"""

from __future__ import annotations

import io
import os
import re
import socket
import subprocess
import sys
import warnings
from pathlib import Path
from types import SimpleNamespace

import pytest

from biped import cli

from _cli import run_main

SHORT = "[episode]\nduration = 0.3\n"


def _run(capsys, *args) -> tuple[int, str, str]:
    code = cli.main([str(a) for a in args])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def _one_line(capsys, args, fragment: str) -> str:
    code, _, err = _run(capsys, *args)
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert fragment in lines[0], lines[0]
    assert "does not exist" not in lines[0] or fragment == "does not exist"
    return lines[0]


# --- what stands where a folder belongs ------------------------------------------------------


def _not_folders(tmp_path: Path) -> dict[str, tuple[Path, str]]:
    regular = tmp_path / "notes.txt"
    regular.write_text("x")
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    sock_path = tmp_path / "sock"
    sock = socket.socket(socket.AF_UNIX)
    sock.bind(str(sock_path))
    dangling = tmp_path / "gone"
    dangling.symlink_to(tmp_path / "nothing-here")
    return {
        "device": (Path("/dev/null"), "is a device, not a folder"),
        "file": (regular, "is a file, not a folder"),
        "fifo": (fifo, "is a named pipe, not a folder"),
        "socket": (sock_path, "is a socket, not a folder"),
        "dangling link": (dangling, "is a symbolic link to nothing"),
        "inside a file": (regular / "sub", "lies inside a file"),
    }


@pytest.mark.parametrize("kind", ["device", "file", "fifo", "socket", "dangling link", "inside a file"])
@pytest.mark.parametrize("command", [
    ("walk", "--duration", "0.1", "--out"),
    ("learn", "--max-evals", "2", "--out"),
    ("learn", "--resume"),
    ("analyze", "--duration", "1", "--out"),
    ("robustness", "--duration", "1", "--out"),
    ("sweep", "--max-evals", "2", "--out"),
    ("compare", "--max-evals", "2", "--out"),
    ("report",),
    ("figure", "fig4", "--from"),
], ids=lambda c: " ".join(c))  # fmt: skip
def test_what_stands_where_a_folder_belongs_is_named(command, kind, tmp_path, capsys):
    path, what = _not_folders(tmp_path)[kind]
    line = _one_line(capsys, [*command, path], what)
    assert str(path) in line


@pytest.mark.parametrize("command", [("learn", "--resume"), ("report",), ("figure", "fig4", "--from")])
def test_a_missing_folder_that_must_exist_says_so(command, tmp_path, capsys):
    _one_line(capsys, [*command, tmp_path / "absent"], "does not exist")


@pytest.mark.parametrize("args, flag", [
    (("learn", "--resume", ""), "--resume"),  # was: a new 400-evaluation run in runs/learn
    (("learn", "--max-evals", "1", "--out", ""), "--out"),  # was: runs/learn, the default
    (("walk", "--duration", "0.1", "--out", ""), "--out"),  # was: four files in the working folder
    (("analyze", "--duration", "1", "--out", " "), "--out"),
    (("robustness", "--out", ""), "--out"),
    (("view", "--gains", "", "--screenshot", "v.png"), "--gains"),  # was: the default walker, silently
    (("walk", "--config", ""), "--config"),  # was: "config file . is a folder"
    (("report", ""), "DIR is empty"),
], ids=lambda a: " ".join(a) if isinstance(a, tuple) else a)  # fmt: skip
def test_an_empty_path_is_refused_before_anything_runs(args, flag, tmp_path, monkeypatch, capsys):
    """An unset shell variable (``--out "$RUN"``) is an empty path: named, not read as the working folder or as no option."""
    monkeypatch.chdir(tmp_path)
    line = _one_line(capsys, list(args), f"{flag} is empty" if flag.startswith("-") else flag)
    assert "give a path" in line or "give the folder" in line
    assert list(tmp_path.iterdir()) == []  # nothing written, no runs/learn


def test_every_subcommand_is_known_before_the_parser_is_built():
    parser = cli.build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    assert tuple(sub.choices) == cli._COMMANDS


@pytest.mark.parametrize("args, line", [
    (("robustness", "--pushes", "3"),
     "biped robustness: error: unrecognized arguments: --pushes 3; did you mean --push-phases? "
     "(see 'biped robustness --help')"),
    (("walk", "--durations=3", "--sloep", "2"),
     "biped walk: error: unrecognized arguments: --durations=3 --sloep 2; did you mean --duration or --slope? "
     "(see 'biped walk --help')"),
    (("learn", "--budget", "9"), "biped learn: error: unrecognized arguments: --budget 9 (see 'biped learn --help')"),
    (("model", "extra"), "biped model: error: unrecognized arguments: extra (see 'biped model --help')"),
], ids=["near one", "near two", "near none", "positional"])
def test_an_unknown_option_is_the_subcommands_error_with_the_nearest_known_ones(args, line, capfd):
    # argparse reports what no subparser took at the top ("biped: error: ... see 'biped --help'"),
    # which points away from the command's own options.
    proc = run_main(capfd, *args)
    assert (proc.returncode, proc.stdout, proc.stderr) == (2, "", line + "\n")


def test_a_list_that_starts_with_a_negative_number_is_a_value_not_an_option():
    # argparse took "-3,3" for an unknown option: "--slopes: expected one argument"
    args = cli.build_parser().parse_args(["robustness", "--slopes", "-3,3", "--floor-steps", "-0.03,0.015",
                                          "--mass-changes", "-.2,0.1", "--push-impulses", "-4,-3.5"])
    assert (args.slopes, args.floor_steps, args.mass_changes) == ((-3.0, 3.0), (-0.03, 0.015), (-0.2, 0.1))
    assert args.push_impulses == (-4.0, -3.5)
    # an option is still an option, and a value that is no number is still refused by its own check
    assert cli.build_parser().parse_args(["walk", "--push", "-1,2", "--json"]).json


_FRICTION_NOTE = ("note: a friction of {f} under MuJoCo's pyramidal friction cone also softens the contact, which "
                  "changes the walk beyond about 2; [robot] friction_cone = \"elliptic\" changes the friction alone")


@pytest.mark.parametrize("command, toml, friction", [
    (("walk", "--duration", "0.1"), "[robot]\nfriction = 5\n", "5"),
    (("walk", "--duration", "0.1"), "[robot]\nfriction = 5\nfriction_cone = \"elliptic\"\n", None),
    (("walk", "--duration", "0.1"), "[robot]\nfriction = 2\n", None),  # the referee's top value: no note
    (("robustness", "--executor", "serial", "--duration", "0.1", "--frictions", "0.8,3", *(f"--{axis}=none" for axis in (
        "slopes", "mass-changes", "torso-mass-changes", "start-speeds", "motor-strength-changes", "push-impulses",
        "floor-steps", "rough-heights", "commanded-speeds"))), "", "3"),
    # a [sampling] range switched off is no friction (it raised TypeError); a sampled range above 2 is noted
    (("robustness", "--executor", "serial", "--duration", "0.1", "--sample", "1"), "[sampling]\nfrictions = \"none\"\n",
     None),
    (("robustness", "--executor", "serial", "--duration", "0.1", "--sample", "1"), "[sampling]\nfrictions = [1, 3]\n",
     "3"),
], ids=["pyramid 5", "elliptic 5", "pyramid 2", "grid 3", "sampling off", "sampling 3"])
def test_a_friction_where_the_pyramidal_cone_changes_the_walk_is_one_note(command, toml, friction, tmp_path, capfd):
    path = tmp_path / "c.toml"
    path.write_text(toml)
    proc = run_main(capfd, *command, "--config", path)
    assert proc.returncode == 0, proc.stderr
    note = f"biped {command[0]}: " + _FRICTION_NOTE.format(f=friction)
    assert proc.stderr == (note + "\n" if friction else ""), proc.stderr


# --- learn: folders in use, runs already there, CMA-ES options ---------------------------------


def test_resume_on_a_folder_in_use_names_the_process(tmp_path, capsys):
    from biped.experiments.runfolder import RunFolder

    out = tmp_path / "busy"
    with RunFolder(out).lock():  # as a run that is starting holds it, before it has journaled anything
        line = _one_line(capsys, ["learn", "--resume", out], "is in use by biped")
    assert f"pid {os.getpid()}" in line and "holds no learning run" not in line


@pytest.fixture(scope="module")
def finished_run(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("finished")
    (folder / "short.toml").write_text(SHORT)
    out = folder / "run"
    code = cli.main(["learn", "--config", str(folder / "short.toml"), "--max-evals", "3", "--executor", "serial",
                     "--no-render", "--quiet", "--out", str(out)])  # fmt: skip
    assert code == 0
    return out


@pytest.mark.slow
@pytest.mark.slow  # a learning run
def test_learn_out_on_an_existing_run_prints_only_its_error(finished_run, capsys):
    config = finished_run.parent / "short.toml"
    code, out, err = _run(capsys, "learn", "--config", config, "--max-evals", "3", "--executor", "serial", "--no-render",
                          "--out", finished_run)  # no --quiet: a bar would show  # fmt: skip
    assert code == 2 and out == ""
    assert err.strip().splitlines() == [
        f"biped learn: error: {finished_run} already holds a learning run; resume it with --resume {finished_run} "
        "or choose another --out"
    ]


@pytest.mark.parametrize("options, name", [("{sigma0 = 1e308}", "sigma0"), ("{sigma0 = 1e4}", "sigma0"),
                                           ("{sigma0 = -1.0}", "sigma0")])  # fmt: skip
def test_a_cma_step_beyond_reason_is_one_line_naming_it_and_no_warning(options, name, tmp_path, capsys):
    config = tmp_path / "cma.toml"
    config.write_text(SHORT + f'[learn]\noptimizer = "cma"\nmax_evals = 4\noptions = {options}\n')
    out = tmp_path / "run"
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        line = _one_line(capsys, ["learn", "--config", config, "--executor", "serial", "--no-render", "--out", out], name)
    assert not caught, [str(w.message) for w in caught]
    assert "ka1" not in line
    assert not out.exists()  # refused before anything is written


def test_a_random_search_spread_beyond_reason_is_refused(tmp_path, capsys):
    config = tmp_path / "random.toml"
    config.write_text(SHORT + '[learn]\noptimizer = "random"\nmax_evals = 4\noptions = {spread = 1e300}\n')
    _one_line(capsys, ["learn", "--config", config, "--executor", "serial", "--no-render", "--out", tmp_path / "r"], "spread")


# --- progress: whole lines where no terminal redraws them ----------------------------------------


def _run_record(nfev: int, f_t: float) -> SimpleNamespace:
    fitness = {"F_t": f_t, "F_l": 0.5, "F_b": 1.0, "F_e": -0.25, "F_c": -0.5}
    return SimpleNamespace(nfev=nfev, record={"fitness": fitness, "summary": {"steps": 3, "fell": False}})


def test_progress_on_a_non_terminal_is_a_whole_line_per_tenth_and_the_last():
    stream = io.StringIO()
    with cli._LearnProgress(25, "learn powell", stream=stream) as progress:
        assert stream.getvalue() == ""  # nothing before the first evaluation
        for nfev in (1, 2, 3, 5, 8, 9, 16, 24):
            progress(_run_record(nfev, nfev / 10))
    lines = stream.getvalue().splitlines()
    # a line as each tenth (2.5 evaluations) is passed, then the last state at the end
    assert [int(re.match(r"learn powell (\d+)/25 ", line).group(1)) for line in lines] == [3, 5, 8, 16, 24]
    assert lines[-1].endswith("best F_t 2.400 (F_l 0.50 F_b 1.00 F_e -0.25 F_c -0.50; 3 steps, walks)")


def test_progress_prints_no_last_line_for_a_run_that_failed():
    stream = io.StringIO()
    with pytest.raises(RuntimeError), cli._LearnProgress(100, "learn powell", stream=stream) as progress:
        progress(_run_record(1, 1.0))
        raise RuntimeError
    assert stream.getvalue() == ""


def test_quiet_progress_prints_nothing():
    stream = io.StringIO()
    with cli._LearnProgress(10, "learn powell", enabled=False, stream=stream) as progress:
        for nfev in range(1, 11):
            progress(_run_record(nfev, 1.0))
    assert stream.getvalue() == ""


@pytest.mark.slow
@pytest.mark.slow  # a learning run
def test_learn_through_a_pipe_writes_whole_lines(tmp_path):
    config = tmp_path / "short.toml"
    config.write_text(SHORT)
    env = dict(os.environ, MPLBACKEND="Agg", COLUMNS="40")  # a narrow "terminal" must not cut them either
    proc = subprocess.run([sys.executable, "-m", "biped", "learn", "--config", str(config), "--max-evals", "12",
                           "--executor", "serial", "--no-render", "--out", str(tmp_path / "run")],
                          capture_output=True, text=True, env=env, timeout=300)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    lines = proc.stderr.splitlines()
    pattern = (r"learn powell (\d+)/12 \(\d+\.\d s\): best F_t -?\d+\.\d{3} \(F_l -?\d+\.\d\d F_b -?\d+\.\d\d "
               r"F_e -?\d+\.\d\d F_c -?\d+\.\d\d; \d+ steps, (walks|fell)\)")  # fmt: skip
    assert lines and all(re.fullmatch(pattern, line) for line in lines), proc.stderr
    assert "…" not in proc.stderr and "\x1b" not in proc.stderr
    assert re.fullmatch(pattern, lines[-1]).group(1) == "12"


# --- what a walk simulated (issue 19 item 18) ------------------------------------------------------


def test_walk_says_what_it_simulated_when_the_duration_is_not_whole_ticks(capsys):
    code, out, _ = _run(capsys, "walk", "--duration", "0.0075")
    assert code == 0
    assert "  simulated            3 control ticks of 0.003 s = 0.009 s (0.0075 s is 2.5 periods" in out
    code, out, _ = _run(capsys, "walk", "--duration", "0.9")  # 300 ticks exactly: nothing to say
    assert code == 0 and "simulated " not in out


def test_robustness_speeds_times_the_grid_beyond_20000_walks_is_refused(tmp_path, capsys):
    """60 speeds x the referee's 414 cases: 24,840 walks, started without a word (--out made first)."""
    speeds = ",".join(f"{0.3 + 0.01 * i:.2f}" for i in range(60))
    _one_line(capsys, ["robustness", "--speeds", speeds, "--out", tmp_path / "r"],
              "--speeds walks the grid's 414 cases (the nominal one too) at each of its 60 speeds, 24,840 walks, more than 20,000")
    assert not (tmp_path / "r").exists()
